"""Queues the ego can see: the queue delay of the next signal conditioned on its own radar.

The chance constraint (paper eq. 10-11) keeps the first ``q_eta`` seconds of every green closed:
``q_eta`` is the ``eta`` quantile of the learned queue delay alpha, the time after green onset
before a vehicle arriving there can cross, over every cycle of the history, long queues and
empty approaches alike. Near the next stop line the ego sees which case it is in:

- **an empty lane**: the stop line is within radar range and nothing is tracked up to it (or the
  closest vehicle is already past it). Nobody stands between the ego and the stop line, so its
  alpha at the next onset is 0;
- **a standing queue**: the closest vehicle stands still (below ``QUEUED_SPEED_MPS``) ahead of
  the stop line. Its rear is ``d`` from the stop line, so ``n = 1 + round((d - d_1) / s_jam)``
  vehicles stand there (``d_1``: the first one's rear, ``s_jam``: the spacing of a standing
  queue), and the ego, the ``n + 1``-th, crosses no earlier than the ``n + 1``-th vehicle of a
  queue that discharges at green: alpha = ``clear_s[n]``, the measured delay of that position
  (:class:`QueueDischarge`);
- anything else (a moving lead, whose followers are hidden; a stop line beyond range): nothing
  is known, and the learned distribution stays.

The conditioned delay replaces the queue part of alpha at the next onset of that signal only:
later cycles, and the other signals, keep the learned distribution.

What a queue's positions take to clear depends on the traffic's car-following model, so each
environment says it (``queue_view()``): the built-in one measures its own model's discharge
(:func:`ecoacc.envs.traffic.discharge_of`); SUMO's is measured on its vehicle types
(:data:`ecoacc.envs.sumo.env.SUMO_DISCHARGE`). Both are checked against discharges of
queues the model never saw (``tests/models/test_queue.py``, ``tests/envs/sumo``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ecoacc.models.observation import Observation

QUEUED_SPEED_MPS = 0.5  # [m/s] a lead slower than this ahead of a stop line stands in its queue


@dataclass(frozen=True)
class QueueDischarge:
    """How a standing queue clears at green: ``clear_s[k]`` is the delay after the green onset at
    which the ``k + 1``-th standing vehicle (``k = 0``: the first) crosses the stop line [s];
    beyond the table each further vehicle adds ``headway_s``; ``first_rear_m`` is the distance of
    the first one's rear from the stop line and ``jam_spacing_m`` the front-to-front spacing of
    the queue [m]."""

    clear_s: tuple[float, ...]
    first_rear_m: float
    jam_spacing_m: float
    headway_s: float

    def __post_init__(self) -> None:
        c = self.clear_s
        finite = all(math.isfinite(x) and x >= 0.0 for x in c)
        if len(c) < 2 or not finite or any(b < a for a, b in zip(c[:-1], c[1:], strict=True)):
            raise ValueError(f"clear_s must hold >= 2 finite delays >= 0, non-decreasing; got {c!r}")
        if not (self.jam_spacing_m > 0.0 and self.first_rear_m >= 0.0 and self.headway_s > 0.0):
            raise ValueError(f"jam_spacing_m and headway_s must be > 0 and first_rear_m >= 0; got "
                             f"{self.jam_spacing_m!r}, {self.headway_s!r}, {self.first_rear_m!r}")

    def vehicles_ahead(self, rear_to_stop_line_m: float) -> int:
        """Vehicles standing ahead of the stop line when the last one's rear is this far from it."""
        return 1 + max(0, round((rear_to_stop_line_m - self.first_rear_m) / self.jam_spacing_m))

    def delay_s(self, n_ahead: int) -> float:
        """alpha of a vehicle with ``n_ahead`` standing vehicles ahead: 0 for none; beyond the
        table, ``headway_s`` per further vehicle."""
        if n_ahead <= 0:
            return 0.0
        c = self.clear_s
        if n_ahead < len(c):
            return float(c[n_ahead])
        return float(c[-1] + (n_ahead - len(c) + 1) * self.headway_s)


@dataclass(frozen=True)
class QueueView:
    """What the ego's radar lets the planner see of the queue at the next stop line: its range
    [m] and the discharge of the traffic it drives in: the table, or a function that returns it
    (called the first time a standing queue is seen, so a trip that never sees one never
    measures it)."""

    range_m: float
    discharge: QueueDischarge | Callable[[], QueueDischarge]

    def table(self) -> QueueDischarge:
        """The discharge table (:attr:`discharge`, or what it returns)."""
        d = self.discharge
        return d if isinstance(d, QueueDischarge) else d()


def seen_queue_delay_s(obs: Observation, view: QueueView) -> float | None:
    """The queue delay alpha at the next signal's coming onset as ``obs`` shows it (module
    docstring): 0 for an empty lane, the discharge of a standing queue, None when unknown."""
    nxt = obs.next_signal()
    if nxt is None or nxt.synthetic:
        return None
    d = nxt.position_m - obs.s_m
    if not d > 0.0:
        return None
    r = obs.radar
    if r is None:
        return 0.0 if d <= view.range_m else None
    if not (math.isfinite(r.gap_m) and math.isfinite(r.lead_speed_mps(obs.v_mps))):
        return None  # an invalid track (a sensor fault the ACC's checks reject) shows nothing
    if r.gap_m >= d:
        return 0.0  # the closest vehicle is past the stop line: nobody stands before it
    if r.lead_speed_mps(obs.v_mps) >= QUEUED_SPEED_MPS:
        return None  # a moving lead: who is ahead of it is hidden
    table = view.table()
    return table.delay_s(table.vehicles_ahead(d - r.gap_m))
