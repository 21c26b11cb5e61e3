"""``ecoacc scenario show|list|schema|from-sumo|from-osm``: print a fully resolved scenario, list
the built-in ones, print the scenario file reference, write a scenario from a SUMO network or an
OpenStreetMap extract (:mod:`ecoacc.envs.sumo.importer`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ecoacc.cli.options import EXIT_OK, add_scenario_argument, load_scenario_arg


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "scenario",
        help="inspect scenarios",
        description="Inspect scenarios: print one fully resolved, or list the built-in ones; "
        "write one from a real map (a SUMO network or an OpenStreetMap extract).",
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
    from_sumo = actions.add_parser(
        "from-sumo",
        help="write a scenario from a route on a SUMO network",
        description="Write a scenario from a route on a SUMO network: its length, the stop lines of "
        "its traffic lights, their programs and the speed limits along it; the vehicle and the "
        "controller settings of --base. Definitions: docs/sumo.md.",
    )
    from_sumo.add_argument("net", metavar="NET", help="SUMO network (.net.xml)")
    from_sumo.add_argument("--route", required=True, metavar="EDGES",
                           help="comma-separated ids of consecutive edges of NET")
    _add_import_options(from_sumo)
    from_sumo.set_defaults(func=_cmd_scenario_from_sumo)
    from_osm = actions.add_parser(
        "from-osm",
        help="write a scenario from a route on an OpenStreetMap extract",
        description="Convert an OpenStreetMap extract with netconvert (ecoacc[sumo]) and write a "
        "scenario from a route on it, as from-sumo does. Definitions: docs/sumo.md.",
    )
    from_osm.add_argument("osm", metavar="FILE.osm", help="OpenStreetMap XML extract")
    from_osm.add_argument("--route", required=True, metavar="WAYS",
                          help="comma-separated OSM way ids (WAY: in the way's direction, -WAY: against "
                          "it) or edge ids of the converted network (WAY#0, ...)")
    from_osm.add_argument("--net-out", metavar="NET", help="also keep the converted SUMO network here")
    _add_import_options(from_osm)
    from_osm.set_defaults(func=_cmd_scenario_from_osm)


def _add_import_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--base", default="arcadia", metavar="SCENARIO",
                   help="scenario giving the vehicle, planner, ACC and traffic settings (default: arcadia)")
    p.add_argument("--name", help="scenario name (default: the output file's stem)")
    p.add_argument("--out", required=True, metavar="FILE.toml", help="scenario file to write")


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


def _cmd_scenario_from_sumo(args: argparse.Namespace) -> int:
    from ecoacc.envs.sumo.importer import scenario_from_net

    base, name, route = _import_inputs(args)
    scenario = scenario_from_net(args.net, route, base, name=name)
    return _write_imported(args, scenario, f"from-sumo {args.net}")


def _cmd_scenario_from_osm(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ecoacc.envs.sumo.importer import scenario_from_osm

    base, name, route = _import_inputs(args)
    net_out = Path(args.net_out) if args.net_out else None
    scenario = scenario_from_osm(args.osm, route, base, name=name, net_out=net_out)
    return _write_imported(args, scenario, f"from-osm {args.osm}")


def _import_inputs(args: argparse.Namespace):
    from pathlib import Path

    from ecoacc.config.scenario import load_scenario
    from ecoacc.errors import ConfigError

    out = Path(args.out)
    if out.suffix != ".toml" or out.is_dir():
        raise ConfigError("--out", args.out, "the path of a .toml file to write")
    route = [t.strip() for t in args.route.split(",") if t.strip()]
    return load_scenario(args.base), args.name or out.stem, route


def _extending_toml(scenario, base: str, out: Path) -> str:
    """The scenario as a file that ``extends`` its base and writes only what the map gave (the
    road, the signals, the name): the short form a user edits. The full form where the short
    one would not load back as the same scenario (checked)."""
    import os
    import tempfile

    import tomli_w

    from ecoacc.config.scenario import BUILTIN_SCENARIOS, load_scenario, scenario_to_mapping, scenario_to_toml

    full = scenario_to_mapping(scenario)
    ref = base if base in BUILTIN_SCENARIOS else os.path.relpath(Path(base).resolve(), out.resolve().parent)
    short = {"extends": ref, "name": full["name"], "description": full.get("description", ""),
             "road": full["road"], "signals": full.get("signals", [])}
    base_map = scenario_to_mapping(load_scenario(base))
    for key, value in full.items():  # any other key the import set (e.g. eco.max_travel_time_s)
        if key not in short and value != base_map.get(key):
            short[key] = _changed(value, base_map.get(key))
    text = tomli_w.dumps(short)
    out.resolve().parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("w", suffix=".toml", dir=out.resolve().parent, delete=False,
                                     encoding="utf-8") as fh:
        fh.write(text)
    try:
        same = scenario_to_mapping(load_scenario(fh.name)) == full
    finally:
        os.unlink(fh.name)
    return text if same else scenario_to_toml(scenario)


def _changed(value, base):
    """The part of ``value`` that differs from ``base``: tables key by key, anything else whole."""
    if isinstance(value, dict) and isinstance(base, dict):
        return {k: _changed(v, base.get(k)) for k, v in value.items() if v != base.get(k)}
    return value


def _write_imported(args: argparse.Namespace, scenario, what: str) -> int:
    import shlex

    from ecoacc import __version__
    from ecoacc.io import atomic_write_text

    cmd = f"ecoacc scenario {what} --route {shlex.quote(args.route)} --base {shlex.quote(args.base)}"
    header = (f"# Written by: {cmd} (ecoacc {__version__})\n"
              f"# {scenario.description}\n\n")
    path = atomic_write_text(args.out, header + _extending_toml(scenario, args.base, Path(args.out)))
    stops = ", ".join(f"{sg.position_m:g}" for sg in scenario.signals)
    n = len(scenario.signals)
    print(f"wrote {path}: {scenario.road.length_m:g} m, {n} signal{'s' if n != 1 else ''} (stop lines at "
          f"{stops} m), speed limit {scenario.road.speed_limit_mps:g} m/s, {len(scenario.road.speed_zones)} "
          "speed zones")
    return EXIT_OK
