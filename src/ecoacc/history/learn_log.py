"""A signal's timing and distributions learned from its controller's real log (paper §III-A).

What is learned, for one phase ``P`` (the ego's movement) of one controller
-----------------------------------------------------------------------------
A *complete cycle* of ``P`` is the interval between two consecutive begin-green events (1) of
``P`` that holds, in this order, a begin yellow (8) and a begin red clearance (10) of ``P``
(the end of red clearance, 11, is used when logged). Every figure below is taken over the
complete cycles, so each has the same sample count ``n_cycles``:

- cycle: the interval between the two green onsets. ``cycle_s`` is its median (a
  coordinated-actuated controller returns to the coordinated green early when the side
  street gaps out, and rests in it when nobody calls: single intervals vary, the median
  is the controller's typical cycle); the spread is given as the 25 %/75 % quantiles;
- split: green = 1 to 8, yellow = 8 to 10, red = 10 to the next 1 (red clearance and the red
  that follows it), each as its median; per cycle they add up to the cycle exactly;
- nominal red: the shortest red of the log, the scenario's ``red_s`` (the red of a cycle in
  which nothing held the phase back); the scenario's ``yellow_s`` is the median yellow and its
  green is ``cycle_s - yellow_s - red_s``;
- red extension (the scenario's ``red_extension_s``, paper §III-A): per cycle, the red minus
  the nominal red, as a PMF in ``bin_s`` bins; the signal is ``adaptive`` when some extension
  is > 0, with the paper's ``fixed-cycle`` model (the green onset of a cycle is delayed by its
  extension, the cycle grid stays);
- queue delay alpha (``queue_delay_s``, eq. 10): per cycle, the time from the green onset
  until the standing queue over the phase's stop-bar detectors has discharged, i.e. until the
  last vehicle of the saturation-headway platoon that starts at green left the detector (the
  definition and headways of :mod:`ecoacc.history.estimate`, whose :func:`queue_delays` this
  module calls), the largest over the channels, as a PMF in ``bin_s`` bins;
- offset: the nominal green onset (begin red clearance + nominal red) of the first complete
  cycle that starts at or after the reference time ``start``, in seconds after ``start``,
  reduced modulo ``cycle_s``: the scenario's ``offset_s`` when its ``t = 0`` is ``start``.

Sample size: fewer than :data:`MIN_CYCLES_WARN` cycles gives a warning (logged, and kept in
:attr:`LearnedSignal.warnings` and the written JSON): the planner's chance constraint reads the
PMFs' upper tail (its reliability is 0.8 by default; 0.9 reads the top 10 %), and with ``n``
cycles the top 10 % rest on ``n / 10`` cycles, fewer than 3 below 30 cycles. Fewer than :data:`MIN_CYCLES` is an error.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np

from ecoacc.config.scenario import Pmf, Scenario, SignalConfig, scenario_to_toml
from ecoacc.errors import ConfigError
from ecoacc.history.atspm import (
    EVENT_BEGIN_GREEN,
    EVENT_BEGIN_RED_CLEARANCE,
    EVENT_BEGIN_YELLOW,
    EVENT_DETECTOR_OFF,
    EVENT_DETECTOR_ON,
    EVENT_END_RED_CLEARANCE,
    SignalLog,
)
from ecoacc.history.estimate import BIN_S, IntersectionDistributions, pmf_from_samples, queue_delays
from ecoacc.io import atomic_write_files, to_json

LOG = logging.getLogger(__name__)
MIN_CYCLES = 3  # [-] fewest complete cycles learned from (a median and a spread need three)
MIN_CYCLES_WARN = 30  # [-] fewer cycles: the PMFs' top 10 % rest on fewer than 3 cycles
TIME_DIGITS = 3  # learned times are rounded to the millisecond (logs have 0.1 s resolution)
QUANTILES = (0.1, 0.5, 0.9)  # PMF quantiles reported


@dataclass(frozen=True)
class Cycles:
    """Event times [s] of the complete cycles of one phase (module docstring), one per cycle."""

    green_on_s: np.ndarray  # begin green (1)
    yellow_on_s: np.ndarray  # begin yellow (8)
    red_on_s: np.ndarray  # begin red clearance (10)
    red_clearance_end_s: np.ndarray  # end red clearance (11); NaN where not logged
    next_green_s: np.ndarray  # the next begin green (1)
    index: np.ndarray  # position of each cycle's green among all greens of the phase

    def __len__(self) -> int:
        return len(self.green_on_s)


def complete_cycles(log: SignalLog, phase: int) -> Cycles:
    """The complete cycles of ``phase`` (module docstring)."""
    greens = log.select(EVENT_BEGIN_GREEN, phase)
    yellows = log.select(EVENT_BEGIN_YELLOW, phase)
    reds = log.select(EVENT_BEGIN_RED_CLEARANCE, phase)
    ends = log.select(EVENT_END_RED_CLEARANCE, phase)
    rows = []
    for i, (g, nxt) in enumerate(zip(greens[:-1], greens[1:], strict=True)):
        y = yellows[(yellows >= g) & (yellows <= nxt)]
        if y.size == 0:
            continue
        r = reds[(reds >= y[0]) & (reds <= nxt)]
        if r.size == 0:
            continue
        e = ends[(ends >= r[0]) & (ends <= nxt)]
        rows.append((g, y[0], r[0], e[0] if e.size else np.nan, nxt, i))
    arr = np.array(rows, dtype=float).reshape(-1, 6)
    return Cycles(*(arr[:, k] for k in range(5)), index=arr[:, 5].astype(int))


@dataclass(frozen=True)
class LearnedSignal:
    """What one controller's log says about one phase (module docstring)."""

    phase: int
    channels: tuple[int, ...]  # stop-bar detector channels of the queue delay
    n_cycles: int  # complete cycles: the sample count of every figure below
    cycle_s: float  # median cycle
    cycle_q25_s: float
    cycle_q75_s: float
    green_s: float  # median green (1 to 8)
    yellow_s: float  # median yellow (8 to 10)
    red_s: float  # median red (10 to the next 1)
    red_clearance_s: float | None  # median red clearance (10 to 11); None if 11 is not logged
    nominal_red_s: float  # shortest red: the scenario's red_s
    offset_s: float  # the scenario's offset_s for t = 0 at ``start``
    start: datetime  # the reference time of offset_s
    red_extension_s: Pmf
    queue_delay_s: Pmf
    source: str
    first_event: datetime
    last_event: datetime
    warnings: tuple[str, ...] = ()
    red_extension_samples_s: np.ndarray = dataclasses.field(repr=False, default_factory=lambda: np.zeros(0))
    queue_delay_samples_s: np.ndarray = dataclasses.field(repr=False, default_factory=lambda: np.zeros(0))

    @property
    def adaptive(self) -> bool:
        """Some red lasted longer than the nominal red."""
        return self.red_extension_s.max > 0.0

    @property
    def scenario_green_s(self) -> float:
        """The scenario's green: cycle less yellow less nominal red [s]."""
        return round(self.cycle_s - self.yellow_s - self.nominal_red_s, TIME_DIGITS)

    def distributions(self) -> IntersectionDistributions:
        """The queue-delay and red PMFs as :func:`~ecoacc.plotting.history.plot_distributions` draws them."""
        reds = self.nominal_red_s + self.red_extension_samples_s
        return IntersectionDistributions(
            queue_delay_s=self.queue_delay_s, n_cycles=self.n_cycles, red_duration_s=pmf_from_samples(reds),
            red_extension_s=self.red_extension_s, adaptive=self.adaptive, samples_s=self.queue_delay_samples_s)

    def signal_config(self, base: SignalConfig) -> SignalConfig:
        """``base`` (position, name, control) with the learned timing and distributions.

        Raises
        ------
        ConfigError
            If they do not fit the scenario model (e.g. a queue delay plus red extension not
            shorter than the green, or an actuation that does not fit the learned red).
        """
        note = (f"cycle, split, offset, queue delay and red extension learned from {self.source}, "
                f"phase {self.phase}, detectors {', '.join(map(str, self.channels))}, "
                f"{self.n_cycles} cycles {self.first_event:%Y-%m-%d %H:%M}-{self.last_event:%H:%M}, "
                f"t = 0 at {self.start:%Y-%m-%d %H:%M:%S}")
        return dataclasses.replace(
            base, cycle_s=self.cycle_s, red_s=self.nominal_red_s, yellow_s=self.yellow_s,
            offset_s=self.offset_s, queue_delay_s=self.queue_delay_s, adaptive=self.adaptive,
            red_extension_s=self.red_extension_s if self.adaptive else Pmf(),
            red_extension_model="fixed-cycle", source=note)

    def summary(self) -> dict[str, Any]:
        """The learned figures and sample counts, JSON-ready."""
        def pmf(p: Pmf, samples: np.ndarray) -> dict[str, Any]:
            q = np.round(np.quantile(samples, QUANTILES), TIME_DIGITS) if samples.size else [None] * len(QUANTILES)
            return {"values_s": list(p.values), "probs": list(p.probs), "mean_s": p.mean, "std_s": p.std,
                    "max_s": p.max, "n_samples": int(samples.size),
                    **{f"q{round(100 * k)}_s": (None if v is None else float(v)) for k, v in zip(QUANTILES, q,
                                                                                               strict=True)}}
        return {
            "source": self.source, "phase": self.phase, "detector_channels": list(self.channels),
            "first_event": self.first_event.isoformat(), "last_event": self.last_event.isoformat(),
            "start": self.start.isoformat(), "n_cycles": self.n_cycles,
            "cycle_s": {"median": self.cycle_s, "q25": self.cycle_q25_s, "q75": self.cycle_q75_s},
            "split_median_s": {"green": self.green_s, "yellow": self.yellow_s, "red": self.red_s,
                               "red_clearance": self.red_clearance_s},
            "scenario_timing_s": {"cycle_s": self.cycle_s, "green_s": self.scenario_green_s,
                                  "yellow_s": self.yellow_s, "red_s": self.nominal_red_s,
                                  "offset_s": self.offset_s, "adaptive": self.adaptive},
            "red_extension_s": pmf(self.red_extension_s, self.red_extension_samples_s),
            "queue_delay_s": pmf(self.queue_delay_s, self.queue_delay_samples_s),
            "warnings": list(self.warnings),
        }


def _t(x: float) -> float:
    return round(float(x), TIME_DIGITS)


def learn_signal(
    log: SignalLog,
    phase: int,
    channels: Sequence[int],
    *,
    start: datetime | None = None,
    bin_s: float = BIN_S,
) -> LearnedSignal:
    """Learn ``phase``'s cycle, split, offset, red extension and queue delay (module docstring).

    ``start``: the clock time the scenario's ``t = 0`` stands for (default: the log's first
    event); give the same one to every intersection of a corridor.

    Raises
    ------
    ConfigError
        Naming ``phase`` (no events of it, or fewer than :data:`MIN_CYCLES` complete cycles),
        ``detector`` (none given, or a channel without on/off events in the log) or ``start``
        (no complete cycle after it).
    """
    if len(log) == 0:
        raise ConfigError("log", log.source, "a log with events")
    phase_events = np.isin(log.code, (EVENT_BEGIN_GREEN, EVENT_BEGIN_YELLOW, EVENT_BEGIN_RED_CLEARANCE))
    logged = sorted({int(p) for p in log.parameter[phase_events]})
    if int(phase) not in logged:
        raise ConfigError("phase", phase, "a phase with green/yellow/red events (1, 8, 10) in the log: "
                          + (", ".join(map(str, logged)) or "none logged"))
    if not channels:
        raise ConfigError("detector", [], f"the stop-bar detector channel(s) of phase {phase} "
                          "(--detector CH, or --detectors CONFIG)")
    det = np.isin(log.code, (EVENT_DETECTOR_ON, EVENT_DETECTOR_OFF))
    with_events = {int(c) for c in log.parameter[det]}
    silent = [int(c) for c in channels if int(c) not in with_events]
    if silent:
        raise ConfigError("detector", silent, "detector channels with on/off events (81/82) in the log: "
                          + (", ".join(map(str, sorted(with_events))) or "none logged"))
    cyc = complete_cycles(log, phase)
    if len(cyc) < MIN_CYCLES:
        raise ConfigError("phase", phase, f"a phase with at least {MIN_CYCLES} complete cycles (1, 8, 10, "
                          f"then the next 1) in the log; it has {len(cyc)}")
    cycle = cyc.next_green_s - cyc.green_on_s
    green = cyc.yellow_on_s - cyc.green_on_s
    yellow = cyc.red_on_s - cyc.yellow_on_s
    red = cyc.next_green_s - cyc.red_on_s
    clear = cyc.red_clearance_end_s - cyc.red_on_s
    alphas_all = queue_delays(log, phase=phase, channels=list(channels))
    alphas = np.round(alphas_all[cyc.index], TIME_DIGITS)  # one per green; complete cycles only
    nominal_red = _t(red.min())
    ext = np.round(red - nominal_red, TIME_DIGITS)
    cycle_s = _t(np.median(cycle))
    start = start or (log.start + timedelta(seconds=float(log.t_s[0])))
    start_s = (start - log.start).total_seconds()
    after = np.flatnonzero(cyc.green_on_s >= start_s)
    if after.size == 0:
        raise ConfigError("start", start.isoformat(sep=" "),
                          f"a time before the last complete cycle of phase {phase} in the log "
                          f"(its green at {log.start + timedelta(seconds=float(cyc.green_on_s[-1]))})")
    onset = cyc.red_on_s[after[0]] + nominal_red
    offset = _t((onset - start_s) % cycle_s)
    warnings = []
    if len(cyc) < MIN_CYCLES_WARN:
        warnings.append(f"phase {phase}: only {len(cyc)} complete cycles (fewer than {MIN_CYCLES_WARN}): "
                        "the PMFs' upper tails, which the chance constraint reads, rest on fewer than 3 cycles")
    for w in warnings:
        LOG.warning("small sample: %s: %s", log.source, w)
    ok = ~np.isnan(clear)
    return LearnedSignal(
        phase=int(phase), channels=tuple(int(c) for c in channels), n_cycles=len(cyc),
        cycle_s=cycle_s, cycle_q25_s=_t(np.quantile(cycle, 0.25)), cycle_q75_s=_t(np.quantile(cycle, 0.75)),
        green_s=_t(np.median(green)), yellow_s=_t(np.median(yellow)), red_s=_t(np.median(red)),
        red_clearance_s=_t(np.median(clear[ok])) if ok.any() else None,
        nominal_red_s=nominal_red, offset_s=offset, start=start,
        red_extension_s=pmf_from_samples(ext, bin_s), queue_delay_s=pmf_from_samples(alphas, bin_s),
        source=log.source or "a signal log",
        first_event=log.start + timedelta(seconds=float(log.t_s[0])),
        last_event=log.start + timedelta(seconds=float(log.t_s[-1])),
        warnings=tuple(warnings), red_extension_samples_s=ext, queue_delay_samples_s=alphas,
    )


def scenario_with_learned_signal(scenario: Scenario, index: int, learned: LearnedSignal) -> Scenario:
    """``scenario`` with signal ``index`` (0-based) replaced by the learned timing and PMFs.

    Raises
    ------
    ConfigError
        Naming ``index`` when the scenario has no such signal, or ``signals[index]`` when the
        learned figures do not fit the scenario model.
    """
    n = len(scenario.signals)
    if not 0 <= index < n:
        raise ConfigError("index", index + 1, f"a signal of the scenario: 1..{n}")
    base = scenario.signals[index]
    try:
        sig = learned.signal_config(base)
    except ConfigError as exc:
        raise ConfigError(f"signals[{index}]", base.name or index + 1,
                          f"learned timing and distributions that fit the scenario model ({exc})") from None
    signals = list(scenario.signals)
    signals[index] = sig
    what = f"signal {index + 1} learned from {Path(learned.source).name or learned.source}"
    return scenario.replace(signals=tuple(signals),
                            description=f"{scenario.description}; {what}" if scenario.description else what)


def summary_path(out: Path | str, index: int) -> Path:
    """The JSON of learned figures written beside ``out``: ``<stem>.signal<K>.json`` (K 1-based)."""
    out = Path(out)
    return out.with_name(f"{out.stem}.signal{index + 1}.json")


def write_learned_scenario(
    scenario: Scenario, index: int, learned: LearnedSignal, out: Path | str, *, command: str = ""
) -> tuple[Path, Path]:
    """Write the scenario with signal ``index`` learned (TOML) and the learned figures (JSON).

    The TOML's header comment records the command, the log and the sample count; the signal's
    ``source`` keeps them too, so a corridor learned one signal at a time (each output the next
    step's scenario) records every step. Both files are written atomically, together.
    """
    learned_sc = scenario_with_learned_signal(scenario, index, learned)
    out = Path(out)
    js = summary_path(out, index)
    head = [f"Signal {index + 1} learned from a controller log by: {command or 'learn_signal'}",
            f"{learned.source}, phase {learned.phase}, {learned.n_cycles} complete cycles, "
            f"figures and sample counts in {js.name}"]
    head += [f"warning: {w}" for w in learned.warnings]
    toml = "".join(f"# {ln}\n" for ln in head) + "\n" + scenario_to_toml(learned_sc)
    data = {"command": command, "signal_index": index + 1, "signal_name": learned_sc.signals[index].name,
            "scenario": str(out), **learned.summary()}
    paths = atomic_write_files(out.parent, [
        (js.name, lambda fh: fh.write((to_json(data) + "\n").encode("utf-8"))),
        (out.name, lambda fh: fh.write(toml.encode("utf-8"))),
    ])
    return paths[1], paths[0]
