"""The learned history of SUMO's actuated programs: what the planner knows of them beyond SPaT.

SUMO's actuated programs (:mod:`ecoacc.envs.sumo.network`) keep the main green and every
clearance at the sheet's durations and extend the side green by up to
``ACTUATED_MAX_EXTENSION_S`` while its detectors see traffic, with no coordination: the cycle
drifts, so the timing sheet says nothing of where a signal stands after a few cycles. What a
roadside unit broadcasts bounds the current red (``minEndTime`` the side green at its minimum,
``maxEndTime`` at its maximum); how the true end falls within those bounds is learned here, as
:func:`ecoacc.models.actuated.learn_actuated_history` learns it for the built-in controller.

:func:`learn_sumo_actuated_history` runs the corridor in SUMO without the ego, with the same
network, demand, programs and step as the episodes but a SUMO seed of its own
(``HISTORY_SEED``, never an episode's), for ``SUMO_HISTORY_S`` after the warm-up, reads every
traffic light's broadcast exactly as the environment does
(:meth:`~ecoacc.envs.sumo.corridor.SumoCorridor.tls_timing`) every ``HISTORY_STEP_S`` and
records each true change of the ego link: the durations of its greens and reds, and the
excess of the true end over ``minEndTime`` of every broadcast
(:func:`~ecoacc.models.actuated.history_from_broadcasts`). The result is cached in memory per
process and on disk (``<cache>/histories/<key>.npz`` next to the network cache,
:func:`ecoacc.envs.sumo.build.cache_root`), keyed by a hash of everything it depends on.
"""

from __future__ import annotations

import hashlib
import json
import logging
import tempfile
from pathlib import Path

import numpy as np

from ecoacc.envs.sumo.backend import SumoProcess
from ecoacc.io import atomic_write_files
from ecoacc.models.actuated import HISTORY_SEED, HISTORY_STEP_S, ActuatedHistory, history_from_broadcasts
from ecoacc.models.signals import Phase

logger = logging.getLogger(__name__)

CACHE_FORMAT = 1  # bump when what is stored or how it is learned changes
# [s] one hour (about 35 cycles a signal): SUMO runs it in about 25 s on the Live Oak corridor,
# once per corridor, programs and demand (a campaign's drawn corridors each learn their own);
# only the reds vary, and their eta quantiles hold on runs it never saw (tests/envs/sumo)
SUMO_HISTORY_S = 3600.0
_ARRAYS = ("green_s", "red_s", "excess_green_resting_s", "excess_green_called_s", "excess_red_s")
_memory: dict[str, tuple[ActuatedHistory, ...]] = {}


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes (hex)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def programs_digest(scenario, net, signals: str) -> str:
    """SHA-256 of the signal programs SUMO gets for ``scenario`` on ``net`` (``signals`` mode),
    as a history cache key reads them (written with no time shift: one hour samples every phase)."""
    from ecoacc.envs.sumo import network as sn

    with tempfile.TemporaryDirectory(prefix="ecoacc-hist-key-") as tmp:
        programs = Path(tmp) / "programs.add.xml"
        sn.write_signal_programs(scenario, net, signals, 0.0, programs)
        return file_digest(programs)


def history_key(corridor, seed: int, duration_s: float) -> str:
    """16 hex digits of a SHA-256 of everything the history depends on: the programs, network
    and demand files, the step, warm-up and demand scale, the seed and length, SUMO's version."""
    from ecoacc.envs.sumo.build import sumo_version

    parts = {
        "format": CACHE_FORMAT, "programs": programs_digest(corridor.scenario, corridor.net, "actuated"),
        "net": file_digest(corridor.net.path), "routes": file_digest(corridor.route_file), "dt_s": corridor.dt_s,
        "warmup_s": corridor.options.warmup_s, "demand_scale": corridor.options.demand_scale,
        "seed": int(seed), "duration_s": float(duration_s), "step_s": HISTORY_STEP_S, "sumo": sumo_version(),
    }
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:16]


def _cache_path(key: str) -> Path:
    from ecoacc.envs.sumo.build import cache_root

    return cache_root() / "histories" / f"{key}.npz"


def _save(path: Path, histories: tuple[ActuatedHistory, ...]) -> None:
    arrays = {f"{k}_{name}": getattr(h, name) for k, h in enumerate(histories) for name in _ARRAYS}
    arrays["meta"] = np.array([len(histories), histories[0].seed, histories[0].horizon_s])
    atomic_write_files(path.parent, [(path.name, lambda fh: np.savez(fh, **arrays))])  # whole, then renamed


def _load(path: Path) -> tuple[ActuatedHistory, ...] | None:
    try:
        with np.load(path) as z:
            n, seed, horizon = z["meta"]
            return tuple(ActuatedHistory(*(z[f"{k}_{name}"] for name in _ARRAYS), seed=int(seed),
                                         horizon_s=float(horizon)) for k in range(int(n)))
    except (OSError, KeyError, ValueError):
        return None  # missing or unreadable: learned again


def learn_sumo_actuated_history(corridor, *, seed: int = HISTORY_SEED,
                                duration_s: float = SUMO_HISTORY_S) -> tuple[ActuatedHistory, ...]:
    """The history of every traffic light of ``corridor`` (a
    :class:`~ecoacc.envs.sumo.corridor.SumoCorridor` with actuated programs), learned once and
    cached (memory, then disk). Learning starts SUMO: it ends ``corridor``'s current episode."""
    key = history_key(corridor, seed, duration_s)
    if key in _memory:
        return _memory[key]
    path = _cache_path(key)
    histories = _load(path)
    if histories is None or len(histories) != len(corridor.net.tls):
        logger.warning("learning the actuated signals' history in SUMO (%.0f s without the ego; once, "
                       "cached in %s)", duration_s, path.parent)
        histories = _record(corridor, seed, duration_s)
        try:
            _save(path, histories)
        except OSError as exc:  # a read-only cache: learned again next time
            logger.warning("could not cache the signal history in %s: %s", path, exc)
    _memory[key] = histories
    return histories


def _record(corridor, seed: int, duration_s: float) -> tuple[ActuatedHistory, ...]:
    corridor.release()
    dt = corridor.dt_s
    t0 = corridor.options.warmup_s
    sim = SumoProcess(corridor.backend, id(corridor), corridor.sumo_command(int(seed), t0))
    n = len(corridor.net.tls)
    samples: list[list[tuple[float, Phase, float, float]]] = [[] for _ in range(n)]
    changes: list[list[tuple[float, Phase]]] = [[] for _ in range(n)]
    try:
        api = sim.api
        corridor.load_programs(sim)
        if t0 > 0.0:
            sim.call(api.simulationStep, t0)
        every = max(1, round(HISTORY_STEP_S / dt))
        prev: list[Phase | None] = [None] * n
        for k in range(int(round(duration_s / dt))):
            sim.call(api.simulationStep)
            t = float(sim.call(api.simulation.getTime))
            for i, links in enumerate(corridor.net.tls):
                ph, lo, hi = corridor.tls_timing(sim, links, t)
                if ph != prev[i]:
                    if prev[i] is not None:
                        changes[i].append((t, ph))
                    prev[i] = ph
                if k % every == 0:
                    samples[i].append((t, ph, lo, hi))
    finally:
        sim.close()
    return tuple(_history(samples[i], changes[i], seed, duration_s) for i in range(n))


def _history(samples, changes, seed: int, duration_s: float) -> ActuatedHistory:
    """Durations and excesses of one traffic light from its broadcasts and true changes (a
    state read at ``t`` holds over ``[t, t + dt)``: a change is stamped at the first read of
    the new phase, as the environment's red log does)."""
    t_change = np.array([t for t, _ in changes])
    green, red = [], []
    for (t_a, ph_a), (t_b, _) in zip(changes, changes[1:], strict=False):
        if ph_a == Phase.GREEN:
            green.append(t_b - t_a)
        elif ph_a == Phase.RED:
            red.append(t_b - t_a)

    def broadcasts():
        for t, ph, lo, hi in samples:
            j = int(np.searchsorted(t_change, t, side="right"))
            true = t_change[j] - t if j < len(t_change) else np.inf
            yield ph, lo, hi, true

    return history_from_broadcasts(broadcasts(), green, red, seed=seed, horizon_s=duration_s)
