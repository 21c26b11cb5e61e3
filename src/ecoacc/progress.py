"""Progress and warnings of long commands: one bar with an ETA, warnings gathered, not scattered.

- :class:`ProgressBar`: on a terminal a ``tqdm`` bar (count, rate, elapsed, ETA); otherwise (a
  log file, CI) one line at most every :data:`LINE_PERIOD_S` seconds and one at the end, each
  with the count, the share, the elapsed time and the ETA. ``enabled=False`` (``--quiet``)
  prints nothing.
- :class:`WarningCollector`: a :mod:`logging` handler that keeps the warnings of a command
  (the ACC's fallbacks, a campaign's re-runs ...) instead of printing them between progress
  lines; the command ends with them (up to three) or one summary line (how many, of which
  kinds) and, where it wrote an output folder, every warning in ``DIR/ecoacc.log``.
- :func:`capture_warnings` / :func:`forward_warnings`: the warnings logged inside a worker
  process travel back with the job's record and are logged again (collected) in the parent.
"""

from __future__ import annotations

import logging
import os
import re
import sys
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TextIO

LINE_PERIOD_S = 10.0  # [s] at most one progress line this often when stderr is not a terminal
NOTE_CHARS = 40  # [characters] of a run's note shown beside a terminal bar
LOG_NAME = "ecoacc.log"  # the warnings of a command, in its output folder
ROOT_LOGGER = "ecoacc"
LOG_FORMAT = "%(levelname)s %(name)s: %(message)s"


def _count(x: float) -> float | int:
    """An integral count as an ``int`` (a bar shows ``3/10``, not ``3.0/10``)."""
    return int(x) if float(x).is_integer() else x


def _clock(seconds: float) -> str:
    seconds = max(int(round(seconds)), 0)
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class ProgressBar:
    """``total`` units of work (runs, seeds, metres) shown with an ETA on ``stream``.

    ``initial`` units are already done (a resumed sweep); only the units done here set the rate.
    """

    def __init__(self, total: float, *, desc: str, unit: str = "runs", initial: float = 0,
                 enabled: bool = True, stream: TextIO | None = None) -> None:
        self.total, self.n, self.desc, self.unit = float(total), float(initial), desc, unit
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self._n0 = float(initial)
        self._t0 = time.perf_counter()
        self._last_line = -float("inf")
        self._bar = None
        self._closed = False
        if enabled and self.stream.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=_count(total), initial=_count(initial), desc=desc, unit=unit,
                             file=self.stream, dynamic_ncols=True, leave=True)

    def eta_s(self) -> float | None:
        """Seconds left at the rate so far (``None`` before the first unit is done)."""
        done_here = self.n - self._n0
        if done_here <= 0:
            return None
        elapsed = time.perf_counter() - self._t0
        return elapsed / done_here * max(self.total - self.n, 0.0)

    def line(self) -> str:
        """The progress as one line (what a non-terminal stream gets)."""
        share = 100.0 * self.n / self.total if self.total else 100.0
        eta = self.eta_s()
        count = f"{self.n:g}/{self.total:g} {self.unit}" if self.unit else f"{share:.0f} %"
        return (f"{self.desc}: {count} ({share:.0f} %), {_clock(time.perf_counter() - self._t0)} elapsed"
                + ("" if eta is None or self.n >= self.total else f", ETA {_clock(eta)}"))

    def update(self, n: float = 1, note: str = "") -> None:
        """``n`` more units done; ``note`` (the last run's key and status) shown beside the bar."""
        self.n += n
        if not self.enabled:
            return
        if self._bar is not None:
            if note:
                self._bar.set_postfix_str(note if len(note) <= NOTE_CHARS else note[:NOTE_CHARS - 1] + "…",
                                          refresh=False)
            self._bar.update(_count(n))
            return
        now = time.perf_counter()
        if now - self._last_line >= LINE_PERIOD_S or self.n >= self.total:
            self._last_line = now
            print(self.line() + (f"; {note}" if note else ""), file=self.stream, flush=True)

    def set(self, n: float, note: str = "", total: float | None = None) -> None:
        """Set the units done to ``n`` (a quantity such as the distance driven), and the total."""
        if total is not None:
            self.total = float(total)
            if self._bar is not None:
                self._bar.total = total
        self.update(n - self.n, note)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self._bar is not None:
            self._bar.close()

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def warning_kind(template: str) -> str:
    """What kind of warning a message template is: its words before the first value."""
    words = re.sub(r"^(%[-#0-9.]*[a-z][\s:]*)+", "", template)
    head = re.split(r"[%:{]", words, maxsplit=1)[0]
    head = re.sub(r"\s*\b\w+=$", "", head).strip()
    head = re.sub(r"\s+(at|in|of|for|on|to)$", "", head)
    return head if head and "%" not in head else "other"


class WarningCollector(logging.Handler):
    """Keeps every warning of the ``ecoacc`` loggers; see :meth:`summary_line`, :meth:`write`."""

    def __init__(self, level: int = logging.WARNING) -> None:
        super().__init__(level)
        self.lines: list[str] = []
        self.records: list[dict[str, str]] = []
        self.kinds: Counter[str] = Counter()
        self.setFormatter(logging.Formatter(LOG_FORMAT))

    def emit(self, record: logging.LogRecord) -> None:
        kind = getattr(record, "warning_kind", None) or warning_kind(str(record.msg))
        self.lines.append(self.format(record))
        self.records.append({"logger": record.name, "kind": kind, "message": record.getMessage()})
        self.kinds[kind] += 1

    def summary_line(self, log_path: Path | None) -> str | None:
        """``None`` without warnings, else how many, the most frequent kinds, where they are."""
        if not self.lines:
            return None
        kinds = ", ".join(f"{k} x{n}" for k, n in self.kinds.most_common(3))
        more = "" if len(self.kinds) <= 3 else f" and {len(self.kinds) - 3} more kinds"
        where = f"all in {log_path}" if log_path is not None else "--verbose prints each"
        n = len(self.lines)
        return f"{n} warning{'s' if n != 1 else ''} ({kinds}{more}); {where}"

    def closing_lines(self, log_path: Path | None, at_most: int = 3) -> list[str]:
        """What a command prints at its end: each warning when there are at most ``at_most``,
        else the :meth:`summary_line`."""
        if not self.records:
            return []
        if len(self.records) <= at_most:
            tail = [f"(also in {log_path})"] if log_path is not None else []
            return [f"warning: {r['message']}" for r in self.records] + tail
        return [self.summary_line(log_path)]

    def write(self, path: Path) -> Path:
        """Every warning, one per line, into ``path`` (written whole or not at all)."""
        path = Path(path)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text("\n".join(self.lines) + "\n", "utf-8")
        os.replace(tmp, path)
        return path


@contextmanager
def capture_warnings(level: int = logging.WARNING) -> Iterator[list[dict[str, str]]]:
    """The warnings the ``ecoacc`` loggers emit inside the block (not printed): one
    ``{"logger", "kind", "message"}`` per warning, for :func:`forward_warnings` elsewhere."""
    logger = logging.getLogger(ROOT_LOGGER)
    handler = WarningCollector(level)
    old_propagate, old_level = logger.propagate, logger.level
    logger.addHandler(handler)
    logger.propagate = False
    if logger.level == logging.NOTSET or logger.level > level:
        logger.setLevel(level)
    try:
        yield handler.records
    finally:
        logger.removeHandler(handler)
        logger.propagate, logger.level = old_propagate, old_level


def forward_warnings(warnings: list[dict[str, str]] | None, source: str) -> None:
    """Log here the warnings :func:`capture_warnings` caught in a worker, each tagged ``source``."""
    for w in warnings or ():
        logging.getLogger(w.get("logger", ROOT_LOGGER)).warning(
            "%s [%s]", w.get("message", ""), source, extra={"warning_kind": w.get("kind", "")})
