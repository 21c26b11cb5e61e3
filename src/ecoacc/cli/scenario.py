"""``ecoacc scenario show|list|schema``: a resolved scenario, the built-in ones, the file reference."""

from __future__ import annotations

import argparse
import sys

from ecoacc.cli.options import EXIT_OK, add_scenario_argument, load_scenario_arg


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "scenario",
        help="inspect scenarios",
        description="Inspect scenarios: print one fully resolved, or list the built-in ones.",
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    show = actions.add_parser(
        "show",
        help="print the fully resolved scenario as TOML",
        description="Print the fully resolved scenario (every default filled in) as TOML; "
        "the output loads back as a scenario file.",
    )
    add_scenario_argument(show)
    show.set_defaults(func=_cmd_scenario_show)
    listing = actions.add_parser(
        "list", help="list the built-in scenarios", description="List the built-in scenarios."
    )
    listing.set_defaults(func=_cmd_scenario_list)
    schema = actions.add_parser(
        "schema", help="print the scenario file reference (every key, unit, default, bounds)",
        description="Print the scenario file reference as Markdown: every table and key with its "
        "type, default, bounds or allowed values and description (unit in brackets). "
        "docs/schema.md is this output.",
    )
    schema.set_defaults(func=_cmd_scenario_schema)


def _cmd_scenario_show(args: argparse.Namespace) -> int:
    from ecoacc.config.scenario import scenario_to_toml

    scenario = load_scenario_arg(args)
    sys.stdout.write(f"# ecoacc scenario show {args.scenario} (fully resolved)\n")
    sys.stdout.write(scenario_to_toml(scenario))
    return EXIT_OK


def _cmd_scenario_list(args: argparse.Namespace) -> int:
    from ecoacc.config.scenario import BUILTIN_SCENARIOS, load_scenario

    width = max(len(n) for n in BUILTIN_SCENARIOS)
    for name in BUILTIN_SCENARIOS:
        description = load_scenario(name).description
        print(f"{name:<{width}}  {description}".rstrip())
    return EXIT_OK


def _cmd_scenario_schema(args: argparse.Namespace) -> int:
    from ecoacc.config.reference import schema_markdown

    sys.stdout.write(schema_markdown())
    return EXIT_OK
