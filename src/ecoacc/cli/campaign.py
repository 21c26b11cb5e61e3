"""``ecoacc campaign``: the Monte Carlo safety campaign (:mod:`ecoacc.reliability.campaign`)."""

from __future__ import annotations

import argparse

from ecoacc.choices import CAMPAIGN_MAX_RUNS, CAMPAIGN_TRAFFIC_MODES
from ecoacc.cli.options import (
    EXIT_OK,
    SEED_MAX,
    add_number_option,
    add_scenario_argument,
    load_scenario_arg,
    out_dir_arg,
    parse_number,
)


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "campaign", help="Monte Carlo safety campaign over random corridors, timings, traffic and faults",
        description="Randomised runs (corridors, signal timings, traffic, SPaT/radar/solver faults) on the "
        "sweep machinery (local pool or Dask); writes DIR/campaign.json, one record per run in DIR/runs/ and "
        "a replay file per failing run in DIR/replays/ (re-run with `ecoacc run --replay FILE`). Resumes. "
        "With --traffic sumo half the runs drive SCENARIO's road and the other half a random road, each on "
        "a SUMO network with its stop lines (built once and cached), with random signal timings and offsets, "
        "fixed-time or actuated programs, demand, seed, controller and faults; each local worker process runs "
        "one SUMO at a time.",
    )
    add_scenario_argument(p)
    p.add_argument("--runs", required=True, metavar="N", help="number of randomised runs")
    add_number_option(p, "--seed", default=0, ge=0, le=SEED_MAX, integer=True, metavar="S",
                      help="campaign seed (default 0)")
    p.add_argument("--traffic", default="builtin", choices=CAMPAIGN_TRAFFIC_MODES,
                   help="builtin: random short corridors on the built-in environment with its traffic; none: the "
                   "same without traffic; sumo: the SUMO corridor (libsumo) with random timings and demand "
                   "(default builtin)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler address")
    add_number_option(p, "--workers", default=None, ge=1, le=1024, integer=True, metavar="N",
                      help="local pool size (default: the CPU count)")
    p.add_argument("--paired", action="store_true",
                   help="run each draw with ECO-ACC and with ACC-only (the same corridor, timing, traffic seed and "
                   "faults; 2N runs) and compare their trip times and energies draw by draw in campaign.json")
    p.add_argument("--out", required=True, metavar="DIR", help="campaign folder (created; resumed if it exists)")
    p.set_defaults(func=_cmd_campaign)


def _cmd_campaign(args: argparse.Namespace) -> int:
    import json

    from ecoacc.reliability.campaign import run_campaign

    scenario = load_scenario_arg(args)
    runs = int(parse_number("--runs", args.runs, ge=1, le=CAMPAIGN_MAX_RUNS, integer=True))
    out = out_dir_arg("--out", args.out)
    result = run_campaign(scenario, runs=runs, seed=int(args.seed), traffic=args.traffic, out_dir=out,
                          scheduler=args.scheduler, workers=None if args.workers is None else int(args.workers),
                          progress=not args.quiet, paired=bool(args.paired))
    keys = ("runs", "failed_runs", "errors", "collisions_avoidable", "collisions_unavoidable",
            "red_light_violations", "strandings", "comfort_exceedances", "speed_limit_violations",
            "max_speed_excess_mps", "d_min_violations_avoidable", "d_min_violations_unavoidable",
            "fallback_activations", "min_time_gap_s")
    print(json.dumps({k: result.get(k) for k in keys}, indent=2))
    if args.paired:
        pc = result["paired"]
        print(json.dumps({k: pc.get(k) for k in ("draws", "time_change_pct", "energy_change_pct",
                                                  "median_trip_s_eco-acc", "median_trip_s_acc-only")}, indent=2))
    print(f"wrote {out / 'campaign.json'}")
    return EXIT_OK
