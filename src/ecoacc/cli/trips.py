"""``ecoacc run`` and ``ecoacc compare``: closed-loop trips of the controllers.

The handlers parse and delegate to :mod:`ecoacc.experiments.runs` (and, for ``run --replay``,
:mod:`ecoacc.reliability.campaign`). Heavy imports happen inside the handlers.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from ecoacc.choices import CONTROLLERS, EXTERNAL_CONTROLLERS, TRAFFIC_MODES
from ecoacc.cli.logs import progress_bar
from ecoacc.cli.options import (
    EXIT_OK,
    SEED_MAX,
    add_number_option,
    add_scenario_argument,
    add_trade_off_options,
    add_v2i_options,
    load_scenario_arg,
    out_dir_arg,
    parse_number,
)
from ecoacc.errors import ConfigError

CONTROLLER_CHOICES = (*CONTROLLERS, *EXTERNAL_CONTROLLERS)


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    _add_run_parser(subparsers)
    _add_compare_parser(subparsers)


def _add_common(p: argparse.ArgumentParser) -> None:
    add_scenario_argument(p)
    p.add_argument("--traffic", default="builtin", choices=TRAFFIC_MODES,
                   help="traffic around the ego: none, the built-in enhanced-IDM corridor, or SUMO (default builtin)")
    add_number_option(p, "--lambda", dest="lam", metavar="L", ge=0.0, le=1000.0,
                      help="travel-time weight lambda (default: the scenario's eco.lambda)")
    add_number_option(p, "--reliability", metavar="ETA", ge=0.0, le=1.0,
                      help="chance-constraint reliability eta (default: the scenario's eco.reliability)")
    add_trade_off_options(p)
    add_v2i_options(p)


def _add_run_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "run", help="drive one closed-loop trip",
        description="Drive the corridor once in closed loop (eco planner + ACC MPC + environment). "
        "Without --out, print a summary; with --out DIR, write DIR/summary.json, DIR/trace.csv, "
        "DIR/scenario.toml, DIR/soc.csv and DIR/spat.jsonl (the SPaT received, J2735 JSON form), "
        "DIR/signals.csv (the red periods the signals ran), DIR/traffic.csv (the other vehicles on the "
        "ego's lane) and the figures DIR/trip.png (time-space diagram with the signals and the traffic, "
        "speed over distance) and DIR/torque.png (Fig. 7, top).",
    )
    _add_common(p)
    p.add_argument("--controller", default="eco-acc", choices=CONTROLLER_CHOICES,
                   help="eco-acc (online re-planning), acc-only (constant speed-limit reference), "
                   "eco-offline (plan once) or glosa (SUMO's GLOSA device; --traffic sumo) (default eco-acc)")
    add_number_option(p, "--seed", default=0, ge=0, le=SEED_MAX, integer=True, metavar="N",
                      help="seed of traffic, adaptive signals and sensors (default 0)")
    p.add_argument("--realtime", action="store_true",
                   help="run the planner concurrently and pace the loop to the wall clock; reports deadline misses")
    add_number_option(p, "--time-scale", dest="time_scale", default=None, gt=0.0, le=1000.0, metavar="X",
                      help="with --realtime: simulated seconds per wall-clock second (default 1)")
    p.add_argument("--replay", metavar="FILE", default=None,
                   help="re-run a campaign replay file exactly (its scenario, options, faults and seed)")
    p.add_argument("--out", metavar="DIR", default=None, help="write the outputs into DIR (created if missing)")
    p.add_argument("--no-figures", dest="figures", action="store_false",
                   help="with --out: skip the two figures (matplotlib's import and drawing are about a second)")
    p.set_defaults(func=_cmd_run)


def _cmd_run(args: argparse.Namespace) -> int:
    from ecoacc.experiments.runs import format_summary, run_one, write_run

    if args.time_scale is not None and not args.realtime:
        raise ConfigError("--time-scale", args.time_scale,
                          "only with --realtime (the deterministic loop has no wall clock to scale)")
    out = out_dir_arg("--out", args.out)
    if args.replay is not None:
        return _run_replay(args, out)
    scenario = load_scenario_arg(args)
    with progress_bar(args, scenario.road.length_m, desc=f"{args.controller} on {scenario.name}",
                      unit="m") as bar:
        result = run_one(scenario, controller=args.controller, traffic=args.traffic, seed=int(args.seed),
                         lam=args.lam, reliability=args.reliability, realtime=args.realtime,
                         time_scale=float(args.time_scale or 1.0), progress=lambda s_m, _len_m: bar.set(round(s_m)))
    print(format_summary(result.summary.to_dict()))
    if out is not None:
        try:
            paths = write_run(result, scenario, out, figures=args.figures)
        except OSError as exc:
            raise ConfigError("--out", args.out, f"a writable directory ({exc.strerror or exc})") from None
        for path in paths:
            print(f"wrote {path}")
    return EXIT_OK


def _run_replay(args: argparse.Namespace, out: Path | None) -> int:
    from ecoacc.experiments.runs import format_summary, write_run
    from ecoacc.reliability.campaign import replay_episode

    ep = replay_episode(args.replay)
    print(format_summary(ep.result.summary.to_dict()))
    ev = ep.evaluation
    coll = ev.get("collisions")
    print(f"  replay verdict   collisions {len(coll) if isinstance(coll, list) else coll}, "
          f"red {ev.get('red_light_violations')}, stranded {ev.get('stranded')}")
    if out is not None:  # the scenario the controllers ran on (learned queue delays included)
        for path in write_run(ep.result, ep.scenario, out, figures=args.figures):
            print(f"wrote {path}")
    return EXIT_OK


def _add_compare_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "compare", help="ECO-ACC against ACC-only, eco-offline (and GLOSA in SUMO) on the same traffic and seeds",
        description="Run eco-acc, acc-only and eco-offline (and SUMO's GLOSA with --traffic sumo) on the same "
        "scenario, traffic and seeds and "
        "print the table of means with the relative differences against ACC-only (energy at equal "
        "final speed). With --out DIR, also write compare.json, compare.csv, compare.txt, compare.png "
        "(energy vs travel time of every run, trajectories on the first seed) and one "
        "folder per run.",
    )
    _add_common(p)
    add_number_option(p, "--seeds", default=10, ge=1, le=10_000, integer=True, metavar="N",
                      help="number of seeds 0..N-1 (default 10)")
    add_number_option(p, "--workers", default=None, ge=1, le=1024, integer=True, metavar="N",
                      help="run the trips on N processes (default: the CPU count; the results do not depend on it)")
    p.add_argument("--out", metavar="DIR", default=None, help="write the outputs into DIR (created if missing)")
    p.set_defaults(func=_cmd_compare)


def _cmd_compare(args: argparse.Namespace) -> int:
    from ecoacc.experiments.runs import compare

    scenario = load_scenario_arg(args)
    out = out_dir_arg("--out", args.out)
    seeds = list(range(int(parse_number("--seeds", args.seeds, ge=1, integer=True))))
    # the total is compare's own (it runs one seed where every seed gives the same trip)
    with progress_bar(args, len(seeds), desc=f"compare on {scenario.name}") as bar:
        result = compare(scenario, traffic=args.traffic, seeds=seeds, lam=args.lam, reliability=args.reliability,
                         out_dir=out, progress=lambda done, total, note: bar.set(done, note, total=total),
                         workers=int(args.workers) if args.workers is not None else (os.cpu_count() or 1))
    print(result.text)
    if out is not None:
        print(f"wrote {out / 'compare.json'}, {out / 'compare.csv'}, {out / 'compare.txt'}, "
              f"{out / 'compare.png'}")
    return EXIT_OK
