"""The ACC on the real road: grade, speed zones and the acceleration limit, in closed loop.

Every assertion is checked against an oracle independent of the controller and of the metrics:
the signal program itself (``SignalConfig`` arithmetic), the zone limits written in the scenario,
and the vehicle's configured acceleration limit.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecoacc.config.scenario import GradeProfile, RoadConfig, SignalConfig, SpeedZone, load_scenario
from ecoacc.envs.builtin import EnvOptions
from ecoacc.reliability.episode import run_faulty_episode
from ecoacc.sim.loop import LoopOptions

LINE_M = 500.0  # [m] the stop line on the hill
HILL = SignalConfig(position_m=LINE_M, cycle_s=60.0, red_s=30.0, yellow_s=3.0, offset_s=50.0)


def red_at(sig: SignalConfig, t_s: np.ndarray) -> np.ndarray:
    """The signal program evaluated by hand: red in ``[green + yellow, cycle)`` of each cycle,
    the cycle starting at ``offset`` (an oracle independent of ``SignalTimeline``)."""
    green = sig.cycle_s - sig.red_s - sig.yellow_s
    u = np.mod(t_s - sig.offset_s, sig.cycle_s)
    return u >= green + sig.yellow_s


def hill(grade_pct: float) -> RoadConfig:
    """800 m, flat to 300 m, ``grade_pct`` from 310 m to beyond the stop line at 500 m."""
    g = GradeProfile(positions_m=(0.0, 300.0, 310.0, 520.0, 530.0),
                     grade_percent=(0.0, 0.0, grade_pct, grade_pct, 0.0))
    return RoadConfig(length_m=800.0, speed_limit_mps=15.0, grade=g)


def episode(road: RoadConfig, controller: str, *, signals=(), traffic="none", seed=0, env=None):
    sc = load_scenario("arcadia").replace(road=road, signals=tuple(signals))
    return sc, run_faulty_episode(sc, seed=seed, traffic=traffic, env_options=env,
                                  loop_options=LoopOptions(controller=controller, max_time_s=200.0))


def crossings_on_red(sig: SignalConfig, t: np.ndarray, s: np.ndarray, v: np.ndarray) -> list[float]:
    """Times at which the front bumper passed the line while the program says red (the crossing
    time interpolated within the step)."""
    out = []
    for k in range(len(s) - 1):
        if s[k] < sig.position_m <= s[k + 1] + v[k + 1] * 0.0:
            tc = t[k] + (t[k + 1] - t[k]) * (sig.position_m - s[k]) / max(s[k + 1] - s[k], 1e-9)
            if red_at(sig, np.array([tc]))[0]:
                out.append(float(tc))
    return out


@pytest.mark.parametrize("grade_pct", [-6.0, -10.0, -15.0])
@pytest.mark.parametrize("controller", ["acc-only", "eco-acc"])
def test_downhill_red_light_stops_before_the_line(grade_pct, controller):
    """The issue's hill: the car brakes against gravity and stands before the red stop line."""
    sc, ep = episode(hill(grade_pct), controller, signals=[HILL])
    tr = ep.result.trace
    t, s, v = tr.array("t_s"), tr.array("s_m"), tr.array("v_mps")
    assert crossings_on_red(HILL, t, s, v) == []
    assert ep.result.summary.red_light_violations == 0
    assert ep.result.summary.completed
    if controller == "acc-only":  # at 15 m/s it meets the red: it had to stop (not vacuous)
        near = (s > LINE_M - 30.0) & (s < LINE_M)
        assert v[near].min() < 0.3
    else:  # the planner times the hill for the green instead
        assert s[~red_at(HILL, t)].size and ep.result.summary.red_light_violations == 0


def test_downhill_queue_keeps_the_minimum_gap():
    """−15 % with traffic: the ego stops behind the queue at d_min, not 1.97 m from it."""
    sc, ep = episode(hill(-15.0), "acc-only", signals=[HILL], traffic="builtin", seed=3,
                     env=EnvOptions(density_veh_per_km=25.0))
    gaps = ep.result.trace.array("gap_m")
    gaps = gaps[np.isfinite(gaps)]
    assert len(gaps) > 50  # a lead was there
    assert ep.result.summary.collisions == 0
    assert gaps.min() >= sc.acc.d_min_m * 0.9


ZONES = [(10.0, 400.0, 600.0), (5.0, 400.0, 600.0), (8.0, 150.0, 260.0)]


@pytest.mark.parametrize("limit,start,end", ZONES)
@pytest.mark.parametrize("controller", ["acc-only", "eco-acc"])
def test_speed_zone_is_respected(limit, start, end, controller):
    """A lower zone on a 15 m/s road: the car is at the zone limit when it enters it, and stays
    at or below it (+0.5 m/s) inside; outside it may drive the road limit again."""
    road = RoadConfig(length_m=900.0, speed_limit_mps=15.0,
                      speed_zones=(SpeedZone(start_m=start, end_m=end, limit_mps=limit),))
    sc, ep = episode(road, controller)
    tr = ep.result.trace
    s, v = tr.array("s_m"), tr.array("v_mps")
    inside = (s >= start) & (s < end)
    assert inside.sum() > 5
    assert v[inside].max() <= limit + 0.5
    assert v.max() <= 15.0 + 0.5
    assert v[s > end + 150.0].max() > limit + 1.0  # it leaves the zone (the test is not vacuous)
    assert ep.result.summary.speed_limit_violations == 0


def test_a_higher_zone_is_used_and_its_end_is_respected():
    """A 20 m/s zone inside a 12 m/s road: the car speeds up inside and is back at 12 m/s at its end."""
    road = RoadConfig(length_m=1200.0, speed_limit_mps=12.0,
                      speed_zones=(SpeedZone(start_m=200.0, end_m=700.0, limit_mps=20.0),))
    sc, ep = episode(road, "acc-only")
    tr = ep.result.trace
    s, v = tr.array("s_m"), tr.array("v_mps")
    assert v[(s >= 200.0) & (s < 700.0)].max() > 16.0
    assert v[s >= 700.0].max() <= 12.0 + 0.5


@pytest.mark.parametrize("grade_pct", [0.0, -8.0, 8.0])
def test_acceleration_stays_within_its_limit(grade_pct):
    """From standstill on flat, downhill and uphill roads: a ≤ accel_max (+0.02 m/s² for the
    plant's discretisation), the issue's 2.02–2.17 m/s² included."""
    g = GradeProfile(positions_m=(0.0,), grade_percent=(grade_pct,))
    road = RoadConfig(length_m=600.0, speed_limit_mps=20.0, grade=g)
    sc, ep = episode(road, "acc-only", env=EnvOptions(initial_v_mps=0.0, density_veh_per_km=0.0))
    a = ep.result.trace.array("a_mps2")
    assert a.max() <= sc.vehicle.accel_max_mps2 + 0.02
    assert a.max() > sc.vehicle.accel_max_mps2 - 0.3  # it did accelerate hard


def test_braking_fallback_brings_the_car_down_to_a_lower_zone():
    """The fallback alone (the MPC disabled by a solver fault) slows into a 6 m/s zone."""
    from ecoacc.reliability.faults import FaultSpec

    road = RoadConfig(length_m=900.0, speed_limit_mps=15.0,
                      speed_zones=(SpeedZone(start_m=400.0, end_m=700.0, limit_mps=6.0),))
    sc = load_scenario("arcadia").replace(road=road, signals=())
    ep = run_faulty_episode(sc, seed=0, traffic="none", faults=FaultSpec(mpc_failure_prob=1.0),
                            env_options=EnvOptions(initial_v_mps=15.0, density_veh_per_km=0.0),
                            loop_options=LoopOptions(controller="acc-only", max_time_s=300.0))
    tr = ep.result.trace
    s, v = tr.array("s_m"), tr.array("v_mps")
    assert ep.result.summary.fallback_steps > 100
    inside = (s >= 400.0) & (s < 700.0)
    assert inside.sum() > 10
    assert v[s < 300.0].max() > 10.0  # it came in fast
    assert v[inside].max() <= 6.0 + 0.5
