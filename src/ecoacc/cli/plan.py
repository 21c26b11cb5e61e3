"""``ecoacc plan``: solve the eco-driving DP of a scenario from the start (paper §II-A)."""

from __future__ import annotations

import argparse
import sys

from ecoacc.cli.options import (
    EXIT_OK,
    add_number_option,
    add_scenario_argument,
    add_trade_off_options,
    load_scenario_arg,
    out_dir_arg,
)
from ecoacc.errors import ConfigError


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "plan",
        help="solve the eco-driving plan of a scenario",
        description="Solve the chance-constrained eco-driving DP from the start of the road at "
        "rest. Without --out, print a summary; with --out DIR, write DIR/plan.json (outcome, "
        "crossings, violations and the resolved scenario), DIR/plan.csv (trajectory) and "
        "DIR/plan.png (time-space diagram and speed profile). An infeasible plan is reported "
        "with its violations and exits 0.",
    )
    add_scenario_argument(p)
    add_number_option(
        p, "--lambda", dest="lam", metavar="L", ge=0.0, le=1000.0,
        help="travel-time weight lambda (default: the scenario's eco.lambda)",
    )
    add_number_option(
        p, "--reliability", metavar="ETA", ge=0.0, le=1.0,
        help="chance-constraint reliability eta (default: the scenario's eco.reliability)",
    )
    add_trade_off_options(p)
    p.add_argument(
        "--out", metavar="DIR", default=None,
        help="write plan.json, plan.csv and plan.png into DIR (created if missing)",
    )
    p.set_defaults(func=_cmd_plan)


def _cmd_plan(args: argparse.Namespace) -> int:
    from ecoacc.experiments.plan_output import format_plan_summary, resolved_scenario, write_plan
    from ecoacc.planning.dp import EcoPlanner

    scenario = load_scenario_arg(args)
    out = out_dir_arg("--out", args.out)
    result = EcoPlanner(scenario, lam=args.lam, reliability=args.reliability).solve()
    scenario = resolved_scenario(result, scenario)
    if out is None:
        sys.stdout.write(format_plan_summary(result, scenario=scenario))
        return EXIT_OK
    try:
        paths = write_plan(result, scenario, out)
    except OSError as exc:
        allowed = f"a writable directory ({exc.strerror or exc})"
        raise ConfigError("--out", args.out, allowed) from None
    status = "feasible" if result.feasible else "INFEASIBLE"
    print(
        f"plan ({scenario.name}): {status}, {result.travel_time_s:.1f} s, "
        f"{result.wheel_energy_kwh:.4f} kWh, solved in {result.solve_time_s * 1e3:.0f} ms"
    )
    for v in result.violations:
        print(f"  violation: {v.constraint} at {v.position_m:.0f} m: {v.detail}")
    for path in paths:
        print(f"wrote {path}")
    return EXIT_OK
