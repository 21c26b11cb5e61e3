"""How standing queues clear in SUMO: the measurement behind ``SUMO_DISCHARGE``.

:func:`measure_sumo_discharge` runs the corridor in SUMO without the ego and, at every green
onset of each signal's ego link, records the vehicles standing on that link's approach lane
(contiguous from the stop line, slower than ``QUEUED_SPEED_MPS``): each one's position in the
queue, the distance of its rear from the stop line, and its crossing delay after the onset
(when it leaves the approach lane, at the step's resolution). :func:`discharge_table` turns
the samples into a :class:`~ecoacc.models.queue.QueueDischarge`: per position the ``eta``
quantile of the delays, rounded up to the step.

``SUMO_DISCHARGE`` (:mod:`ecoacc.envs.sumo.env`) is ``discharge_table`` of an hour of fixed
and an hour of actuated programs on Live Oak (``python -m ecoacc.envs.sumo.discharge``
prints it); ``tests/envs/sumo`` checks it on discharges of another seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ecoacc.envs.sumo.backend import SumoProcess
from ecoacc.envs.sumo.corridor import link_phase
from ecoacc.models.queue import QUEUE_GAP_MAX_M, QUEUED_SPEED_MPS, QueueDischarge
from ecoacc.models.signals import Phase

DISCHARGE_WAIT_MAX_S = 120.0  # [s] a queued vehicle still on its lane this long after onset is dropped
TABLE_POSITIONS = 16  # [-] most queue positions tabulated (beyond: the mean headway of the table's second half)
MIN_POSITION_SAMPLES = 20  # [-] a position with fewer discharges ends the table


@dataclass(frozen=True)
class DischargeSamples:
    """One row per queued vehicle that crossed: its position in the queue (1: the first), the
    distance of its rear from the stop line at the onset [m], its crossing delay after it [s]."""

    position: np.ndarray
    rear_m: np.ndarray
    delay_s: np.ndarray


def measure_sumo_discharge(corridor, *, seed: int, duration_s: float) -> DischargeSamples:
    """Queue discharges of every signal of ``corridor`` (a
    :class:`~ecoacc.envs.sumo.corridor.SumoCorridor`) over ``duration_s`` after the warm-up,
    on SUMO seed ``seed``, without the ego. It ends ``corridor``'s current episode."""
    corridor.release()
    t0 = corridor.options.warmup_s
    sim = SumoProcess(corridor.backend, id(corridor), corridor.sumo_command(int(seed), t0))
    rows: list[tuple[int, float, float]] = []
    try:
        api = sim.api
        corridor.load_programs(sim)
        if t0 > 0.0:
            sim.call(api.simulationStep, t0)
        tls = corridor.net.tls
        lanes = [sim.call(api.trafficlight.getControlledLinks, links.tls_id)[links.ego_link][0][0] for links in tls]
        length = [float(sim.call(api.lane.getLength, lane)) for lane in lanes]
        prev: list[Phase | None] = [None] * len(tls)
        waiting: dict[str, tuple[float, int, float, str]] = {}  # vehicle -> (onset, position, rear, lane)
        for _ in range(int(round(duration_s / corridor.dt_s))):
            sim.call(api.simulationStep)
            t = float(sim.call(api.simulation.getTime))
            for i, links in enumerate(tls):
                ph = link_phase(sim.call(api.trafficlight.getRedYellowGreenState, links.tls_id)[links.ego_link])
                if ph == Phase.GREEN and prev[i] == Phase.RED:
                    for k, (vid, rear) in enumerate(_standing_queue(sim, lanes[i], length[i]), start=1):
                        waiting[vid] = (t, k, rear, lanes[i])
                prev[i] = ph
            for vid, (onset, k, rear, lane) in list(waiting.items()):
                try:
                    on = sim.call(api.vehicle.getLaneID, vid)
                except Exception:  # noqa: BLE001 - the vehicle left the network: it crossed
                    on = ""
                if on != lane:
                    rows.append((k, rear, t - onset))
                    del waiting[vid]
                elif t - onset > DISCHARGE_WAIT_MAX_S:
                    del waiting[vid]
    finally:
        sim.close()
    a = np.asarray(rows, dtype=float).reshape(-1, 3)
    return DischargeSamples(a[:, 0].astype(int), a[:, 1], a[:, 2])


def _standing_queue(sim: SumoProcess, lane: str, lane_length_m: float) -> list[tuple[str, float]]:
    """(vehicle, rear from the stop line) of the queue standing on ``lane``, first first."""
    api = sim.api
    cars = []
    for vid in sim.call(api.lane.getLastStepVehicleIDs, lane):
        front = lane_length_m - float(sim.call(api.vehicle.getLanePosition, vid))
        cars.append((front, front + float(sim.call(api.vehicle.getLength, vid)),
                     float(sim.call(api.vehicle.getSpeed, vid)), vid))
    cars.sort()
    out, last_rear = [], 0.0
    for front, rear, speed, vid in cars:
        if speed >= QUEUED_SPEED_MPS or front - last_rear > QUEUE_GAP_MAX_M:
            break
        out.append((vid, rear))
        last_rear = rear
    return out


def discharge_table(samples: DischargeSamples, *, eta: float, step_s: float,
                    positions: int = TABLE_POSITIONS) -> QueueDischarge:
    """Per queue position up to ``positions`` (while it has ``MIN_POSITION_SAMPLES``), the ``eta``
    quantile of its delays rounded up to ``step_s``; the first position's median rear, the
    median spacing of the rears and the mean headway over the table's second half."""
    clear = []
    for k in range(1, positions + 1):
        d = np.sort(samples.delay_s[samples.position == k])
        if d.size < MIN_POSITION_SAMPLES:
            break
        q = d[min(d.size - 1, max(0, math.ceil(eta * d.size) - 1))]
        clear.append(round(math.ceil(q / step_s - 1e-9) * step_s, 9))
    clear = list(np.maximum.accumulate(clear))
    first = float(np.median(samples.rear_m[samples.position == 1]))
    spacing = float(np.median(np.diff([np.median(samples.rear_m[samples.position == k])
                                       for k in range(1, len(clear) + 1)])))
    half = len(clear) // 2
    headway = (clear[-1] - clear[half]) / (len(clear) - 1 - half)
    return QueueDischarge(clear_s=tuple(float(c) for c in clear), first_rear_m=round(first, 1),
                          jam_spacing_m=round(spacing, 1), headway_s=round(float(headway), 2))


def main() -> None:  # pragma: no cover - the measurement behind SUMO_DISCHARGE
    from ecoacc.config.scenario import load_scenario
    from ecoacc.envs.sumo import SumoCorridorEnv, SumoOptions

    parts = []
    for signals in ("fixed", "actuated"):
        env = SumoCorridorEnv(load_scenario("arcadia"), options=SumoOptions(signals=signals))
        try:
            parts.append(measure_sumo_discharge(env, seed=7, duration_s=3600.0))
        finally:
            env.close()
    s = DischargeSamples(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("position", "rear_m", "delay_s")))
    print(f"{s.position.size} discharges;", discharge_table(s, eta=0.9, step_s=0.2))


if __name__ == "__main__":  # pragma: no cover
    main()
