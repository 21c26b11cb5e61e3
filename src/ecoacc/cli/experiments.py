"""``ecoacc sweep``, ``ecoacc report`` and ``ecoacc experiment``: parameter sweeps, HTML
reports and the paper's figures.

The handlers parse and delegate to :mod:`ecoacc.experiments.sweep`,
:mod:`ecoacc.experiments.report` and :mod:`ecoacc.experiments.paper`. Heavy imports happen
inside the handlers.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ecoacc.choices import CONTROLLERS, EXPERIMENTS, TRAFFIC_MODES
from ecoacc.cli.logs import progress_bar
from ecoacc.cli.options import (
    EXIT_OK,
    SEED_MAX,
    add_number_option,
    add_scenario_argument,
    add_trade_off_options,
    choice_list,
    load_scenario_arg,
    out_dir_arg,
    parse_number,
)
from ecoacc.errors import ConfigError

EXPERIMENT_CHOICES = (*EXPERIMENTS, "all")
MAX_SWEEP_VALUES = 10_000  # [-] a range giving more lambda values than this is refused


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    _add_sweep_parser(subparsers)
    _add_report_parser(subparsers)
    _add_experiment_parser(subparsers)


def parse_lambda_range(raw: str) -> list[float]:
    """``START:STOP:STEP`` (inclusive of STOP within STEP/1000) or a comma list ``a,b,c``."""
    text = raw.strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ConfigError("--lambda", raw, "START:STOP:STEP (e.g. 0:100:10) or a list like 20,50,70")
        start = float(parse_number("--lambda", parts[0], ge=0.0, le=1000.0))
        stop = float(parse_number("--lambda", parts[1], ge=0.0, le=1000.0))
        step = float(parse_number("--lambda", parts[2], gt=0.0, le=1000.0))
        if stop < start:
            raise ConfigError("--lambda", raw, "STOP >= START")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > MAX_SWEEP_VALUES:
            raise ConfigError("--lambda", raw, f"a range of at most {MAX_SWEEP_VALUES} values")
        return [round(start + i * step, 10) for i in range(n)]
    values = [float(parse_number("--lambda", p, ge=0.0, le=1000.0)) for p in text.split(",") if p.strip()]
    if not values:
        raise ConfigError("--lambda", raw, "START:STOP:STEP or a non-empty comma list")
    return values


def _add_sweep_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "sweep", help="every lambda x seed x traffic x controller combination (local pool or Dask)",
        description="Run every combination, each finished run written atomically to DIR/runs/ as it "
        "completes; an interrupted sweep resumes and skips what is done; a crashing run is recorded "
        "with its error. Ends with DIR/sweep.json and DIR/sweep.csv.",
    )
    add_scenario_argument(p)
    add_trade_off_options(p)  # a lambda sweep of the paper's Pareto study: --trade-off lambda
    p.add_argument("--lambda", dest="lam", required=True, metavar="START:STOP:STEP",
                   help="lambda values: START:STOP:STEP (inclusive) or a comma list")
    add_number_option(p, "--seeds", default=1, ge=1, le=100_000, integer=True, metavar="N",
                      help="seeds 0..N-1 (default 1)")
    p.add_argument("--traffic", default="builtin", metavar="MODES",
                   help="comma list of none, builtin, sumo (default builtin)")
    p.add_argument("--controllers", default="eco-acc,acc-only", metavar="LIST",
                   help="comma list of eco-acc, acc-only, eco-offline (default eco-acc,acc-only)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a Dask scheduler address (tcp://host:port); default: a local process pool")
    add_number_option(p, "--workers", default=None, ge=1, le=1024, integer=True, metavar="N",
                      help="local pool size (default: the CPU count)")
    p.add_argument("--out", required=True, metavar="DIR", help="sweep folder (created; resumed if it exists)")
    p.set_defaults(func=_cmd_sweep)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from ecoacc.experiments.sweep import run_sweep

    scenario = load_scenario_arg(args)
    lambdas = parse_lambda_range(args.lam)
    traffic = choice_list("--traffic", args.traffic, TRAFFIC_MODES)
    controllers = choice_list("--controllers", args.controllers, CONTROLLERS)
    out = out_dir_arg("--out", args.out)
    res = run_sweep(scenario, lambdas=lambdas, seeds=list(range(int(args.seeds))), traffic=traffic,
                    controllers=controllers, out_dir=out, scheduler=args.scheduler,
                    workers=None if args.workers is None else int(args.workers), progress=not args.quiet)
    print(f"sweep {out}: {res.ran} ran, {res.skipped} skipped (already done), {res.errors} errors, "
          f"{res.wall_time_s:.1f} s")
    print(f"wrote {out / 'sweep.json'}, {out / 'sweep.csv'}")
    return EXIT_OK


def _add_report_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "report", help="one self-contained HTML page from a sweep, compare, run, campaign or experiment folder",
        description="Build DIR/report.html (figures embedded, tables) from a sweep, compare, run, campaign "
        "or experiment folder; it opens without a server.",
    )
    p.add_argument("directory", metavar="DIR", help="a folder written by sweep, compare, run, campaign or experiment")
    p.set_defaults(func=_cmd_report)


def _cmd_report(args: argparse.Namespace) -> int:
    from ecoacc.experiments.report import build_report

    d = Path(args.directory)
    if not d.is_dir():
        raise ConfigError("DIR", args.directory,
                          "an existing folder written by sweep, compare, run, campaign or experiment")
    try:
        path = build_report(d)
    except OSError as exc:
        raise ConfigError("DIR", args.directory,
                          f"a folder report.html can be written into ({exc.strerror or exc})") from None
    print(f"wrote {path}")
    return EXIT_OK


def _add_experiment_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "experiment", help="reproduce one of the paper's experiments (Figs. 6-9)",
        description="fig6: cumulative equivalent fuel (FASTSim); fig7-pareto: wheel energy vs travel "
        "time over lambda, with and without traffic; fig7-torque-soc: torque and SOC profiles; fig8: "
        "speed and travel time over distance with the red periods; fig9: online vs offline, with and "
        "without traffic; all: every one. Each writes JSON, CSV and PNG into OUT/<name>.",
    )
    p.add_argument("name", choices=EXPERIMENT_CHOICES, help="which experiment")
    add_scenario_argument(p)
    p.add_argument("--traffic", default=None, choices=TRAFFIC_MODES,
                   help="traffic for the experiments that take one (default: each experiment's own)")
    add_number_option(p, "--seed", default=None, ge=0, le=SEED_MAX, integer=True, metavar="N",
                      help="seed for the single-run experiments (default 0)")
    p.add_argument("--out", default="experiments", metavar="DIR", help="output folder (default ./experiments)")
    p.set_defaults(func=_cmd_experiment)


def _cmd_experiment(args: argparse.Namespace) -> int:
    from ecoacc.experiments.paper import run_experiment

    scenario = load_scenario_arg(args)
    out = out_dir_arg("--out", args.out)  # a file there or an unwritable folder: refused before the runs
    options: dict = {}
    if args.traffic is not None:
        options["traffic"] = args.traffic
    if args.seed is not None:
        options["seed"] = int(args.seed)
    from ecoacc.experiments.paper import EXPERIMENTS

    n = len(EXPERIMENTS) if args.name == "all" else 1
    with progress_bar(args, n, desc=f"experiment {args.name}", unit="experiments") as bar:
        results = run_experiment(args.name, scenario, out, progress=not args.quiet,
                                 on_done=lambda name, done, total: bar.set(done, name), **options)
    for r in results:
        for line in _describe(r):
            print(line)
    return EXIT_OK


def _describe(result) -> list[str]:
    """The files an :class:`~ecoacc.experiments.paper.ExperimentResult` wrote."""
    return [f"{result.name}: wrote {f}" for f in result.files]
