"""A tiny closed loop for the ACC tests: the plant (VehicleModel.step), one signal, one lead.

Declarative maneuvers (openpilot style): a title, a duration, the ego's initial speed, a signal
program and a lead profile. ``run(maneuver)`` returns the trace as arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ecoacc.config.scenario import Scenario, SignalConfig, load_scenario
from ecoacc.control.controller import AccController, ControlResult
from ecoacc.models.observation import Observation, RadarTrack, SpatMessage
from ecoacc.models.signals import SignalTimeline
from ecoacc.models.vehicle import VehicleModel

DT_S = 0.2  # [s] control and plant step


def scenario_with_signal(signal: SignalConfig | None, **acc_changes) -> Scenario:
    """The arcadia scenario reduced to one signal (or none), with ``[acc]`` overrides."""
    import dataclasses

    sc = load_scenario("arcadia")
    sc = sc.replace(signals=(signal,) if signal is not None else ())
    if acc_changes:
        sc = sc.replace(acc=dataclasses.replace(sc.acc, **acc_changes))
    return sc


def fixed_signal(position_m: float, *, green_until_s: float, yellow_s: float = 4.0,
                 red_s: float = 30.0) -> SignalConfig:
    """A signal that is green until ``green_until_s`` (then yellow, then red) in its first cycle."""
    cycle = 90.0
    green = cycle - yellow_s - red_s
    return SignalConfig(position_m=position_m, cycle_s=cycle, red_s=red_s, yellow_s=yellow_s,
                        offset_s=green_until_s - green)


@dataclass(frozen=True)
class Lead:
    """A lead vehicle: initial gap and speed, acceleration profile ``accel(t)`` (clipped at v=0)."""

    gap_m: float
    speed_mps: float
    accel_mps2: Callable[[float], float] = lambda t: 0.0
    appears_s: float = 0.0  # radar sees it from this time (cut-in)


@dataclass(frozen=True)
class Maneuver:
    title: str
    duration_s: float
    v0_mps: float
    signal: SignalConfig | None = None
    signal_position_m: float | None = None
    lead: Lead | None = None
    acc: dict = field(default_factory=dict)


@dataclass
class Trace:
    t_s: np.ndarray
    s_m: np.ndarray
    v_mps: np.ndarray
    a_mps2: np.ndarray
    torque_nm: np.ndarray
    gap_m: np.ndarray  # nan without lead
    phase: np.ndarray  # phase at each time (nan without signal)
    sources: list
    statuses: list
    results: list


def run(m: Maneuver, controller: AccController | None = None, v_ref_mps: float | None = None,
        planned: bool = False) -> Trace:
    """``planned``: the constant reference is handed to the ACC as a plan's (``AccController.step``)."""
    sc = scenario_with_signal(m.signal, **m.acc)
    ctrl = controller or AccController(sc, realtime=False)  # host speed must not change a maneuver
    plant = VehicleModel(sc.vehicle)
    N = sc.acc.horizon_steps
    timeline = SignalTimeline(m.signal) if m.signal is not None else None
    v_ref = np.full(N + 1, sc.road.speed_limit_mps if v_ref_mps is None else v_ref_mps)
    t, s, v, a = 0.0, 0.0, m.v0_mps, 0.0
    lead_s = m.lead.gap_m if m.lead else None
    lead_v = m.lead.speed_mps if m.lead else 0.0
    rows = []
    sources, statuses, results = [], [], []
    steps = int(round(m.duration_s / DT_S))
    for _ in range(steps):
        radar = None
        gap = np.nan
        if m.lead is not None:
            gap = lead_s - s
            if t >= m.lead.appears_s - 1e-9:
                radar = RadarTrack(gap_m=gap, rel_speed_mps=lead_v - v)
        spat = ()
        phase = np.nan
        if timeline is not None:
            phase = int(timeline.phase_at(t))
            if s < m.signal.position_m:
                ttc = timeline.time_to_change_s(t)  # a fixed-time broadcast: exact (min = max end)
                spat = (SpatMessage(signal_index=0, position_m=m.signal.position_m, phase=timeline.phase_at(t),
                                    time_to_change_s=ttc, timestamp_s=t, min_time_to_change_s=ttc,
                                    max_time_to_change_s=ttc),)
        obs = Observation(t_s=t, s_m=s, v_mps=v, a_mps2=a, radar=radar, spat=spat, done=False)
        res: ControlResult = ctrl.step(obs, v_ref, planned=planned)
        rows.append((t, s, v, a, res.torque_nm, gap, phase))
        sources.append(res.source)
        statuses.append(res.status)
        results.append(res)
        ds, v_next, a = plant.step(v, res.torque_nm, DT_S)
        s += ds
        v = v_next
        if m.lead is not None:
            al = m.lead.accel_mps2(t)
            lv_next = max(lead_v + al * DT_S, 0.0)
            if lead_v + al * DT_S < 0.0:
                lead_s += lead_v * lead_v / (2.0 * max(-al, 1e-9))
            else:
                lead_s += 0.5 * (lead_v + lv_next) * DT_S
            lead_v = lv_next
        t += DT_S
    arr = np.array(rows, dtype=float)
    return Trace(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4], arr[:, 5], arr[:, 6],
                 sources, statuses, results)
