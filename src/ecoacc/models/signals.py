"""Traffic signal models: phase at time t, time to the next change, green and crossing windows.

Convention (see :mod:`ecoacc.config.scenario`): cycle ``n`` starts at
``T_n = offset_s + n * cycle_s``. Its green runs over ``[T_n + X_n, T_n + G)``, its yellow over
``[T_n + G, T_n + G + Y)`` and its red over ``[T_n + G + Y, T_{n+1} + X_{n+1})``, where
``G = cycle_s - yellow_s - red_s`` and ``X_n`` is the red extension of cycle ``n`` (0 for a
fixed-time signal; drawn from ``red_extension_s`` per cycle for an adaptive one). That is the
paper's ``red_extension_model = "fixed-cycle"``.

With ``red_extension_model = "stretch"`` (an uncoordinated actuated controller, e.g. SUMO's
``actuated`` programs) an extension stretches its cycle instead: cycle ``n`` starts at
``T_n = offset_s + n * cycle_s + sum_{0 <= j < n} X_j`` (minus the sum over ``n <= j < 0`` for
``n < 0``), its green runs over ``[T_n + X_n, T_n + X_n + G)`` (full length) and the next cycle
starts ``cycle_s + X_n`` later, so the schedule drifts away from the offset grid for good.

Chance constraint (paper eq. 10-11)
-----------------------------------
The vehicle may cross a stop line only inside ``[green onset + q_eta, green end]`` where
``q_eta = min{x : F(x) >= eta}`` and ``F`` is the CDF of alpha (the delay after green onset
before the vehicle can cross: queue discharge, plus the red extension where that is still
unknown). Then ``P(alpha <= q_eta) >= eta``: the vehicle can cross with probability at least
eta. The paper writes ``F^{-1}(1 - eta)``, which is the same quantile if ``F`` there is read as
the *survival* function ``P(alpha > x)``; with the usual CDF, ``F^{-1}(1 - eta)`` would shrink
the margin as eta grows, which contradicts the paper's own reading of eta as a reliability. We
therefore use ``F^{-1}(eta)`` of the CDF. ``eta = 0`` means no margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from ecoacc.config.scenario import Pmf, SignalConfig

QUANTILE_TOL = 1e-12  # [-] slack on the CDF comparison against eta


class Phase(IntEnum):
    """Signal phase; integer values are used in traces (0 green, 1 yellow, 2 red)."""

    GREEN = 0
    YELLOW = 1
    RED = 2


def pmf_quantile(pmf: Pmf, eta: float) -> float:
    """``min{x : P(alpha <= x) >= eta}`` for the empirical PMF (0 for eta = 0)."""
    if eta <= 0.0:
        return 0.0
    order = np.argsort(pmf.values)
    vals = np.asarray(pmf.values)[order]
    cdf = np.cumsum(np.asarray(pmf.probs)[order])
    idx = int(np.searchsorted(cdf, eta - QUANTILE_TOL, side="left"))
    return float(vals[min(idx, len(vals) - 1)])


def sample_pmf(pmf: Pmf, rng: np.random.Generator, size: int | None = None):
    """Draw from the PMF with an explicit generator."""
    return rng.choice(np.asarray(pmf.values), size=size, p=np.asarray(pmf.probs))


@dataclass(frozen=True)
class SignalTimeline:
    """The realised timing of one signal: its program plus per-cycle red extensions.

    Parameters
    ----------
    config : SignalConfig
        The program.
    extensions_s : dict[int, float]
        Red extension ``X_n`` of cycle ``n`` [s]; cycles not listed have none.
    """

    config: SignalConfig
    extensions_s: dict[int, float] = field(default_factory=dict)
    _shift_s: dict[int, float] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.config.stretches_cycle and self.extensions_s:
            # T_n - (offset + n cycle) for every n the draws cover (+1: the cycle after the last)
            lo, hi = min(self.extensions_s), max(self.extensions_s)
            shift, acc = self._shift_s, 0.0
            for n in range(0, hi + 2):
                shift[n] = acc
                acc += self.extensions_s.get(n, 0.0)
            acc = 0.0
            for n in range(-1, lo - 1, -1):
                acc -= self.extensions_s.get(n, 0.0)
                shift[n] = acc

    def _shift(self, n: int) -> float:
        if not self._shift_s:
            return 0.0
        if n in self._shift_s:
            return self._shift_s[n]
        return self._shift_s[max(self._shift_s)] if n >= 0 else self._shift_s[min(self._shift_s)]

    @classmethod
    def sample(cls, config: SignalConfig, rng: np.random.Generator, horizon_s: float) -> SignalTimeline:
        """A realisation with red extensions drawn for every cycle up to ``horizon_s``.

        The draws are one ``sample_pmf`` call, assigned in cycle order from the cycle before the
        one running at time 0 (so a seed gives the same extension to the same cycle whatever
        the horizon), through the second cycle after the first one starting at or after
        ``horizon_s``.
        """
        if not config.adaptive:
            return cls(config)
        n_max = int(math.ceil((horizon_s - config.offset_s) / config.cycle_s)) + 2
        n_min = int(math.floor(-config.offset_s / config.cycle_s)) - 1
        draws = sample_pmf(config.red_extension_s, rng, size=n_max - n_min + 1)
        return cls(config, {n: float(x) for n, x in zip(range(n_min, n_max + 1), draws, strict=True)})

    # -- cycle arithmetic -------------------------------------------------------------------
    def cycle_index(self, t_s: float) -> int:
        """Index n of the cycle with ``cycle_start_s(n) <= t_s < cycle_start_s(n + 1)``.

        The floor of the quotient can be one off in floating point at an exact boundary, so
        it is corrected against the same ``cycle_start_s`` the phase queries use.
        """
        c = self.config
        n = int(math.floor((t_s - c.offset_s) / c.cycle_s))
        while t_s < self.cycle_start_s(n):  # (stretched cycles: the grid index is only a guess)
            n -= 1
        while t_s >= self.cycle_start_s(n + 1):
            n += 1
        return n

    def cycle_start_s(self, n: int) -> float:
        return self.config.offset_s + n * self.config.cycle_s + self._shift(n)

    def green_onset_s(self, n: int) -> float:
        return self.cycle_start_s(n) + self.extensions_s.get(n, 0.0)

    def green_end_s(self, n: int) -> float:
        if self._shift_s:  # stretch: the green keeps its full length
            return self.green_onset_s(n) + self.config.green_s
        return self.cycle_start_s(n) + self.config.green_s

    def _boundaries(self, n: int) -> tuple[float, float, float, float]:
        """(green onset, yellow onset, red onset, next green onset) of cycle ``n``."""
        g_end = self.green_end_s(n)
        return self.green_onset_s(n), g_end, g_end + self.config.yellow_s, self.green_onset_s(n + 1)

    # -- queries ----------------------------------------------------------------------------
    def phase_at(self, t_s: float) -> Phase:
        """Phase at time ``t_s``."""
        n = self.cycle_index(t_s)
        g_on, y_on, r_on, next_g = self._boundaries(n)
        if t_s < g_on:  # red extension of cycle n still running
            return Phase.RED
        if t_s < y_on:
            return Phase.GREEN
        if t_s < r_on:
            return Phase.YELLOW
        return Phase.RED

    def time_to_change_s(self, t_s: float) -> float:
        """Time from ``t_s`` to the next phase change [s] (> 0)."""
        n = self.cycle_index(t_s)
        g_on, y_on, r_on, next_g = self._boundaries(n)
        for b in (g_on, y_on, r_on):
            if t_s < b:
                return b - t_s
        return next_g - t_s  # in the red (cycle_index: t_s < the next cycle's start <= next_g)

    def green_windows(self, t0_s: float, t1_s: float) -> np.ndarray:
        """Green intervals ``[onset, end)`` that overlap ``[t0_s, t1_s]`` for a positive time (one
        ending at ``t0_s`` or starting at ``t1_s`` does not), as an (n, 2) array."""
        n0 = self.cycle_index(t0_s) - 1
        n1 = self.cycle_index(t1_s) + 1
        out = []
        for n in range(n0, n1 + 1):
            g_on, g_end = self.green_onset_s(n), self.green_end_s(n)
            if g_end > t0_s and g_on < t1_s:
                out.append((g_on, g_end))
        return np.asarray(out, dtype=float).reshape(-1, 2)

    def red_windows(self, t0_s: float, t1_s: float) -> np.ndarray:
        """Red intervals ``[onset, end)`` overlapping ``[t0_s, t1_s]`` for a positive time (for
        plots and checks)."""
        n0 = self.cycle_index(t0_s) - 1
        n1 = self.cycle_index(t1_s) + 1
        out = []
        for n in range(n0, n1 + 1):
            r_on = self.green_end_s(n) + self.config.yellow_s
            r_end = self.green_onset_s(n + 1)
            if r_end > t0_s and r_on < t1_s:
                out.append((r_on, r_end))
        return np.asarray(out, dtype=float).reshape(-1, 2)


@dataclass(frozen=True)
class SignalForecast:
    """What the planner believes about one signal: the program plus what SPaT has revealed.

    ``known_onsets_s`` maps cycle index to an *observed* green onset (so that cycle's red
    extension is no longer uncertain; only the queue delay is).

    A ``"stretch"`` signal (an uncoordinated actuated controller) drifts off its offset grid
    for good, so once an onset is known the schedule is re-anchored on the latest one, ``L``:
    a known onset's green ends ``G`` after it, and the ``k``-th cycle after ``L`` is forecast
    to start at ``L + k cycle_s + (k - 1) E[X]`` (the extensions of the cycles in between at
    their mean; the cycle's own one is in ``alpha``), its green ending ``G`` after that (its
    own extension taken as 0). For ``k = 1`` that is the exact chance constraint and the
    earliest end; for ``k >= 2`` it is an approximation (the in-between extensions can move
    the window either way by up to their spread), kept rather than a conservative bound,
    which could leave no window at all two cycles out. The planner re-solves as the signal's
    SPaT comes in, and the ACC stops for any red whatever the plan. The cycle indices of a
    stretch signal are only labels in observation order (see ``SpatTracker``).
    """

    config: SignalConfig
    known_onsets_s: tuple[tuple[int, float], ...] = ()
    # an actuated signal heard live: its latest SPaT (``ecoacc.models.actuated.LiveTiming``) and
    # the learned history of its controller (``ActuatedHistory``); with both, the windows come
    # from them (``ActuatedHistory.crossing_windows``) instead of the timing sheet
    live: object | None = None
    history: object | None = field(default=None, compare=False)
    # the queue delay alpha the ego's radar showed at ``seen_at_s`` (``ecoacc.models.queue``:
    # 0 for an empty lane, a standing queue's discharge), which replaces the learned one at the
    # green it concerns: the current one if the signal was green then, else the coming one
    seen_queue_s: float | None = None
    seen_at_s: float = 0.0

    @property
    def is_live(self) -> bool:
        """Its windows come from the live SPaT and the history, not from the timing sheet."""
        return self.live is not None and self.history is not None

    def crossing_windows(self, t0_s: float, t1_s: float, eta: float,
                         yellow_margin_s: float | None = None, hold_s: float = 0.0) -> np.ndarray:
        """Intervals ``[onset + q_eta, end]`` of positive length overlapping ``[t0_s, t1_s]`` for a
        positive time (n, 2).

        ``end`` is the green end, or with ``yellow_margin_s`` the red onset less that margin
        (crossing on yellow is legal; never earlier than the green end). ``hold_s``: no window
        opens earlier than this after its onset (the ACC's hold of a red line,
        ``Scenario.crossing_hold_s``; the current green of a live broadcast excepted, which the car
        may cross from now).
        """
        c = self.config
        known = dict(self.known_onsets_s)
        q_unknown = max(pmf_quantile(c.alpha_pmf(), eta), hold_s)  # extension (if adaptive) still random
        q_known = max(pmf_quantile(c.queue_delay_s, eta), hold_s)
        yellow = 0.0 if yellow_margin_s is None else max(c.yellow_s - yellow_margin_s, 0.0)
        seen = None if self.seen_queue_s is None else max(self.seen_queue_s, hold_s)
        # the seen queue with the extension still random (an adaptive signal's onset not yet heard)
        q_seen_unknown = None if seen is None else seen + (pmf_quantile(c.red_extension_s, eta) if c.adaptive else 0.0)
        if self.is_live:
            return self.history.crossing_windows(c, self.live, t0_s, t1_s, eta, q_known, yellow, q_next_s=seen)
        if c.stretches_cycle and known:
            return self._stretch_windows(known, t0_s, t1_s, q_known, q_unknown, yellow, seen, q_seen_unknown)
        nominal = SignalTimeline(c)
        n0 = nominal.cycle_index(t0_s) - 1
        n1 = nominal.cycle_index(t1_s) + 1
        out = []
        for n in range(n0, n1 + 1):
            end = nominal.green_end_s(n) + yellow
            if seen is not None and nominal.green_end_s(n) > self.seen_at_s:  # the green the queue was seen before
                start = known[n] + seen if n in known else nominal.green_onset_s(n) + q_seen_unknown
                seen = None
            else:
                start = known[n] + q_known if n in known else nominal.green_onset_s(n) + q_unknown
            if end > start and end > t0_s and start < t1_s:
                out.append((start, end))
        return np.asarray(out, dtype=float).reshape(-1, 2)

    def _stretch_windows(self, known: dict[int, float], t0_s: float, t1_s: float, q_known: float,
                         q_unknown: float, yellow_s: float = 0.0, seen: float | None = None,
                         seen_unknown: float | None = None) -> np.ndarray:
        c = self.config
        green = c.green_s + yellow_s  # the usable part of the yellow counts like green
        mean_x = float(np.dot(c.red_extension_s.values, c.red_extension_s.probs))

        def queue(onset: float, q: float, q_seen: float | None) -> float:
            nonlocal seen
            if seen is not None and onset + c.green_s > self.seen_at_s:  # the green the queue was seen before
                seen = None
                return q_seen
            return q

        out = []
        for n in sorted(known):
            start, end = known[n] + queue(known[n], q_known, seen), known[n] + green
            if end > start and end > t0_s and start < t1_s:
                out.append((start, end))
        last = known[max(known)]
        k = 1
        while True:
            onset = last + k * c.cycle_s + (k - 1) * mean_x
            q = queue(onset, q_unknown, seen_unknown)
            if onset + q >= t1_s:
                break
            start, end = onset + q, onset + green
            if end > start and end > t0_s:
                out.append((start, end))
            k += 1
        return np.asarray(out, dtype=float).reshape(-1, 2)

    def signature(self, t0_s: float, t1_s: float, eta: float, yellow_margin_s: float | None = None,
                  hold_s: float = 0.0) -> bytes:
        """Bytes identifying the windows (to detect which signals changed between solves)."""
        return np.round(self.crossing_windows(t0_s, t1_s, eta, yellow_margin_s, hold_s), 6).tobytes()
