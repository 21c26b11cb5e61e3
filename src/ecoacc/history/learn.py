"""From SUMO history to a scenario with learned distributions: ``ecoacc history simulate``.

:func:`learn_history` runs the corridor without the ego (:func:`~ecoacc.history.run_history`),
writes the ATSPM logs, estimates each intersection's queue-delay PMF/CDF (and, on actuated
signals, the red extension), and writes ``distributions.csv``, the Fig. 5 plot and a scenario
TOML whose header comment records the command, seed and date that produced it.

Lanes: ``"ego"`` (default) measures the queue on the ego's lane only (stop-bar channel 1, the
right eastbound lane, which the ego never leaves): a queue in the left lane does not hold the
ego back. ``"all"`` takes the larger delay of both lanes (the estimator's default).

Overflow cycles: a cycle whose standing queue had not cleared the stop bar by the end of the
green (alpha rounds to the green duration: the ego could not cross in that green at all) does
not fit the scenario model, which needs every delay shorter than the green. By default such a
cycle is an error (:func:`check_fits_green`); with ``clip_overflow=True`` it is counted in the
last bin before the green ends (``green - bin``), and the number of clipped cycles is recorded
in the scenario header and each signal's ``source``.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime as _dt
import io
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ecoacc.choices import HISTORY_LANES
from ecoacc.config.scenario import Scenario, scenario_to_toml
from ecoacc.errors import ConfigError
from ecoacc.history.estimate import (
    BIN_S,
    IntersectionDistributions,
    estimate_distributions,
    pmf_from_samples,
    scenario_with_distributions,
)
from ecoacc.history.learn_log import MIN_CYCLES_WARN
from ecoacc.history.run import read_history, run_history
from ecoacc.io import atomic_write_text
from ecoacc.plotting.history import plot_distributions

LOG = logging.getLogger(__name__)

EGO_LANE_CHANNEL = 1  # stop-bar detector channel of the ego's (right) lane
DISTRIBUTIONS_FILE = "distributions.csv"
FIGURE_FILE = "queue_delay_fig5.png"
SCENARIO_FILE = "scenario.toml"


@dataclass(frozen=True)
class HistoryResult:
    """What :func:`learn_history` learned and wrote."""

    scenario: Scenario  # with the learned distributions
    distributions: tuple[IntersectionDistributions, ...]
    logs: tuple[Path, ...]  # ATSPM logs, one per intersection
    paths: tuple[Path, ...]  # every file written (logs first, scenario last)


def check_fits_green(scenario: Scenario, dists: Sequence[IntersectionDistributions]) -> None:
    """Raise a one-line ConfigError if a learned delay is not shorter than the signal's green."""
    for i, (sig, d) in enumerate(zip(scenario.signals, dists, strict=True)):
        worst = d.queue_delay_s.max + (d.red_extension_s.max if d.adaptive else 0.0)
        if worst >= sig.green_s:
            n_over = _n_overflow(d, sig.green_s)
            raise ConfigError(
                f"signals[{i}] ({sig.name or i})", f"learned delay {worst:g} s",
                f"a queue delay (plus red extension) shorter than its green {sig.green_s:g} s; "
                f"{n_over} of its {d.n_cycles} cycles did not clear the queue within the green "
                "(lower the demand, lengthen that green, or clip them: --clip-overflow)",
            )


def _n_overflow(d: IntersectionDistributions, green_s: float, bin_s: float = BIN_S) -> int:
    """Cycles whose rounded delay is not shorter than the green."""
    rounded = np.round(d.samples_s / bin_s) * bin_s
    return int(np.sum(rounded >= green_s - 1e-9))


def clip_overflow_cycles(
    scenario: Scenario, dists: Sequence[IntersectionDistributions], bin_s: float = BIN_S
) -> tuple[tuple[IntersectionDistributions, ...], tuple[int, ...]]:
    """Put overflow cycles into the last bin before the green ends; also the clipped counts."""
    out, counts = [], []
    for sig, d in zip(scenario.signals, dists, strict=True):
        top = sig.green_s - bin_s - (d.red_extension_s.max if d.adaptive else 0.0)
        n = int(np.sum(np.round(d.samples_s / bin_s) * bin_s > top + 1e-9))
        counts.append(n)
        if n:
            samples = np.minimum(d.samples_s, top)
            d = dataclasses.replace(d, queue_delay_s=pmf_from_samples(samples, bin_s),
                                    samples_s=samples)
        out.append(d)
    return tuple(out), tuple(counts)


def distributions_csv(scenario: Scenario, dists: Sequence[IntersectionDistributions]) -> str:
    """PMF and CDF of each intersection: one row per (signal, kind, value)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["signal_index", "signal_name", "kind", "value_s", "pmf", "cdf", "n_cycles"])
    for i, (sig, d) in enumerate(zip(scenario.signals, dists, strict=True)):
        kinds = [("queue_delay", d.queue_delay_s)]
        if d.adaptive:
            kinds.append(("red_extension", d.red_extension_s))
        for kind, pmf in kinds:
            for v, p, c in zip(pmf.values, pmf.probs, np.cumsum(pmf.probs), strict=True):
                w.writerow([i, sig.name, kind, f"{v:g}", f"{p:.6g}", f"{c:.6g}", d.n_cycles])
    return buf.getvalue()


def scenario_header(command: str, seed: int, hours: float, signals: str, lanes: str,
                    dists: Sequence[IntersectionDistributions], date: str,
                    clipped: Sequence[int] = ()) -> str:
    """The provenance comment written at the top of the learned scenario TOML."""
    lines = [
        f"Learned from SUMO signal history by: {command}",
        f"seed {seed}, {hours:g} simulated hours, {signals} signals, lanes={lanes}, date {date}",
        "queue_delay_s: per cycle, time from begin green until the standing queue on "
        + ("the ego's lane (stop-bar channel 1)" if lanes == "ego" else "either lane")
        + " has cleared the stop bar (ecoacc.history.estimate)",
    ]
    clipped = list(clipped) or [0] * len(dists)
    lines += [f"  signal {i + 1}: mean {d.queue_delay_s.mean:.2f} s, std "
              f"{d.queue_delay_s.std:.2f} s, max {d.queue_delay_s.max:g} s, "
              f"{d.n_cycles} cycles"
              + (f" ({n} overflow cycle(s): queue not cleared in the green, clipped to "
                 f"green - {BIN_S:g} s)" if n else "")
              for i, (d, n) in enumerate(zip(dists, clipped, strict=True))]
    return "".join(f"# {ln}\n" for ln in lines) + "\n"


def learn_history(
    scenario: Scenario,
    hours: float,
    seed: int,
    out_dir: Path | str,
    *,
    signals: str = "fixed",
    lanes: str = "ego",
    clip_overflow: bool = False,
    name: str | None = None,
    command: str = "",
    progress: Callable[[float, float], None] | None = None,
) -> HistoryResult:
    """Run the history, learn the distributions and write every output (module docstring).

    Raises
    ------
    ConfigError
        For bad options, or if a learned delay is not shorter than its signal's green.
    """
    if lanes not in HISTORY_LANES:
        raise ConfigError("lanes", lanes, "one of " + ", ".join(map(repr, HISTORY_LANES)))
    out = Path(out_dir)
    logs = run_history(scenario, hours, seed, out, signals=signals, progress=progress)
    channels = [EGO_LANE_CHANNEL] if lanes == "ego" else None
    dists = estimate_distributions(read_history(out, len(scenario.signals)),
                                   nominal_red_s=[s.red_s for s in scenario.signals],
                                   channels=channels)
    for i, d in enumerate(dists):
        if d.n_cycles < MIN_CYCLES_WARN:
            LOG.warning("small sample: signal %d: only %d complete cycles in %g h (fewer than %d): the PMF's "
                        "upper tail, which the chance constraint reads, rests on fewer than 3 cycles; "
                        "simulate more hours", i + 1, d.n_cycles, hours, MIN_CYCLES_WARN)
    clipped = (0,) * len(dists)
    if clip_overflow:
        dists, clipped = clip_overflow_cycles(scenario, dists)
    check_fits_green(scenario, dists)
    source = f"learned from {hours:g} h of SUMO history (seed {seed}, {signals}, lanes={lanes})"
    # SUMO's actuated programs are uncoordinated: an extension stretches the cycle
    learned = scenario_with_distributions(
        scenario, dists, source=source,
        red_extension_model="stretch" if signals == "actuated" else "fixed-cycle")
    if any(clipped):
        learned = learned.replace(signals=tuple(
            dataclasses.replace(s, source=f"{s.source}; {n} overflow cycle(s) clipped to "
                                          f"green - {BIN_S:g} s") if n else s
            for s, n in zip(learned.signals, clipped, strict=True)))
    if name is not None:
        learned = learned.replace(name=name)
    csv_path, fig_path, toml_path = out / DISTRIBUTIONS_FILE, out / FIGURE_FILE, out / SCENARIO_FILE
    atomic_write_text(csv_path, distributions_csv(scenario, dists))
    plot_distributions(dists, fig_path, names=[s.name or f"Signal {i + 1}"
                                               for i, s in enumerate(scenario.signals)])
    date = _dt.date.today().isoformat()
    header = scenario_header(command or f"learn_history({scenario.name!r}, {hours:g}, {seed})",
                             seed, hours, signals, lanes, dists, date, clipped)
    atomic_write_text(toml_path, header + scenario_to_toml(learned))
    return HistoryResult(scenario=learned, distributions=dists, logs=logs,
                         paths=(*logs, csv_path, fig_path, toml_path))
