"""``ecoacc history simulate|learn``: signal distributions from signal history (paper §III-A, Fig. 5).

- ``history simulate SCENARIO --hours H --out DIR``: SUMO history of the corridor, learned
  into a scenario (:func:`ecoacc.history.learn.learn_history`);
- ``history learn LOG --phase P --index K --out FILE.toml``: one signal's timing and
  distributions learned from its controller's real log
  (:mod:`ecoacc.history.learn_log`), written into the scenario.

``ecoacc history SCENARIO --hours H ...`` (the form without ``simulate``) is still read as
``history simulate`` (:func:`legacy_argv`). The handlers parse and delegate; heavy imports
(SUMO, DuckDB) happen inside them.
"""

from __future__ import annotations

import argparse
import shlex

from ecoacc.choices import HISTORY_LANES, HISTORY_MAX_HOURS, SIGNAL_LOG_FORMATS, SUMO_SIGNAL_MODES
from ecoacc.cli.logs import progress_bar
from ecoacc.cli.options import (
    EXIT_OK,
    SEED_MAX,
    add_number_option,
    add_scenario_argument,
    load_scenario_arg,
    out_dir_arg,
)
from ecoacc.errors import ConfigError
from ecoacc.units import S_PER_H

SUBCOMMANDS = ("simulate", "learn")
PHASE_MAX = 40  # [-] highest phase number of an ATC controller
DETECTOR_CHANNEL_MAX = 255  # [-] highest detector channel of the Indiana enumeration
LEARN_FIELDS = ("format", "signal", "phase", "detector", "detectors", "start", "index", "log")


def legacy_argv(argv: list[str]) -> list[str]:
    """``history SCENARIO ...`` (no subcommand) as ``history simulate SCENARIO ...``."""
    if argv and argv[0] == "history" and (len(argv) == 1 or argv[1] not in (*SUBCOMMANDS, "-h", "--help")):
        return ["history", "simulate", *argv[1:]]
    return argv


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    group = subparsers.add_parser(
        "history", help="signal distributions from signal history: simulated (SUMO) or a real controller log",
        description="Learn signal timing and queue-delay / red-extension distributions (paper §III-A, "
        "Fig. 5): 'history simulate' from SUMO history of the corridor, 'history learn' from a real "
        "controller's event log.",
    )
    sub = group.add_subparsers(dest="history_command", metavar="SUBCOMMAND", required=True)
    _add_simulate(sub)
    _add_learn(sub)


def _add_simulate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate", help="learn queue-delay distributions from SUMO signal history (Fig. 5)",
        description="Run the SUMO corridor without the ego for H simulated hours, write one ATSPM "
        "high-resolution log per intersection (DIR/signal_K.csv), the queue-delay PMF/CDF per "
        "intersection (DIR/distributions.csv, DIR/queue_delay_fig5.png) and DIR/scenario.toml: "
        "the scenario with the learned distributions (run/plan/compare read it).",
    )
    add_scenario_argument(p)
    add_number_option(p, "--hours", gt=0.0, le=HISTORY_MAX_HOURS, metavar="H",
                      help="simulated hours of history (required)")
    add_number_option(p, "--seed", default=0, ge=0, le=SEED_MAX, integer=True, metavar="N",
                      help="SUMO seed of the history run (default 0)")
    p.add_argument("--signals", default="fixed", choices=SUMO_SIGNAL_MODES,
                   help="signal programs: fixed (the scenario's; what 'run --traffic sumo' drives "
                   "through) or actuated (also learns red extensions) (default fixed)")
    p.add_argument("--lanes", default="ego", choices=HISTORY_LANES,
                   help="queue measured on the ego's lane only, or the longer of both lanes "
                   "(default ego)")
    p.add_argument("--clip-overflow", action="store_true",
                   help="count a cycle whose queue did not clear within the green in the last "
                   "1 s bin before the green ends (default: such a cycle is an error)")
    p.add_argument("--name", default=None, metavar="NAME",
                   help="name of the written scenario (default: the input scenario's)")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="write the outputs into DIR (created if missing)")
    p.set_defaults(func=_cmd_simulate)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from ecoacc.history.learn import learn_history

    scenario = load_scenario_arg(args)
    out = out_dir_arg("--out", args.out)
    if args.hours is None:
        raise ConfigError("--hours", None, "simulated hours of history, e.g. --hours 2 (required)")
    hours = float(args.hours)

    bar = progress_bar(args, round(hours * S_PER_H), desc=f"history ({scenario.name})", unit="s simulated")

    def show(t_s: float, total_s: float) -> None:
        bar.set(round(t_s), total=round(total_s))

    command = " ".join(shlex.quote(str(a)) for a in (
        "ecoacc", "history", "simulate", args.scenario, "--hours", f"{hours:g}", "--seed", args.seed,
        "--signals", args.signals, "--lanes", args.lanes,
        *(("--clip-overflow",) if args.clip_overflow else ()),
        *(("--name", args.name) if args.name else ()), "--out", args.out))
    try:
        with bar:
            res = learn_history(scenario, hours, int(args.seed), out, signals=args.signals,
                                lanes=args.lanes, clip_overflow=args.clip_overflow, name=args.name,
                                command=command, progress=show)
            bar.set(bar.total)
    except OSError as exc:
        why = exc.strerror or exc
        raise ConfigError("--out", args.out, f"a writable directory ({why})") from None
    for i, d in enumerate(res.distributions):
        q = d.queue_delay_s
        print(f"signal {i + 1}: queue delay mean {q.mean:.2f} s, std {q.std:.2f} s, "
              f"max {q.max:g} s over {d.n_cycles} cycles"
              + (f", red extension up to {d.red_extension_s.max:g} s" if d.adaptive else ""))
    for path in res.paths:
        print(f"wrote {path}")
    return EXIT_OK


def _add_learn(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "learn", help="learn one signal's cycle, split, offset and distributions from its controller log",
        description="Read a controller's high-resolution event log (Indiana CSV or atspm parquet), learn "
        "phase P's cycle (median green-onset interval), split, offset, red-extension PMF and queue-delay "
        "PMF (from its stop-bar detectors), and write --scenario with signal K replaced by them "
        "(FILE.toml) and the learned figures with their sample counts (FILE.signalK.json). Chain it "
        "over a corridor: the output is the next step's --scenario.",
    )
    p.add_argument("log", metavar="LOG", help="the controller's event log (.csv: indiana-csv, "
                   ".parquet: atspm-parquet)")
    p.add_argument("--format", default=None, choices=SIGNAL_LOG_FORMATS,
                   help="log format (default: from the file's suffix)")
    add_number_option(p, "--signal", ge=0, integer=True, metavar="ID",
                      help="device (signal) id in the log (default: the log's only device)")
    add_number_option(p, "--phase", ge=1, le=PHASE_MAX, integer=True, metavar="P",
                      help="NEMA phase of the ego's movement, e.g. 2 (required)")
    det = p.add_mutually_exclusive_group()
    det.add_argument("--detectors", default=None, metavar="CFG",
                     help="atspm detector config (parquet or CSV: DeviceId, Phase, Parameter, Function); "
                     "its Presence / stop bar count detectors of phase P are used")
    det.add_argument("--detector", action="append", default=None, metavar="CH",
                     help="a stop-bar detector channel of phase P (repeat for several lanes)")
    p.add_argument("--scenario", default="arcadia", metavar="BASE",
                   help="built-in scenario name or TOML path whose signal K is replaced (default arcadia)")
    add_number_option(p, "--index", ge=1, integer=True, metavar="K",
                      help="which signal of the scenario, 1 = the first along the route (required)")
    p.add_argument("--start", default=None, metavar="TIME",
                   help="clock time of the scenario's t = 0, 'YYYY-MM-DD HH:MM:SS' (default: the log's "
                   "first event; give the same one for every signal of a corridor)")
    p.add_argument("--out", required=True, metavar="FILE.toml", help="the learned scenario (TOML)")
    p.set_defaults(func=_cmd_learn)


def _cmd_learn(args: argparse.Namespace) -> int:
    from datetime import datetime
    from pathlib import Path

    from ecoacc.cli.options import parse_number
    from ecoacc.history.learn_log import learn_signal, write_learned_scenario
    from ecoacc.history.readers import read_detector_channels, read_signal_log

    for opt in ("phase", "index"):
        if getattr(args, opt) is None:
            example = "a NEMA phase, e.g. --phase 2" if opt == "phase" else "a signal of the scenario, e.g. --index 1"
            raise ConfigError(f"--{opt}", None, f"{example} (required)")
    out = Path(args.out)
    if out.suffix.lower() != ".toml" or out.is_dir():
        raise ConfigError("--out", args.out, "a scenario file name ending in .toml")
    scenario = load_scenario_arg(args)
    start = None
    if args.start is not None:
        try:
            start = datetime.fromisoformat(args.start)
        except ValueError:
            raise ConfigError("--start", args.start, "a clock time 'YYYY-MM-DD HH:MM:SS'") from None
    try:
        log = read_signal_log(args.log, args.format, args.signal)
        if args.detectors is not None:
            channels = read_detector_channels(args.detectors, int(args.phase),
                                              log.device)
        else:
            channels = tuple(int(parse_number("--detector", c, ge=0, le=DETECTOR_CHANNEL_MAX, integer=True))
                             for c in (args.detector or ()))
        learned = learn_signal(log, int(args.phase), channels, start=start)
        command = " ".join(shlex.quote(str(a)) for a in (
            "ecoacc", "history", "learn", args.log, *(("--format", args.format) if args.format else ()),
            *(("--signal", args.signal) if args.signal is not None else ()), "--phase", args.phase,
            *(("--detectors", args.detectors) if args.detectors else
              [x for c in channels for x in ("--detector", c)]),
            "--scenario", args.scenario, "--index", args.index,
            *(("--start", args.start) if args.start else ()), "--out", args.out))
        toml, js = write_learned_scenario(scenario, int(args.index) - 1, learned, out, command=command)
    except ConfigError as exc:
        if exc.field in LEARN_FIELDS:
            raise ConfigError(f"--{exc.field}" if exc.field != "log" else "LOG", exc.value, exc.allowed) from None
        raise
    except OSError as exc:
        raise ConfigError("--out", args.out, f"a writable file ({exc.strerror or exc})") from None
    print(f"signal {args.index}, phase {learned.phase}: cycle {learned.cycle_s:g} s (median of "
          f"{learned.n_cycles} cycles, quartiles {learned.cycle_q25_s:g}-{learned.cycle_q75_s:g} s); median "
          f"green {learned.green_s:g} s, yellow {learned.yellow_s:g} s, red {learned.red_s:g} s")
    print(f"  scenario: green {learned.scenario_green_s:g} s, yellow {learned.yellow_s:g} s, red "
          f"{learned.nominal_red_s:g} s, offset {learned.offset_s:g} s; red extension mean "
          f"{learned.red_extension_s.mean:.2f} s, max {learned.red_extension_s.max:g} s; queue delay mean "
          f"{learned.queue_delay_s.mean:.2f} s, max {learned.queue_delay_s.max:g} s")
    print(f"wrote {js}")
    print(f"wrote {toml}")
    return EXIT_OK

