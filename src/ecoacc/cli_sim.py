"""Closed-loop commands of the CLI: ``ecoacc run`` and ``ecoacc compare``.

Registered by :func:`ecoacc.cli._build_parser`; the handlers parse and delegate to
:mod:`ecoacc.experiments.runs`. Heavy imports happen inside the handlers.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ecoacc.choices import CAMPAIGN_TRAFFIC_MODES, CONTROLLERS, EXTERNAL_CONTROLLERS, TRAFFIC_MODES
from ecoacc.cli import EXIT_OK, add_number_option, add_scenario_argument, load_scenario_arg, parse_number
from ecoacc.errors import ConfigError

CONTROLLER_CHOICES = (*CONTROLLERS, *EXTERNAL_CONTROLLERS)
TRAFFIC_CHOICES = TRAFFIC_MODES


def _progress_printer(label: str):
    """Progress on stderr: an updating line on a terminal, a line per call otherwise."""
    tty = sys.stderr.isatty()

    def show(s_m: float, length_m: float) -> None:
        pct = 100.0 * min(s_m / length_m, 1.0)
        if tty:
            sys.stderr.write(f"\r{label}: {pct:5.1f} % of the road")
            sys.stderr.flush()
        else:
            print(f"{label}: {pct:5.1f} % of the road", file=sys.stderr)

    def done() -> None:
        if tty:
            sys.stderr.write("\n")

    return show, done


def _out_dir(raw: str | None) -> Path | None:
    if raw is None:
        return None
    out = Path(raw)
    if out.exists() and not out.is_dir():
        raise ConfigError("--out", raw, "a directory (created if missing), not a file")
    return out


def _add_common(p: argparse.ArgumentParser) -> None:
    add_scenario_argument(p)
    p.add_argument("--traffic", default="builtin", choices=TRAFFIC_CHOICES,
                   help="traffic around the ego: none, the built-in enhanced-IDM corridor, or SUMO (default builtin)")
    add_number_option(p, "--lambda", dest="lam", metavar="L", ge=0.0, le=1000.0,
                      help="travel-time weight lambda (default: the scenario's eco.lambda)")
    add_number_option(p, "--reliability", metavar="ETA", ge=0.0, le=1.0,
                      help="chance-constraint reliability eta (default: the scenario's eco.reliability)")


def add_run_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "run", help="drive one closed-loop trip",
        description="Drive the corridor once in closed loop (eco planner + ACC MPC + environment). "
        "Without --out, print a summary; with --out DIR, write DIR/summary.json, DIR/trace.csv, "
        "DIR/scenario.toml and the figures DIR/speed_time.png (Fig. 8) and DIR/torque.png (Fig. 7, top).",
    )
    _add_common(p)
    p.add_argument("--controller", default="eco-acc", choices=CONTROLLER_CHOICES,
                   help="eco-acc (online re-planning), acc-only (constant speed-limit reference), "
                   "eco-offline (plan once) or glosa (SUMO's GLOSA device; --traffic sumo) (default eco-acc)")
    add_number_option(p, "--seed", default=0, ge=0, le=2**31 - 1, integer=True, metavar="N",
                      help="seed of traffic, adaptive signals and sensors (default 0)")
    p.add_argument("--realtime", action="store_true",
                   help="run the planner concurrently and pace the loop to the wall clock; reports deadline misses")
    add_number_option(p, "--time-scale", dest="time_scale", default=1.0, gt=0.0, le=1000.0, metavar="X",
                      help="with --realtime: simulated seconds per wall-clock second (default 1)")
    p.add_argument("--replay", metavar="FILE", default=None,
                   help="re-run a campaign replay file exactly (its scenario, options, faults and seed)")
    p.add_argument("--out", metavar="DIR", default=None, help="write the outputs into DIR (created if missing)")
    p.set_defaults(func=_cmd_run)


def _cmd_run(args: argparse.Namespace) -> int:
    from ecoacc.experiments.runs import format_summary, run_one, write_run

    out = _out_dir(args.out)
    if args.replay is not None:
        return _run_replay(args, out)
    scenario = load_scenario_arg(args)
    show, done = _progress_printer(f"{args.controller} on {scenario.name}")
    try:
        result = run_one(scenario, controller=args.controller, traffic=args.traffic, seed=int(args.seed),
                         lam=args.lam, reliability=args.reliability, realtime=args.realtime,
                         time_scale=float(args.time_scale), progress=show)
    finally:
        done()
    print(format_summary(result.summary))
    if out is not None:
        try:
            paths = write_run(result, scenario, out)
        except OSError as exc:
            raise ConfigError("--out", args.out, f"a writable directory ({exc.strerror or exc})") from None
        for path in paths:
            print(f"wrote {path}")
    return EXIT_OK


def _run_replay(args: argparse.Namespace, out: Path | None) -> int:
    from ecoacc.config.scenario import scenario_from_mapping
    from ecoacc.experiments.runs import format_summary, write_run
    from ecoacc.reliability.campaign import replay_episode

    ep = replay_episode(args.replay)
    print(format_summary(ep.result.summary))
    ev = ep.evaluation
    coll = ev.get("collisions")
    print(f"  replay verdict   collisions {len(coll) if isinstance(coll, list) else coll}, "
          f"red {ev.get('red_light_violations')}, stranded {ev.get('stranded')}")
    if out is not None:
        import json
        import tomllib

        doc = json.loads(Path(args.replay).read_text("utf-8"))
        scenario = scenario_from_mapping(tomllib.loads(doc["scenario_toml"]))
        for path in write_run(ep.result, scenario, out):
            print(f"wrote {path}")
    return EXIT_OK


def add_campaign_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "campaign", help="Monte Carlo safety campaign over random corridors, timings, traffic and faults",
        description="Randomised runs (corridors, signal timings, traffic, SPaT/radar/solver faults) on the "
        "sweep machinery (local pool or Dask); writes DIR/campaign.json, one record per run in DIR/runs/ and "
        "a replay file per failing run in DIR/replays/ (re-run with `ecoacc run --replay FILE`). Resumes. "
        "With --traffic sumo the runs drive the shipped SUMO network (SCENARIO must fit it, e.g. arcadia_sumo): "
        "random signal timings and offsets, fixed-time or actuated programs, demand, seed, controller and faults "
        "on the full corridor; each local worker process runs one SUMO at a time.",
    )
    add_scenario_argument(p)
    p.add_argument("--runs", required=True, metavar="N", help="number of randomised runs")
    add_number_option(p, "--seed", default=0, ge=0, le=2**31 - 1, integer=True, metavar="S",
                      help="campaign seed (default 0)")
    p.add_argument("--traffic", default="builtin", choices=CAMPAIGN_TRAFFIC_MODES,
                   help="builtin: random short corridors on the built-in environment with its traffic; none: the "
                   "same without traffic; sumo: the SUMO corridor (libsumo) with random timings and demand "
                   "(default builtin)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler address")
    add_number_option(p, "--workers", default=None, ge=1, le=1024, integer=True, metavar="N",
                      help="local pool size (default: the CPU count)")
    p.add_argument("--out", required=True, metavar="DIR", help="campaign folder (created; resumed if it exists)")
    p.set_defaults(func=_cmd_campaign)


def _cmd_campaign(args: argparse.Namespace) -> int:
    import json

    from ecoacc.reliability.campaign import run_campaign

    scenario = load_scenario_arg(args)
    runs = int(parse_number("--runs", args.runs, ge=1, le=1_000_000, integer=True))
    out = _out_dir(args.out)
    result = run_campaign(scenario, runs=runs, seed=int(args.seed), traffic=args.traffic, out_dir=out,
                          scheduler=args.scheduler, workers=None if args.workers is None else int(args.workers),
                          progress=True)
    keys = ("runs", "collisions_avoidable", "collisions_unavoidable", "red_light_violations", "strandings",
            "fallback_activations", "comfort_exceedances", "min_time_gap_s")
    print(json.dumps({k: result.get(k) for k in keys}, indent=2))
    print(f"wrote {out / 'campaign.json'}")
    return EXIT_OK


def add_compare_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "compare", help="ECO-ACC against ACC-only and eco-offline on the same traffic and seeds",
        description="Run eco-acc, acc-only and eco-offline on the same scenario, traffic and seeds and "
        "print the table of means with the relative differences against ACC-only (energy at equal "
        "final speed). With --out DIR, also write compare.json, compare.csv, compare.txt and one "
        "folder per run.",
    )
    _add_common(p)
    add_number_option(p, "--seeds", default=10, ge=1, le=10_000, integer=True, metavar="N",
                      help="number of seeds 0..N-1 (default 10)")
    p.add_argument("--out", metavar="DIR", default=None, help="write the outputs into DIR (created if missing)")
    p.set_defaults(func=_cmd_compare)


def _cmd_compare(args: argparse.Namespace) -> int:
    from ecoacc.experiments.runs import compare

    scenario = load_scenario_arg(args)
    out = _out_dir(args.out)
    seeds = list(range(int(parse_number("--seeds", args.seeds, ge=1, integer=True))))
    result = compare(scenario, traffic=args.traffic, seeds=seeds, lam=args.lam, reliability=args.reliability,
                     out_dir=out, progress=lambda line: print(line, file=sys.stderr))
    print(result.text)
    if out is not None:
        print(f"wrote {out / 'compare.json'}, {out / 'compare.csv'}, {out / 'compare.txt'}")
    return EXIT_OK
