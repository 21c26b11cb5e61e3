"""What a command prints besides its results: a progress bar, its warnings, ``--quiet``/``--verbose``.

Every command takes ``-q/--quiet`` (no progress, no warning summary; warnings still go to the
log file) and ``-v/--verbose`` (each warning, and the info lines, printed as it happens). By
default a long command shows one progress bar with an ETA (:class:`ecoacc.progress.ProgressBar`)
and keeps its warnings (the ACC's fallbacks, a campaign's re-runs ...) instead of printing them
between progress lines; it ends with them (up to three) or with one line ``ecoacc: N warnings
(kinds); all in DIR/ecoacc.log``, the log written into the command's ``--out`` folder when it
succeeded. The
one-line notices that numba compiles its kernels or that a SUMO network is being built are
printed at once (unless ``--quiet``) and are not counted as warnings.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ecoacc.progress import LOG_NAME, ROOT_LOGGER, ProgressBar, WarningCollector

# notices, not warnings: printed at once (unless --quiet) and not counted in the summary line
SHOWN_AT_ONCE = ("ecoacc.jit_cache", "ecoacc.envs.sumo.build")


def add_verbosity_options(parser: argparse.ArgumentParser) -> None:
    """``-q/--quiet`` and ``-v/--verbose`` on one (sub)command's parser."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-q", "--quiet", action="store_true",
                       help="no progress and no warnings on the terminal (a command with an --out folder still writes "
                       "them to ecoacc.log there)")
    group.add_argument("-v", "--verbose", action="store_true",
                       help="print each warning and info line as it happens")


def add_verbosity_to_leaves(parser: argparse.ArgumentParser) -> None:
    """:func:`add_verbosity_options` on every command parser below ``parser``."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        add_verbosity_options(parser)
        return
    for action in subs:
        for child in dict.fromkeys(action.choices.values()):
            add_verbosity_to_leaves(child)


def progress_bar(args: argparse.Namespace, total: float, *, desc: str, unit: str = "runs",
                 initial: float = 0) -> ProgressBar:
    """The command's progress bar (off with ``--quiet``)."""
    return ProgressBar(total, desc=desc, unit=unit, initial=initial, enabled=not getattr(args, "quiet", False))


@contextmanager
def command_logging(args: argparse.Namespace) -> Iterator[WarningCollector]:
    """Collect the ``ecoacc`` loggers' warnings while a command runs (module doc)."""
    quiet, verbose = getattr(args, "quiet", False), getattr(args, "verbose", False)
    logger = logging.getLogger(ROOT_LOGGER)
    saved = logger.level, logger.propagate, list(logger.handlers)
    collector = WarningCollector()
    collector.addFilter(lambda record: record.name not in SHOWN_AT_ONCE)
    console = logging.StreamHandler(sys.stderr)
    console.setFormatter(logging.Formatter("ecoacc: %(message)s"))
    console.setLevel(logging.INFO if verbose else logging.WARNING)
    if not verbose:
        console.addFilter(lambda record: record.name in SHOWN_AT_ONCE)
    logger.handlers = [collector] + ([] if quiet else [console])
    logger.setLevel(logging.INFO if verbose else logging.WARNING)
    logger.propagate = False
    ok = False
    try:
        yield collector
        ok = True
    finally:
        logger.setLevel(saved[0])
        logger.propagate = saved[1]
        logger.handlers = saved[2]
        if ok:
            _finish(args, collector, quiet)


def _finish(args: argparse.Namespace, collector: WarningCollector, quiet: bool) -> None:
    out = getattr(args, "out", None)
    log_path = None
    if collector.lines and isinstance(out, str | Path) and Path(out).is_dir():
        try:
            log_path = collector.write(Path(out) / LOG_NAME)
        except OSError:
            log_path = None
    if not quiet:
        for line in collector.closing_lines(log_path):
            print(f"ecoacc: {line}", file=sys.stderr)
