"""Per-intersection distributions from signal logs (paper §III-A, Fig. 5).

Queue-discharge delay alpha (paper eq. 10), per cycle of the main phase (default NEMA 2)
-----------------------------------------------------------------------------------------
Let ``g`` be a begin-green event (1) of the phase and ``e`` the next begin-yellow (8). On each
stop-bar detector channel, the *standing queue* is the platoon of actuations that starts at
``g`` and continues while vehicles follow at saturation headways:

* its first vehicle is on the detector at ``g`` (it waited over the loop) or switches it on
  (82) within ``first_vehicle_s`` after ``g``; otherwise there was no queue and alpha is 0;
* the second vehicle switches the detector on within ``startup_headway_s`` of the first (the
  start-up headway is longer), each next one within ``queue_headway_s`` of the previous one's
  on-event (on-to-on headways at saturation flow);
* the platoon ends at the first larger headway (or at ``e``).

alpha on that channel is the time from ``g`` until the last vehicle of the platoon switched the
detector off (81), i.e. until the stop bar is free for a vehicle that arrives behind the
queue, capped at ``e - g``. The cycle's alpha is the largest over the channels used (default:
every channel in the log; channel 1 alone is the ego's lane), rounded to the nearest
``bin_s``. The PMF is the relative frequency of each rounded value, the CDF its cumulative sum.

Red duration (actuated signals): from begin red clearance (10, end of the yellow) to the next
begin green (1) of the phase. The red extension of a cycle is the red duration minus the
nominal red (the scenario's ``red_s``, else the shortest observed red), clipped at 0 and
rounded to ``bin_s``; a signal is written as ``adaptive`` when any extension is > 0.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ecoacc.config.scenario import Pmf, Scenario, scenario_to_toml
from ecoacc.errors import ConfigError
from ecoacc.history.atspm import (
    EVENT_BEGIN_GREEN,
    EVENT_BEGIN_RED_CLEARANCE,
    EVENT_BEGIN_YELLOW,
    EVENT_DETECTOR_OFF,
    EVENT_DETECTOR_ON,
    MAIN_PHASE,
    SignalLog,
)

QUEUE_HEADWAY_S = 2.5  # [s] on-to-on headway within a discharging queue: saturation headway
# ~1.8-2.2 s (HCM 6th ed. ch. 19, 1800-1900 veh/h/lane) plus margin; a larger one means the
# vehicle arrived after the queue had cleared
STARTUP_HEADWAY_S = 4.0  # [s] allowed headway of the 2nd queued vehicle (start-up lost time;
# SUMO Krauss start-up headways are 3.0-3.5 s)
FIRST_VEHICLE_S = 4.0  # [s] the first queued vehicle reaches the stop bar this soon (start-up)
BIN_S = 1.0  # [s] resolution of the PMFs (the paper's Fig. 5 uses 1 s bins)
ROUND_DIGITS = 9


@dataclass(frozen=True)
class IntersectionDistributions:
    """What the logs say about one intersection."""

    queue_delay_s: Pmf  # alpha, the queue-discharge delay after green onset
    n_cycles: int  # cycles behind queue_delay_s
    red_duration_s: Pmf | None  # observed red durations (None: no complete red in the log)
    red_extension_s: Pmf  # red duration minus the nominal red (>= 0)
    adaptive: bool  # some red lasted longer than the nominal red
    samples_s: np.ndarray = dataclasses.field(repr=False, default_factory=lambda: np.zeros(0))

    def cdf(self) -> tuple[np.ndarray, np.ndarray]:
        """(values, CDF) of the queue delay."""
        return np.asarray(self.queue_delay_s.values), np.cumsum(self.queue_delay_s.probs)


def pmf_from_samples(samples: Sequence[float], bin_s: float = BIN_S) -> Pmf:
    """Empirical PMF of samples rounded to ``bin_s`` (exact relative frequencies)."""
    x = np.asarray(samples, dtype=float)
    if x.size == 0:
        raise ConfigError("samples", [], "at least one sample")
    binned = np.round(np.round(x / bin_s) * bin_s, ROUND_DIGITS)
    vals, counts = np.unique(binned, return_counts=True)
    probs = counts / counts.sum()
    return Pmf(values=tuple(float(v) for v in vals), probs=tuple(float(p) for p in probs))


def queue_delays(
    log: SignalLog,
    *,
    phase: int = MAIN_PHASE,
    channels: Sequence[int] | None = None,
    queue_headway_s: float = QUEUE_HEADWAY_S,
    startup_headway_s: float = STARTUP_HEADWAY_S,
    first_vehicle_s: float = FIRST_VEHICLE_S,
) -> np.ndarray:
    """alpha of every complete cycle (begin green followed by begin yellow) [s]."""
    greens = log.select(EVENT_BEGIN_GREEN, phase)
    yellows = log.select(EVENT_BEGIN_YELLOW, phase)
    det = (log.code == EVENT_DETECTOR_ON) | (log.code == EVENT_DETECTOR_OFF)
    chans = sorted(set(log.parameter[det].tolist())) if channels is None else list(channels)
    per_channel = []
    for ch in chans:
        m = det & (log.parameter == ch)
        per_channel.append((log.t_s[m], log.code[m] == EVENT_DETECTOR_ON))
    out = []
    for g in greens:
        later = yellows[yellows > g]
        if later.size == 0:
            break  # the last green has no end in the log
        end = float(later[0])
        alpha = 0.0
        for t, is_on in per_channel:
            alpha = max(alpha, _channel_delay(t, is_on, g, end, queue_headway_s,
                                              startup_headway_s, first_vehicle_s))
        out.append(min(alpha, end - g))
    return np.asarray(out, dtype=float)


def _channel_delay(t, is_on, g, end, headway, startup, first) -> float:
    i0 = int(np.searchsorted(t, g, side="left"))
    occupied = i0 > 0 and bool(is_on[i0 - 1])  # a vehicle waits over the loop at green onset
    last_on = g if occupied else None
    n_queued = 1 if occupied else 0
    last_off = None
    i = i0
    while i < len(t) and t[i] < end:
        if is_on[i]:
            if last_on is None:
                limit = g + first
            else:
                limit = last_on + (startup if n_queued == 1 else headway)
            if t[i] > limit:
                break
            last_on, last_off = t[i], None
            n_queued += 1
        elif last_on is not None:
            last_off = t[i]
        i += 1
    if last_on is None:
        return 0.0
    if last_off is None:  # still on the loop when the platoon ended: free once it leaves
        nxt = np.flatnonzero(~is_on[i0:]) + i0
        nxt = nxt[t[nxt] >= last_on]
        last_off = float(t[nxt[0]]) if nxt.size else end
    return float(last_off - g)


def red_durations(log: SignalLog, *, phase: int = MAIN_PHASE) -> np.ndarray:
    """Red durations [s]: begin red clearance (10) to the next begin green (1)."""
    reds = log.select(EVENT_BEGIN_RED_CLEARANCE, phase)
    greens = log.select(EVENT_BEGIN_GREEN, phase)
    out = []
    for r in reds:
        nxt = greens[greens > r]
        if nxt.size:
            out.append(float(nxt[0] - r))
    return np.asarray(out, dtype=float)


def estimate_distributions(
    logs: Sequence[SignalLog],
    *,
    nominal_red_s: Sequence[float] | None = None,
    phase: int = MAIN_PHASE,
    channels: Sequence[int] | None = None,
    bin_s: float = BIN_S,
    queue_headway_s: float = QUEUE_HEADWAY_S,
    startup_headway_s: float = STARTUP_HEADWAY_S,
    first_vehicle_s: float = FIRST_VEHICLE_S,
) -> tuple[IntersectionDistributions, ...]:
    """The queue-delay PMF/CDF and red-duration PMF of each intersection (module docstring).

    Raises
    ------
    ConfigError
        If a log has no complete cycle of ``phase``.
    """
    if nominal_red_s is not None and len(nominal_red_s) != len(logs):
        raise ConfigError("nominal_red_s", list(nominal_red_s), f"{len(logs)} values, one per log")
    out = []
    for i, log in enumerate(logs):
        alphas = queue_delays(log, phase=phase, channels=channels,
                              queue_headway_s=queue_headway_s,
                              startup_headway_s=startup_headway_s,
                              first_vehicle_s=first_vehicle_s)
        if alphas.size == 0:
            raise ConfigError(f"logs[{i}]", log.source or f"log {i}",
                              f"a log with a complete cycle of phase {phase} (events 1 then 8)")
        reds = red_durations(log, phase=phase)
        red_pmf = pmf_from_samples(reds, bin_s) if reds.size else None
        if reds.size:
            base = float(nominal_red_s[i]) if nominal_red_s is not None else float(reds.min())
            ext = np.clip(reds - base, 0.0, None)
            ext_pmf = pmf_from_samples(ext, bin_s)
        else:
            ext_pmf = Pmf()
        out.append(IntersectionDistributions(
            queue_delay_s=pmf_from_samples(alphas, bin_s), n_cycles=int(alphas.size),
            red_duration_s=red_pmf, red_extension_s=ext_pmf,
            adaptive=ext_pmf.max > 0.0, samples_s=alphas,
        ))
    return tuple(out)


def scenario_with_distributions(
    scenario: Scenario, dists: Sequence[IntersectionDistributions], *, source: str = "",
    red_extension_model: str = "fixed-cycle",
) -> Scenario:
    """The scenario with each signal's ``queue_delay_s`` (and ``adaptive``/``red_extension_s``).

    ``red_extension_model`` is written for the adaptive signals: ``"stretch"`` for logs of an
    uncoordinated actuated controller (SUMO's ``actuated`` programs), whose extensions stretch
    the cycle, ``"fixed-cycle"`` (the paper's model) for a coordinated one.
    """
    if len(dists) != len(scenario.signals):
        raise ConfigError("dists", len(dists), f"{len(scenario.signals)} intersections")
    signals = []
    for i, (sig, d) in enumerate(zip(scenario.signals, dists, strict=True)):
        note = source or "estimated from signal logs (ecoacc.history)"
        try:
            signals.append(dataclasses.replace(
                sig, queue_delay_s=d.queue_delay_s, adaptive=d.adaptive,
                red_extension_s=d.red_extension_s if d.adaptive else Pmf(),
                red_extension_model=red_extension_model if d.adaptive else "fixed-cycle",
                source=f"{sig.source}; queue delay{' and red extension' if d.adaptive else ''} "
                       f"{note} ({d.n_cycles} cycles)".lstrip("; "),
            ))
        except ConfigError as exc:
            raise ConfigError(f"signals[{i}]", sig.name or i,
                              f"distributions that fit the signal's green ({exc})") from None
    return scenario.replace(signals=tuple(signals))


def write_scenario_with_distributions(
    scenario: Scenario, dists: Sequence[IntersectionDistributions], path: Path | str,
    *, source: str = "",
) -> Path:
    """Write the scenario TOML with the learned distributions (``plan``/``run`` read it)."""
    sc = scenario_with_distributions(scenario, dists, source=source)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(scenario_to_toml(sc), "utf-8")
    tmp.replace(path)
    return path
