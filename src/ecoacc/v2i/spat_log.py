"""SPaT logs: what the ego's radio received, one J2735 SPAT message per line (``spat.jsonl``).

Each line is a JSON object ``{"t_s": <scenario time of reception>, "spat": <SPAT>}`` where
``SPAT`` is the J2735 JSON form of :mod:`ecoacc.v2i.j2735` (``intersections`` with their
``moy``/``timeStamp``, the through movement's ``eventState`` and ``timing`` TimeMarks). Scenario
time ``t`` is UTC ``epoch_utc_s + t``: every run uses :data:`DEFAULT_EPOCH_UTC_S` (recorded in
``summary.json`` as ``spat_epoch_utc_s``), so a log is as reproducible as the run. A step at
which nothing was received (past the last signal, out of radio range) writes no line: a J2735
``IntersectionStateList`` holds at least one intersection.

Reading resolves every TimeMark with the message's own time stamp and gives back the
:class:`~ecoacc.models.observation.SpatMessage` records, exact to the TimeMark resolution
(0.1 s); the stop-line positions (the MAP's part) come from the scenario.
"""

from __future__ import annotations

import bisect
import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path

from ecoacc.errors import ConfigError
from ecoacc.models.observation import SpatMessage
from ecoacc.v2i.j2735 import UtcClock, spat_from_j2735, spat_to_j2735

# 2019-06-03 16:00:00 UTC (09:00 in Arcadia, CA, on a Monday): scenario time 0 of every run
DEFAULT_EPOCH_UTC_S = 1559577600.0
TIME_EPS_S = 1e-9  # [s] a record at t counts as received by t

SpatRecord = tuple[float, tuple[SpatMessage, ...]]  # (scenario time of reception [s], messages)


def spat_log_text(records: Iterable[SpatRecord], *, epoch_utc_s: float = DEFAULT_EPOCH_UTC_S) -> str:
    """The ``spat.jsonl`` text of ``records`` (one line per record with a broadcast message)."""
    clock = UtcClock(epoch_utc_s)
    lines = []
    for t_s, messages in records:
        doc = spat_to_j2735(messages, t_s, clock)
        if doc["intersections"]:
            lines.append(json.dumps({"t_s": round(float(t_s), 6), "spat": doc}, separators=(",", ":")))
    return "".join(line + "\n" for line in lines)


def read_spat_log(path: str | Path, positions_m: Sequence[float], *,
                  epoch_utc_s: float = DEFAULT_EPOCH_UTC_S) -> list[SpatRecord]:
    """The records of a ``spat.jsonl`` file, in file order.

    ``positions_m``: the scenario's stop lines (intersection ``id`` ``k`` is signal ``k - 1``).
    A bad line raises :class:`ConfigError` whose field starts with ``FILE:LINE``.
    """
    path = Path(path)
    try:
        text = path.read_text("utf-8")
    except OSError as exc:
        raise ConfigError("spat log", str(path), f"a readable spat.jsonl file ({exc.strerror})") from None
    clock = UtcClock(epoch_utc_s)
    positions = tuple(float(x) for x in positions_m)
    out: list[SpatRecord] = []
    for n, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        where = f"{path.name}:{n}"
        try:
            doc = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ConfigError(where, line[:60], f"one JSON object per line ({exc.msg})") from None
        if not isinstance(doc, dict) or "spat" not in doc:
            raise ConfigError(where, line[:60], 'an object {"t_s": <s>, "spat": <SPAT>}')
        t = doc.get("t_s")
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t):
            raise ConfigError(f"{where}: t_s", t, "a finite number of seconds")
        try:
            out.append((float(t), spat_from_j2735(doc["spat"], float(t), clock, positions)))
        except ConfigError as exc:
            raise ConfigError(f"{where}: spat.{exc.field}", exc.value, exc.allowed) from None
    return out


class SpatReplay:
    """Recorded SPaT played back as a radio would deliver it: at time ``t_s`` the messages of
    the latest record received at or before ``t_s``, for the stop lines ahead of ``s_m``, as they
    were broadcast (their ``timestamp_s`` and times to change unchanged: the receiver ages them,
    as :class:`~ecoacc.control.guard.ObservationGuard` does)."""

    def __init__(self, records: Sequence[SpatRecord]) -> None:
        self._records = sorted(records, key=lambda r: r[0])
        self._times = [r[0] for r in self._records]

    def at(self, t_s: float, s_m: float) -> tuple[SpatMessage, ...]:
        k = bisect.bisect_right(self._times, t_s + TIME_EPS_S) - 1
        if k < 0:
            return ()
        return tuple(m for m in self._records[k][1] if m.position_m > s_m)
