"""The entry point: ``ecoacc <command> ...`` (console script ``ecoacc``, ``python -m ecoacc``).

Commands, one module per group (each declares its subparsers with ``add_parsers``):

- ``scenario show|list|from-sumo|from-osm`` (:mod:`ecoacc.cli.scenario`);
- ``plan`` (:mod:`ecoacc.cli.plan`);
- ``bound`` (:mod:`ecoacc.cli.bound`);
- ``run``, ``compare`` (:mod:`ecoacc.cli.trips`);
- ``sil`` (:mod:`ecoacc.cli.sil`);
- ``campaign`` (:mod:`ecoacc.cli.campaign`);
- ``history simulate|learn`` (:mod:`ecoacc.cli.history`);
- ``sweep``, ``report``, ``experiment`` (:mod:`ecoacc.cli.experiments`).

Errors: every :class:`~ecoacc.errors.EcoAccError` (a :class:`~ecoacc.errors.ConfigError` for a
bad scenario or option) that escapes a handler is printed as one line
``ecoacc: error: <message>`` on stderr and the exit code is 2; usage errors found by argparse
are printed the same way and also exit with 2. Progress, warnings and ``--quiet``/``--verbose``:
:mod:`ecoacc.cli.logs`.
"""

from __future__ import annotations

import argparse
import os
import sys

from ecoacc import __version__
from ecoacc.blas_threads import limit_blas_threads
from ecoacc.cli import bound, campaign, experiments, history, plan, scenario, sil, trips
from ecoacc.cli.logs import add_verbosity_to_leaves, command_logging
from ecoacc.cli.options import (
    CREATED_OUT_DIRS,
    EXIT_BROKEN_PIPE,
    EXIT_USAGE,
    PROG,
    Parser,
    print_error,
    remove_empty_created_dirs,
)
from ecoacc.errors import EcoAccError

COMMAND_GROUPS = (scenario, plan, bound, trips, sil, campaign, history, experiments)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser: every group's subcommands."""
    parser = Parser(
        prog=PROG,
        description="ECO-ACC: chance-constrained eco-driving planner + MPC ACC (Bae et al. 2019).",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for group in COMMAND_GROUPS:
        group.add_parsers(subparsers)
    add_verbosity_to_leaves(parser)
    return parser


def _exit_on_sigterm() -> None:
    """SIGTERM ends the command like Ctrl-C does: ``SystemExit(128 + 15)`` unwinds, so worker
    pools stop their processes and locks are released (the default action killed the parent
    alone and left spawned workers running)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return

    def _raise(signum, frame):  # noqa: ARG001 - the signal handler signature
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, _raise)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI with ``argv`` (default ``sys.argv[1:]``) and return the exit code.

    0 on success; 2 for a usage error or any ``EcoAccError`` (printed as one line on stderr).
    """
    limit_blas_threads()  # ecoacc.blas_threads: faster, and the same numbers on every machine
    parser = build_parser()
    if argv is None:  # the console command (a caller passing argv keeps its own signal handling)
        _exit_on_sigterm()
    argv = history.legacy_argv(list(sys.argv[1:] if argv is None else argv))
    CREATED_OUT_DIRS.clear()  # this command's own --out folders only
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help / --version (0) or a usage error (2), already printed
            return exc.code if isinstance(exc.code, int) else EXIT_USAGE
        with command_logging(args):
            return int(args.func(args))
    except EcoAccError as exc:
        remove_empty_created_dirs()
        print_error(str(exc))
        return EXIT_USAGE
    except BrokenPipeError:
        # the reader went away (``ecoacc scenario show | head``): silence the flush at exit
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
