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

import dataclasses
import functools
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


# -- what the planner learns of an actuated signal: its history and its live SPaT ----------------
HISTORY_SEED = 20190603  # [-] the seed of the learned history (the same for every run: runs are reproducible)
HISTORY_S = 7200.0  # [s] the length of the learned history (two hours, as the atspm sample)
HISTORY_STEP_S = 0.5  # [s] how often the history's SPaT is sampled for the end-time excess
EXACT_TOL_S = 1e-9  # [s] min and max end this close: the broadcast end is exact
FIXED_GREEN_TOL_S = 0.5  # [s] greens of a history within this of each other: a fixed green


def lower_quantile(sorted_s: np.ndarray, eta: float) -> float:
    """The largest sample ``x`` with ``P(D >= x) >= eta`` (empirical, ``sorted_s`` ascending):
    a duration at least this long with probability at least ``eta`` (0 samples: 0)."""
    n = len(sorted_s)
    if n == 0:
        return 0.0
    i = int(math.floor(n * (1.0 - eta) + 1e-9))
    return float(sorted_s[min(max(i, 0), n - 1)])


def upper_quantile(sorted_s: np.ndarray, eta: float) -> float:
    """The smallest sample ``x`` with ``P(D <= x) >= eta`` (empirical; 0 samples: 0)."""
    n = len(sorted_s)
    if n == 0:
        return 0.0
    i = int(math.ceil(n * eta - 1e-9)) - 1
    return float(sorted_s[min(max(i, 0), n - 1)])


@dataclass(frozen=True, eq=False)
class ActuatedHistory:
    """The empirical timing of one actuated signal, learned from its history (sorted samples).

    ``green_s`` and ``red_s`` are the durations of its main greens and reds (red onset to the
    next green onset); the three ``excess`` arrays are what the true end of the current phase
    came after the broadcast ``minEndTime``, over every non-exact broadcast of the history: a
    main green without a conflicting call (``maxEndTime`` unknown), a main green with one, and
    a main red (the side green: its end plus the clearance).
    """

    green_s: np.ndarray
    red_s: np.ndarray
    excess_green_resting_s: np.ndarray
    excess_green_called_s: np.ndarray
    excess_red_s: np.ndarray
    seed: int = HISTORY_SEED
    horizon_s: float = HISTORY_S

    @property
    def fixed_green(self) -> bool:
        """Every green of the history lasted the same (within ``FIXED_GREEN_TOL_S``): a controller
        that only stretches its reds (SUMO's actuated programs), whose greens after the next
        onset are bounded by the onset's bounds."""
        return len(self.green_s) > 0 and float(self.green_s[-1] - self.green_s[0]) <= FIXED_GREEN_TOL_S

    def excess(self, phase: Phase, max_known: bool) -> np.ndarray:
        if phase == Phase.GREEN:
            return self.excess_green_called_s if max_known else self.excess_green_resting_s
        return self.excess_red_s

    def crossing_windows(self, config: SignalConfig, live: LiveTiming, t0_s: float, t1_s: float, eta: float,
                         q_queue_s: float, yellow_usable_s: float, *, q_next_s: float | None = None) -> np.ndarray:
        """:func:`live_crossing_windows` of this history (what ``SignalForecast`` calls)."""
        return live_crossing_windows(config, self, live, t0_s, t1_s, eta, q_queue_s, yellow_usable_s, q_next_s=q_next_s)


def _history_key(config: SignalConfig) -> SignalConfig:
    """The parts of a signal's config its timing depends on (not where it stands or its label)."""
    return dataclasses.replace(config, position_m=1.0, name="", source="")


def history_from_broadcasts(broadcasts, green_s, red_s, *, seed: int, horizon_s: float) -> ActuatedHistory:
    """An :class:`ActuatedHistory` from a recorded history: ``broadcasts`` of ``(phase, min, max,
    true)``, each the time from one broadcast to the broadcast ``minEndTime`` and ``maxEndTime``
    (NaN: not broadcast) of the current phase and to its true end; ``green_s`` / ``red_s`` the
    realised main green and red durations. Yellow and exact broadcasts teach nothing and are
    skipped, as a phase whose end never came within the history."""
    rest, called, side = [], [], []
    for ph, lo, hi, true in broadcasts:
        if ph == Phase.YELLOW or (math.isfinite(hi) and hi - lo <= EXACT_TOL_S) or not math.isfinite(true):
            continue
        if ph == Phase.RED:
            side.append(true - lo)
        else:
            (called if math.isfinite(hi) else rest).append(true - lo)
    arr = lambda xs: np.sort(np.asarray(xs, dtype=float))  # noqa: E731
    return ActuatedHistory(arr(green_s), arr(red_s), arr(rest), arr(called), arr(side), seed, horizon_s)


@functools.lru_cache(maxsize=256)
def _learn(config: SignalConfig, seed: int, horizon_s: float) -> ActuatedHistory:
    tl = ActuatedTimeline.sample(config, np.random.default_rng(seed), 0.0, horizon_s)
    Y = config.yellow_s
    cycles = [c for c in tl.cycles if math.isfinite(c.g_end) and c.g_on >= 0.0 and c.next_g_on <= horizon_s]
    last = tl.cycles[-1].g_on

    def broadcasts():
        for t in np.arange(0.0, min(horizon_s, last), HISTORY_STEP_S):
            lo, hi, _ = tl.spat_timing(t)
            yield tl.phase_at(t), lo, hi, tl.time_to_change_s(t)

    return history_from_broadcasts(broadcasts(), [c.g_end - c.g_on for c in cycles],
                                   [c.next_g_on - c.g_end - Y for c in cycles], seed=seed, horizon_s=horizon_s)


def learn_actuated_history(config: SignalConfig, *, seed: int = HISTORY_SEED,
                           horizon_s: float = HISTORY_S) -> ActuatedHistory:
    """The timing of ``config``'s actuated controller over ``horizon_s`` of its own history
    (the built-in controller run with actuations drawn from ``seed``, not the episode's), cached
    per timing (signals that differ only in position share it)."""
    if config.control not in ("actuated", "coordinated"):
        raise ValueError(f"learn_actuated_history needs an actuated signal, not control {config.control!r}")
    return _learn(_history_key(config), int(seed), float(horizon_s))


def signal_histories(signals) -> tuple | None:
    """``learn_actuated_history`` of every actuated signal of ``signals`` (None for the others),
    or None when none is actuated: what the built-in environment tells the planner."""
    if all(sg.control == "fixed" for sg in signals):
        return None
    return tuple(learn_actuated_history(sg) if sg.control != "fixed" else None for sg in signals)


@dataclass(frozen=True)
class LiveTiming:
    """The latest SPaT of one signal as the planner keeps it: absolute times [s]."""

    t_s: float  # when it was heard
    phase: Phase
    min_end_s: float  # minEndTime
    max_end_s: float | None  # maxEndTime (None: not broadcast)

    @property
    def exact(self) -> bool:
        return self.max_end_s is not None and self.max_end_s - self.min_end_s <= EXACT_TOL_S


def live_crossing_windows(config: SignalConfig, history: ActuatedHistory, live: LiveTiming, t0_s: float,
                          t1_s: float, eta: float, q_queue_s: float, yellow_usable_s: float, *,
                          q_next_s: float | None = None) -> np.ndarray:
    """Crossing windows ``[start, end]`` overlapping ``[t0_s, t1_s]`` of an actuated signal from its
    live SPaT and its learned history: the chance constraint (reliability ``eta``) wherever the
    broadcast and the history bound the timing, and no window claimed where they do not.

    The end of the current phase lies in ``[min, max]``; the learned excess of the true end over
    ``min``, for that kind of broadcast, gives its ``eta`` bounds ``[E_lo, E_hi]``.

    - A green with a known end (a conflicting call: ``max`` broadcast, or exact): the stop line
      may be crossed until ``E_lo`` (+ the usable yellow), and again from ``O_hi + q_queue``,
      where ``O_hi = E_hi + yellow + R_hi`` bounds the next green onset (``R_hi``: the learned
      red duration not exceeded with probability ``eta``).
    - A yellow: its end is exact; crossing from ``O_hi + q_queue`` (``O_hi`` = red onset + ``R_hi``).
    - A red: crossing from ``O_hi + q_queue`` with ``O_hi = E_hi`` (the side green's end plus its
      clearance, bounded by ``max``).
    - A green resting without a conflicting call: no bound at all (it ends a side call and a
      gap-out after now, both memoryless): no window is claimed, ``[now, t1]``.

    After the next green onset nothing is claimed either, unless every green of the history
    lasted the same ``G`` (:attr:`ActuatedHistory.fixed_green`: a controller that only stretches
    its reds). Where greens vary, whether that green has ended when the vehicle arrives depends
    on side calls still to come, and over the learned history the probability of green there
    settles near the share of green in the cycle, below any useful ``eta``. Windows that moved
    back with every message while the green kept resting (the vehicle crawled towards a green it
    never reached) were the price of claiming them. With a fixed green the onset bounds carry
    over: the green from ``[O_lo, O_hi]`` may be crossed in ``[O_hi + q_queue, O_lo + G]`` (+ the
    usable yellow), and the next onset lies in ``[O_lo + G + yellow + R_lo, O_hi + G + yellow +
    R_hi]`` (``R_lo``: the learned red exceeded with probability ``eta``); cycle after cycle while
    the window stays open, the spread growing by ``R_hi - R_lo`` each time. The ACC obeys the
    lights whatever the plan, and the planner re-plans on every change of phase or bound.

    ``q_next_s`` (the queue the ego's radar shows, ``ecoacc.models.queue``) replaces
    ``q_queue_s`` at the next green onset of a red or yellow broadcast; the current green of a
    green broadcast may be crossed from now anyway, and later onsets keep ``q_queue_s``.
    """
    h = history
    r_hi = upper_quantile(h.red_s, eta)
    open_end = t1_s + 1.0
    start_now = min(live.t_s, t0_s)
    if live.exact:
        e_lo = e_hi = live.min_end_s
    elif live.phase == Phase.GREEN and live.max_end_s is None:
        return np.asarray([(start_now, open_end)], dtype=float)
    else:
        ex = h.excess(live.phase, live.max_end_s is not None)
        e_lo, e_hi = live.min_end_s + lower_quantile(ex, eta), live.min_end_s + upper_quantile(ex, eta)
        if live.max_end_s is not None:
            e_lo, e_hi = min(e_lo, live.max_end_s), min(e_hi, live.max_end_s)
    r_lo = lower_quantile(h.red_s, eta)
    out: list[tuple[float, float]] = []
    if live.phase == Phase.RED:
        onset_lo, onset_hi = e_lo, e_hi
    elif live.phase == Phase.GREEN:
        if e_lo + yellow_usable_s > start_now:
            out.append((start_now, e_lo + yellow_usable_s))
        onset_lo, onset_hi = e_lo + config.yellow_s + r_lo, e_hi + config.yellow_s + r_hi
    else:  # yellow: its end, the red onset, is exact
        onset_lo, onset_hi = e_lo + r_lo, e_hi + r_hi
    q = q_queue_s if q_next_s is None or live.phase == Phase.GREEN else q_next_s  # at the next onset
    if h.fixed_green:  # each green from its onset bounds: a window per cycle while they overlap
        g = float(h.green_s[0])
        while onset_hi + q < t1_s and onset_lo + g + yellow_usable_s > onset_hi + q:
            out.append((onset_hi + q, onset_lo + g + yellow_usable_s))
            onset_lo += g + config.yellow_s + r_lo
            onset_hi += g + config.yellow_s + r_hi
            q = q_queue_s
    out.append((onset_hi + q, open_end))
    w = np.asarray(out, dtype=float).reshape(-1, 2)
    return w[(w[:, 1] > t0_s) & (w[:, 0] < t1_s)]
