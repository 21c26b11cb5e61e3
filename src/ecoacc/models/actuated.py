"""A detector-actuated signal controller for the built-in environment: fully actuated or
coordinated-actuated, with the SPaT timing such a controller can broadcast.

Two phases: the corridor's through movement ("main", the ego's phase) and one cross street
("side"). The main phase cycles green, yellow (``yellow_s``), red; the main red is the side
green followed by ``side_clearance_s`` (the side's yellow and the all-reds). Detector
actuations arrive as two Poisson streams (``main_flow_vph``, ``side_flow_vph``), drawn once per
episode from the environment's signal generator: they do not depend on the simulated vehicles,
so the realised timing is fixed by the seed and is the same for every controller compared.

Rules (the HCM / NEMA basic actuated logic), with ``p = passage_s``:

- *gap-out*: once its minimum green has run, a phase that is being extended ends at the first
  time ``t`` with no actuation of its own detectors in ``(t - p, t)``;
- *fully actuated* (``control = "actuated"``): the main green lasts at least ``min_green_s``,
  rests in green while no side call is registered (a side actuation after the last side green
  ended), and then gaps out or maxes out at ``max_green_s`` after the later of its onset and
  the call (the max timer starts with the conflicting call). The side green (main always
  calls back) runs ``side_min_green_s`` to ``side_max_green_s`` from its onset, gapping out
  in between. No cycle: the schedule drifts with the traffic.
- *coordinated-actuated* (``control = "coordinated"``): the sheet's cycle ``C`` and offset.
  The main phase is the coordinated one: it is green at least until its yield point
  ``T_n + G`` (``T_n`` = offset + n C, ``G`` = the sheet's green) and ends there if a side
  call is waiting, or at the first later call as long as the side still has room for its
  minimum before the force-off (else it rests into the next cycle). The side green gaps out
  early (early return to the main green) or is forced off at ``T_{n+1} - side_clearance_s``,
  so the main green starts on the sheet's schedule at the latest.

SPaT (J2735 TimeChangeDetails, from what the controller knows at time ``t``: its timers and
the actuations up to ``t``, never a later one): ``min`` the earliest the current main phase can
end, ``max`` the latest (NaN: unknown, a green resting without a conflicting call), ``likely``
the expected end of a side green under the Poisson arrivals, clipped to ``[min, max]``:
from a point ``u`` with ``e`` since the last side actuation, ``c = p - e``, the expected time to
gap-out is ``(1 - exp(-l c)) exp(l p) / l`` with ``l`` the side rate (the renewal
argument for the first gap of length ``p`` in a Poisson stream: ``(exp(l p) - 1) / l`` from a
fresh timer). Yellow and the clearance after a side green are exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ecoacc.config.scenario import SignalConfig
from ecoacc.models.signals import Phase

S_PER_H = 3600.0
WARMUP_S = 600.0  # [s] the controller runs this long before the requested start (no start-up transient)


def gap_out_s(actuations_s: np.ndarray, earliest_s: float, passage_s: float) -> float:
    """The first ``t >= earliest_s`` with no actuation in ``(t - passage_s, t)`` (``actuations_s``
    sorted): where an extended phase gaps out once its minimum has run."""
    i = int(np.searchsorted(actuations_s, earliest_s, side="left"))
    t = earliest_s
    if i > 0:
        t = max(t, float(actuations_s[i - 1]) + passage_s)
    while i < len(actuations_s) and actuations_s[i] < t:
        t = max(t, float(actuations_s[i]) + passage_s)
        i += 1
    return t


def expected_gap_out_s(rate_per_s: float, passage_s: float, elapsed_s: float) -> float:
    """Expected time from now to gap-out, ``elapsed_s`` since the last actuation (Poisson arrivals)."""
    c = max(passage_s - elapsed_s, 0.0)
    if rate_per_s <= 0.0:
        return c
    lp = rate_per_s * passage_s
    if lp > 50.0:  # no gap of that length within any horizon the simulation reaches
        return math.inf
    p_arrival = -math.expm1(-rate_per_s * c)  # an actuation before the timer runs out
    return p_arrival / rate_per_s + p_arrival * math.expm1(lp) / rate_per_s


@dataclass(frozen=True)
class _Cycle:
    """Main green ``[g_on, g_end)``, yellow, then red until the next green; the side green of
    that red ``[g_end + yellow, s_end)`` and the facts its SPaT is computed from."""

    g_on: float
    g_end: float
    call: float  # the side call that ends this green (inf: none within the horizon)
    g_min_end: float  # the earliest end its rules allow (before any actuation is known)
    g_max_end: float  # max-out (fully) / the yield or call (coordinated); inf while resting
    s_end: float
    s_max_end: float  # side max-out or force-off
    next_g_on: float


class ActuatedTimeline:
    """The realised phases of one actuated signal over ``[t_start_s, horizon_s]``.

    The query interface is that of :class:`~ecoacc.models.signals.SignalTimeline` (``phase_at``,
    ``time_to_change_s``, ``green_windows``, ``red_windows``) plus :meth:`spat_timing`.
    """

    def __init__(self, config: SignalConfig, main_actuations_s: np.ndarray, side_actuations_s: np.ndarray,
                 t_start_s: float, horizon_s: float) -> None:
        if config.control not in ("actuated", "coordinated"):
            raise ValueError(f"ActuatedTimeline needs control 'actuated' or 'coordinated', not {config.control!r}")
        self.config = config
        self.times = config.actuated_times()
        self.main_s = np.sort(np.asarray(main_actuations_s, dtype=float))
        self.side_s = np.sort(np.asarray(side_actuations_s, dtype=float))
        self.t_start_s = float(t_start_s)
        self.horizon_s = float(horizon_s)
        self.cycles: list[_Cycle] = self._run()
        self._g_on = np.array([c.g_on for c in self.cycles])

    @classmethod
    def sample(cls, config: SignalConfig, rng: np.random.Generator, t0_s: float, horizon_s: float) -> ActuatedTimeline:
        """Poisson actuations over ``[t0 - WARMUP_S, horizon + 2 cycles]`` drawn from ``rng``."""
        a = config.actuated_times()
        t_start = t0_s - WARMUP_S
        t_end = horizon_s + 2.0 * config.cycle_s + a["max_green_s"] + a["side_max_green_s"] + a["side_clearance_s"]
        streams = []
        for flow in (a["main_flow_vph"], a["side_flow_vph"]):
            n = int(rng.poisson(flow / S_PER_H * (t_end - t_start))) if flow > 0.0 else 0
            streams.append(np.sort(rng.uniform(t_start, t_end, size=n)))
        return cls(config, streams[0], streams[1], t_start, t_end)

    # -- the controller ---------------------------------------------------------------------
    def _first_side_call(self, after_s: float) -> float:
        i = int(np.searchsorted(self.side_s, after_s, side="left"))
        return float(self.side_s[i]) if i < len(self.side_s) else math.inf

    def _run(self) -> list[_Cycle]:
        cfg, a = self.config, self.times
        Y, clr, p = cfg.yellow_s, a["side_clearance_s"], a["passage_s"]
        coordinated = cfg.control == "coordinated"
        out: list[_Cycle] = []
        last_side_end = self.t_start_s
        g_on = self.t_start_s
        if coordinated:  # start at a cycle's green onset
            n = math.floor((self.t_start_s - cfg.offset_s) / cfg.cycle_s)
            g_on = cfg.offset_s + n * cfg.cycle_s
            last_side_end = g_on
        while g_on < self.horizon_s:
            call = self._first_side_call(last_side_end)
            if coordinated:
                n = math.ceil((g_on - cfg.offset_s) / cfg.cycle_s - 1e-9)  # the cycle this green belongs to
                g_end = g_min = math.inf
                while True:  # the first yield point (or permissive call) with room for the side minimum
                    t_n = cfg.offset_s + n * cfg.cycle_s
                    yield_s, force_off = t_n + cfg.green_s, t_n + cfg.cycle_s - clr
                    g_min = min(g_min, max(yield_s, g_on))
                    end = max(yield_s, call)
                    if end + Y + a["side_min_green_s"] <= force_off + 1e-9:
                        g_end, g_max, s_max = end, end, force_off
                        break
                    n += 1
                    if t_n > self.horizon_s:
                        break
                if not math.isfinite(g_end):
                    out.append(_Cycle(g_on, math.inf, call, g_min, math.inf, math.inf, math.inf, math.inf))
                    break
                s_on = g_end + Y
                s_max = min(s_on + a["side_max_green_s"], s_max)
            else:
                g_min = g_on + a["min_green_s"]
                if not math.isfinite(call):
                    out.append(_Cycle(g_on, math.inf, call, g_min, math.inf, math.inf, math.inf, math.inf))
                    break
                g_max = max(g_on, call) + a["max_green_s"]
                g_end = min(gap_out_s(self.main_s, max(g_min, call), p), g_max)
                s_on = g_end + Y
                s_max = s_on + a["side_max_green_s"]
            s_end = min(gap_out_s(self.side_s, s_on + a["side_min_green_s"], p), s_max)
            next_g = s_end + clr
            out.append(_Cycle(g_on, g_end, call, g_min, g_max, s_end, s_max, next_g))
            last_side_end = s_end
            g_on = next_g
        return out

    # -- queries ----------------------------------------------------------------------------
    def _cycle(self, t_s: float) -> _Cycle:
        i = int(np.searchsorted(self._g_on, t_s, side="right")) - 1
        if i < 0:
            raise ValueError(f"t = {t_s} s is before the controller's start ({self.t_start_s} s)")
        return self.cycles[i]

    def phase_at(self, t_s: float) -> Phase:
        c = self._cycle(t_s)
        if t_s < c.g_end:
            return Phase.GREEN
        if t_s < c.g_end + self.config.yellow_s:
            return Phase.YELLOW
        return Phase.RED

    def time_to_change_s(self, t_s: float) -> float:
        """Time to the true next change [s] (inf: a green resting to the end of the horizon)."""
        c = self._cycle(t_s)
        for b in (c.g_end, c.g_end + self.config.yellow_s, c.next_g_on):
            if t_s < b:
                return b - t_s
        return math.inf  # pragma: no cover - t_s < next_g_on by _cycle

    def green_windows(self, t0_s: float, t1_s: float) -> np.ndarray:
        out = [(c.g_on, c.g_end) for c in self.cycles if c.g_end > t0_s and c.g_on < t1_s]
        return np.asarray(out, dtype=float).reshape(-1, 2)

    def red_windows(self, t0_s: float, t1_s: float) -> np.ndarray:
        Y = self.config.yellow_s
        out = [(c.g_end + Y, c.next_g_on) for c in self.cycles
               if math.isfinite(c.g_end) and c.next_g_on > t0_s and c.g_end + Y < t1_s]
        return np.asarray(out, dtype=float).reshape(-1, 2)

    def _last_actuation(self, stream: np.ndarray, t_s: float) -> float:
        i = int(np.searchsorted(stream, t_s, side="right"))
        return float(stream[i - 1]) if i > 0 else -math.inf

    def spat_timing(self, t_s: float) -> tuple[float, float, float]:
        """``(min, max, likely)`` time from ``t_s`` to the end of the current main phase [s], from
        what the controller knows at ``t_s`` (``max`` NaN: unknown; ``likely`` NaN: not estimated)."""
        c, a, Y = self._cycle(t_s), self.times, self.config.yellow_s
        p = a["passage_s"]
        if t_s < c.g_end:  # main green
            known_call = c.call <= t_s
            if self.config.control == "coordinated":
                lo = max(t_s, c.g_min_end)
                if known_call and math.isfinite(c.g_end):
                    return c.g_end - t_s, c.g_end - t_s, c.g_end - t_s
                return lo - t_s, math.nan, math.nan
            lo = max(t_s, c.g_min_end, self._last_actuation(self.main_s, t_s) + p)
            if not known_call:
                return lo - t_s, math.nan, math.nan
            return min(lo, c.g_max_end) - t_s, c.g_max_end - t_s, math.nan
        if t_s < c.g_end + Y:  # yellow: exact
            d = c.g_end + Y - t_s
            return d, d, d
        clr = a["side_clearance_s"]
        if t_s >= c.s_end:  # the clearance after the side green: exact
            d = c.next_g_on - t_s
            return d, d, d
        s_on = c.g_end + Y
        u = max(t_s, s_on + a["side_min_green_s"])
        last = self._last_actuation(self.side_s, t_s)
        lo = min(max(u, last + p), c.s_max_end)
        rate = a["side_flow_vph"] / S_PER_H
        likely = min(max(u + expected_gap_out_s(rate, p, u - last), lo), c.s_max_end)
        return lo + clr - t_s, c.s_max_end + clr - t_s, likely + clr - t_s
