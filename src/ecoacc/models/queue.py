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
  is known, and the learned distribution stays (a queue the roadside unit broadcasts: below).

**A broadcast queue** (``v2i.queue_length``: J2735 ``ConnectionManeuverAssist.queueLength``, the
stop line to the rear of the last standing vehicle, :func:`standing_queue_lengths_m`) says more
than the radar only with a model of the vehicles between the ego and the queue's tail: while the
next signal is red or yellow every vehicle between the ego and the stop line crosses before it
(one lane, no overtaking): the ``n_q`` standing there, the radar's moving lead if it has one,
and those it cannot see between the end of its view and the tail.
:func:`broadcast_vehicles_ahead` counts the last as a Poisson number over that hidden stretch at
an approach density, at its ``eta`` quantile. The planner does not use it: with the density the
signal's history implies (:func:`approach_density_veh_per_m`) the true count is within the
estimate in 30.5 % of the steps on arcadia's built-in traffic and 51.0 % in SUMO at eta = 0.8,
far from ``eta``; with the traffic's density it is 83.8 % and 87.8 %, a few points short of eta on
some stretches (``benchmarks/bench_queue_broadcast.py``),
so an online estimate of the approach density is what the planner's use waits for.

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

import numpy as np

from ecoacc.models.observation import Observation
from ecoacc.models.signals import Phase

QUEUED_SPEED_MPS = 0.5  # [m/s] a lead slower than this ahead of a stop line stands in its queue
QUEUE_GAP_MAX_M = 6.0  # [m] a standing vehicle further than this behind the one ahead (the first: behind
# the stop line) is not in the queue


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

    def vehicles_cleared(self, delay_s: float) -> int:
        """How many standing vehicles a queue that clears ``delay_s`` after the onset held: those
        whose crossing delay is at most it (the inverse of :meth:`delay_s`; 0 for no delay)."""
        if not delay_s > 0.0:
            return 0
        c = self.clear_s
        n = int(np.searchsorted(np.asarray(c), delay_s + 1e-9, side="right"))
        if n < len(c):
            return n
        return len(c) + max(0, math.floor((delay_s - c[-1]) / self.headway_s + 1e-9))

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


def standing_queue_lengths_m(stops_m, front_m, length_m, v_mps) -> np.ndarray:
    """The queue standing at each stop line (J2735 ``queueLength``) [m]: from the line, the
    vehicles slower than ``QUEUED_SPEED_MPS`` each within ``QUEUE_GAP_MAX_M`` of the one ahead (the
    first within it of the line), to the last one's rear; 0 without a queue. A queue is cut at
    the previous stop line (the approach ends there). ``stops_m`` ascending; the vehicles' front
    bumpers, lengths and speeds in any order (the ego among them: a roadside unit sees it too)."""
    stops = np.asarray(stops_m, dtype=float)
    f = np.asarray(front_m, dtype=float)
    order = np.argsort(f, kind="stable")
    f, ln, v = f[order], np.asarray(length_m, dtype=float)[order], np.asarray(v_mps, dtype=float)[order]
    out = np.zeros(stops.size)
    prev = -math.inf
    for i, stop in enumerate(stops):
        k = int(np.searchsorted(f, stop, side="right")) - 1
        edge = float(stop)
        while k >= 0 and f[k] > prev and v[k] < QUEUED_SPEED_MPS and edge - f[k] <= QUEUE_GAP_MAX_M:
            edge = max(float(f[k] - ln[k]), prev)
            k -= 1
        out[i] = stop - edge
        prev = float(stop)
    return out


def approach_density_veh_per_m(queue_delay_pmf, table: QueueDischarge, red_s: float, speed_mps: float) -> float:
    """The density of the traffic approaching a signal that its learned queue delays imply
    [veh/m]: the mean standing queue at the onset (each delay's :meth:`QueueDischarge.vehicles_cleared`,
    weighted by the PMF) arrived over a red of ``red_s`` at a uniform flow, travelling at
    ``speed_mps``."""
    vals, probs = np.asarray(queue_delay_pmf.values, dtype=float), np.asarray(queue_delay_pmf.probs, dtype=float)
    mean_n = float(sum(p * table.vehicles_cleared(a) for a, p in zip(vals, probs, strict=True)))
    return mean_n / (red_s * speed_mps) if red_s > 0.0 and speed_mps > 0.0 else 0.0


def poisson_quantile(mean: float, eta: float) -> int:
    """The smallest ``n`` with P(N <= n) >= ``eta`` for N ~ Poisson(``mean``)."""
    if not mean > 0.0:
        return 0
    p = math.exp(-mean)
    cdf, n = p, 0
    while cdf < eta - 1e-12 and n < 10_000:
        n += 1
        p *= mean / n
        cdf += p
    return n


def broadcast_queue_delay_s(obs: Observation, view: QueueView, density_veh_per_m: float, eta: float) -> float | None:
    """The queue delay alpha at the next signal's coming onset from its broadcast queue length and
    the radar (module docstring): the delay of the position behind :func:`broadcast_vehicles_ahead`;
    None when that is."""
    n = broadcast_vehicles_ahead(obs, view, density_veh_per_m, eta)
    return None if n is None else view.table().delay_s(n)


def broadcast_vehicles_ahead(obs: Observation, view: QueueView, density_veh_per_m: float, eta: float) -> int | None:
    """The vehicles that will cross the next stop line before the ego, from its broadcast queue
    length and the radar, at the ``eta`` quantile of the hidden part (module docstring): None
    when the next signal is green or broadcasts no queue, or the radar's track is invalid."""
    parts = broadcast_known_ahead(obs, view)
    if parts is None:
        return None
    known, hidden_m = parts
    return known + poisson_quantile(density_veh_per_m * hidden_m, eta)


def broadcast_known_ahead(obs: Observation, view: QueueView) -> tuple[int, float] | None:
    """What the broadcast queue and the radar show of the vehicles ahead of the ego at the next
    stop line: ``(known, hidden_m)``, the standing ones and the radar's moving lead, and the
    length of road between the end of the radar's view and the queue's tail [m] (None as in
    :func:`broadcast_vehicles_ahead`)."""
    nxt = obs.next_signal()
    if nxt is None or nxt.synthetic or nxt.queue_length_m is None or nxt.phase == Phase.GREEN:
        return None
    d = nxt.position_m - obs.s_m
    if not d > 0.0 or not math.isfinite(nxt.queue_length_m):
        return None
    queue = min(max(nxt.queue_length_m, 0.0), d)  # the ego does not stand ahead of itself
    tail = d - queue  # from the ego's front to the queue's last rear
    table = view.table()
    n_ahead = table.vehicles_ahead(queue) if queue > 0.0 else 0
    r = obs.radar
    if r is None:
        seen_to = view.range_m
    elif not (math.isfinite(r.gap_m) and math.isfinite(r.lead_speed_mps(obs.v_mps))):
        return None
    else:  # a moving lead (a standing one, or none up to the line, is the radar's own case)
        n_ahead += 1  # not in the standing queue yet: it joins it, or crosses, first
        seen_to = r.gap_m + table.jam_spacing_m
    return n_ahead, max(0.0, tail - seen_to)
