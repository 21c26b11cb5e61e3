"""``ecoacc history``: queue-delay distributions learned from SUMO signal history (Fig. 5).

The handler parses and delegates to :func:`ecoacc.history.learn.learn_history`. Heavy imports
(SUMO) happen inside the handler.
"""

from __future__ import annotations

import argparse
import shlex
import sys

from ecoacc.choices import HISTORY_LANES, HISTORY_MAX_HOURS, SUMO_SIGNAL_MODES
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


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "history", help="learn queue-delay distributions from SUMO signal history (Fig. 5)",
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
    p.set_defaults(func=_cmd_history)


def _cmd_history(args: argparse.Namespace) -> int:
    from ecoacc.history.learn import learn_history

    scenario = load_scenario_arg(args)
    out = out_dir_arg("--out", args.out)
    if args.hours is None:
        raise ConfigError("--hours", None, "simulated hours of history, e.g. --hours 2 (required)")
    hours = float(args.hours)

    def show(t_s: float, total_s: float) -> None:
        print(f"history: {t_s / S_PER_H:.2f} of {total_s / S_PER_H:g} h", file=sys.stderr)

    command = " ".join(shlex.quote(str(a)) for a in (
        "ecoacc", "history", args.scenario, "--hours", f"{hours:g}", "--seed", args.seed,
        "--signals", args.signals, "--lanes", args.lanes,
        *(("--clip-overflow",) if args.clip_overflow else ()),
        *(("--name", args.name) if args.name else ()), "--out", args.out))
    try:
        res = learn_history(scenario, hours, int(args.seed), out, signals=args.signals,
                            lanes=args.lanes, clip_overflow=args.clip_overflow, name=args.name,
                            command=command, progress=show)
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
