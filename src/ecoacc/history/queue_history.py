"""The queue delays of a SUMO corridor learned from its own signal history.

The chance constraint reads each signal's queue-delay PMF (paper eq. 10), and that PMF belongs
to one timing and one demand: the standing queue a green must discharge grows with the red
before it and with the arrival rate. A corridor whose programs or demand differ from the ones
its scenario's PMFs were learned on (a reliability campaign's drawn SUMO corridor,
:func:`ecoacc.reliability.draws.random_sumo_corridor`: its own cycles, splits, program kind and
``--scale``) needs its own history, as ``ecoacc history simulate`` gives a user's corridor.

:func:`learned_queue_delays` runs the corridor in SUMO without the ego
(:func:`ecoacc.history.sumo_recorder.record_signal_events`: the same network, demand, demand
scale, programs and SUMO step (``acc.dt_s``, drivers acting every step) as the episodes, on a
SUMO seed of its own, ``HISTORY_SEED``, never an episode's) for the episodes' warm-up plus
``QUEUE_HISTORY_S``, drops what happened during the warm-up (the network filling up), and
estimates each signal's queue-delay PMF on the ego's lane from the stop-bar and phase events
(:func:`ecoacc.history.estimate.estimate_distributions`, stop-bar channel 1). The step matters:
at 0.5 s SUMO's queues discharge more slowly than at the episodes' 0.2 s (on Live Oak at full
demand the mean delays are 12.5-17.9 s against 10.2-14.7 s). A cycle whose queue had not
cleared when the green ended (the ego could not cross in it) is put in the last bin the
scenario allows (a delay plus the signal's largest red extension shorter than its green); how
many were is returned.

**Oversaturation.** Where more than ``1 - eta`` of the cycles overflowed (``eco.reliability``),
the chance constraint has nothing to stand on: the eta quantile is the last usable second of
the green, the plan crawls to arrive then, and the queue still does not let the car through (a
paired SUMO draw, 29 of 31 cycles overflowing behind a signal 15.6 m downstream, stranded the car
for 77 s). :func:`with_learned_queue_delays` then plans that signal without a queue delay (a
point mass at 0): the car arrives with the green, joins the queue, and the ACC follows it
through as ACC-only does; the signal's ``source`` says so. The rule reads the scenario's own
``eco.reliability`` when the scenario is built: a caller who plans at another eta sets
``eco.reliability`` to it before calling (a campaign's spec carries its eta in its scenario, so
its replays agree).

Results are cached in memory per
process and on disk (``<cache>/histories/queue-<key>.json`` next to the network cache), keyed by
a hash of everything they depend on.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ecoacc.config.scenario import Pmf, Scenario
from ecoacc.history.atspm import DEFAULT_START, SignalLog
from ecoacc.history.estimate import BIN_S, estimate_distributions, pmf_from_samples
from ecoacc.io import atomic_write_text
from ecoacc.models.actuated import HISTORY_SEED

logger = logging.getLogger(__name__)

CACHE_FORMAT = 2  # bump when what is stored or how it is learned changes
# [s] one hour after the warm-up: 30-60 cycles a signal, about 10 s of SUMO on the Live Oak
# corridor at full demand and a 0.2 s step (a drawn corridor of 1-4 signals, 2-6 s)
QUEUE_HISTORY_S = 3600.0
_memory: dict[str, tuple[LearnedQueueDelay, ...]] = {}


@dataclass(frozen=True)
class LearnedQueueDelay:
    """One signal's learned queue delay on the ego's lane."""

    pmf: Pmf  # [s] queue-discharge delay after green onset
    n_cycles: int  # complete cycles behind it
    clipped: int  # cycles whose queue outlasted what the planner can use (put in the last usable bin)


def queue_history_key(scenario: Scenario, net_file: Path, route_file: Path, *, signals: str, demand_scale: float,
                      warmup_s: float, seed: int, duration_s: float) -> str:
    """16 hex digits of a SHA-256 of everything the learned delays depend on: the programs (as
    SUMO gets them), the network and demand files, the demand scale, warm-up, seed, length and
    step, SUMO's version, and the bins the delays are clipped to."""
    from ecoacc.envs.sumo import network as sn
    from ecoacc.envs.sumo.actuated_history import file_digest, programs_digest
    from ecoacc.envs.sumo.build import sumo_version

    parts = {
        "format": CACHE_FORMAT, "programs": programs_digest(scenario, sn.load_corridor(net_file), signals),
        "net": file_digest(net_file), "routes": file_digest(route_file), "signals": signals,
        "demand_scale": float(demand_scale), "warmup_s": float(warmup_s), "seed": int(seed),
        "duration_s": float(duration_s), "step_s": float(scenario.acc.dt_s), "sumo": sumo_version(),
        "bin_s": BIN_S, "tops_s": [_usable_top_s(s) for s in scenario.signals],
    }
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:16]


def _usable_top_s(sig) -> float:
    """The last ``BIN_S`` bin of queue delay the scenario allows on ``sig``: the largest
    multiple of the bin below the green less the signal's largest red extension (its rule:
    delay + extension < green)."""
    room = sig.green_s - (sig.red_extension_s.max if sig.adaptive else 0.0)
    return round((math.ceil(round(room / BIN_S, 9)) - 1) * BIN_S, 9)


def _cache_path(key: str) -> Path:
    from ecoacc.envs.sumo.build import cache_root

    return cache_root() / "histories" / f"queue-{key}.json"


def _to_doc(learned: tuple[LearnedQueueDelay, ...]) -> str:
    return json.dumps([{"values": list(x.pmf.values), "probs": list(x.pmf.probs), "n_cycles": x.n_cycles,
                        "clipped": x.clipped} for x in learned])


def _from_doc(text: str) -> tuple[LearnedQueueDelay, ...] | None:
    try:
        rows = json.loads(text)
        return tuple(LearnedQueueDelay(Pmf(values=tuple(r["values"]), probs=tuple(r["probs"])),
                                       int(r["n_cycles"]), int(r["clipped"])) for r in rows)
    except (ValueError, KeyError, TypeError):
        return None  # damaged: learned again


def learned_queue_delays(scenario: Scenario, *, signals: str = "fixed", demand_scale: float = 1.0,
                         warmup_s: float = 240.0, seed: int = HISTORY_SEED,
                         duration_s: float = QUEUE_HISTORY_S) -> tuple[LearnedQueueDelay, ...]:
    """Each signal's queue delay on the ego's lane, learned from the corridor's own SUMO history
    (module docstring); cached in memory, then on disk."""
    from ecoacc.envs.sumo.build import corridor_files

    net_file, route_file = corridor_files(scenario)
    key = queue_history_key(scenario, net_file, route_file, signals=signals, demand_scale=demand_scale,
                            warmup_s=warmup_s, seed=seed, duration_s=duration_s)
    if key in _memory:
        return _memory[key]
    path = _cache_path(key)
    learned = None
    if path.is_file():
        learned = _from_doc(path.read_text("utf-8"))
    if learned is None or len(learned) != len(scenario.signals):
        learned = _learn(scenario, signals, demand_scale, warmup_s, seed, duration_s)
        try:
            atomic_write_text(path, _to_doc(learned))
        except OSError as exc:  # a read-only cache: learned again next time
            logger.warning("could not cache the queue history in %s: %s", path, exc)
    _memory[key] = learned
    return learned


def _learn(scenario: Scenario, signals: str, demand_scale: float, warmup_s: float, seed: int,
           duration_s: float) -> tuple[LearnedQueueDelay, ...]:
    from ecoacc.history.learn import EGO_LANE_CHANNEL
    from ecoacc.history.sumo_recorder import record_signal_events

    rows = record_signal_events(scenario, warmup_s + duration_s, seed, signals=signals, demand_scale=demand_scale,
                                step_s=scenario.acc.dt_s)
    logs = [SignalLog.from_rows([r for r in per if r[0] >= warmup_s], start=DEFAULT_START) for per in rows]
    dists = estimate_distributions(logs, nominal_red_s=[s.red_s for s in scenario.signals],
                                   channels=[EGO_LANE_CHANNEL])
    out = []
    for sig, d in zip(scenario.signals, dists, strict=True):
        samples, n_clipped = clip_to_usable(d.samples_s, _usable_top_s(sig))
        out.append(LearnedQueueDelay(pmf_from_samples(samples, BIN_S), int(samples.size), n_clipped))
    return tuple(out)


def clip_to_usable(samples_s, top_s: float, bin_s: float = BIN_S) -> tuple[np.ndarray, int]:
    """The delays with every one whose bin lies above the bin ``top_s`` set to ``top_s``, and how
    many were (a delay in the top bin itself is kept as measured)."""
    x = np.asarray(samples_s, dtype=float)
    over = np.round(x / bin_s) * bin_s > top_s + 1e-9
    return np.where(over, top_s, x), int(over.sum())


def oversaturated(x: LearnedQueueDelay, reliability: float) -> bool:
    """More than ``1 - reliability`` of the cycles overflowed (module docstring)."""
    return x.n_cycles > 0 and x.clipped > (1.0 - reliability) * x.n_cycles + 1e-9


def with_learned_queue_delays(scenario: Scenario, *, signals: str = "fixed", demand_scale: float = 1.0,
                              warmup_s: float = 240.0, seed: int = HISTORY_SEED,
                              duration_s: float = QUEUE_HISTORY_S) -> Scenario:
    """``scenario`` with every signal's ``queue_delay_s`` learned from its own SUMO history
    (:func:`learned_queue_delays`), an :func:`oversaturated` one's at 0 s, each signal's
    ``source`` saying so."""
    learned = learned_queue_delays(scenario, signals=signals, demand_scale=demand_scale, warmup_s=warmup_s,
                                   seed=seed, duration_s=duration_s)
    note = (f"queue delay learned from {duration_s / 3600.0:g} h of this corridor's SUMO history "
            f"({signals} programs, demand x{demand_scale:g}, seed {seed}")
    eta = scenario.eco.reliability
    return scenario.replace(signals=tuple(
        _learned_signal(sig, x, note, eta) for sig, x in zip(scenario.signals, learned, strict=True)))


def _learned_signal(sig, x: LearnedQueueDelay, note: str, reliability: float):
    source = f"{note}, {x.n_cycles} cycles" + (f", {x.clipped} clipped to the last usable bin" if x.clipped else "")
    if oversaturated(x, reliability):
        return dataclasses.replace(sig, queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)), source=(
            f"{source}: oversaturated (more than 1 - eta = {1.0 - reliability:.2g} of the cycles overflowed), "
            "its queue is not planned, the ACC follows it)"))
    return dataclasses.replace(sig, queue_delay_s=x.pmf, source=source + ")")
