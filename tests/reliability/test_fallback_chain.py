"""Each link of the ACC fallback chain (MPC -> shifted plan -> deterministic braking) under faults.

Controller level: injected solver failures (FaultyMpc) and invalid observations. Closed loop:
:func:`~ecoacc.reliability.episode.run_faulty_episode` hands the loop an ACC on a FaultyMpc.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ecoacc.config.scenario import RoadConfig, SignalConfig, TrafficEvent, load_scenario
from ecoacc.control.controller import AccController
from ecoacc.envs.builtin import EnvOptions
from ecoacc.evaluation.metrics import D_MIN_TOL
from ecoacc.models.observation import Observation, RadarTrack
from ecoacc.reliability.episode import run_faulty_episode
from ecoacc.reliability.faults import FaultSpec, FaultyMpc
from ecoacc.sim.loop import LoopOptions


@pytest.fixture(scope="module")
def scenario():
    sc = load_scenario("arcadia")
    tr = dataclasses.replace(
        sc.traffic,
        density_veh_per_km=0.0,
        side_inflow_veh_per_h=0.0,
        turn_prob=0.0,
        cut_in_rate_per_km=0.0,
        desired_speed_std_mps=0.0,
    )
    return sc.replace(road=RoadConfig(length_m=600.0, speed_limit_mps=15.0), signals=(), traffic=tr)


def follow_obs(t, s, v=12.0, gap=25.0):
    return Observation(
        t_s=t, s_m=s, v_mps=v, a_mps2=0.0, radar=RadarTrack(gap_m=gap, rel_speed_mps=0.0), spat=(), done=False
    )


def ctrl(scenario, **faults):
    return AccController(
        scenario, mpc=FaultyMpc(scenario, FaultSpec(**faults), seed=0, enforce_deadline=False), realtime=False
    )


def test_link_1_mpc(scenario):
    res = ctrl(scenario).step(follow_obs(0.0, 0.0), np.full(41, 12.0))
    assert (res.source, res.status) == ("mpc", "solved")


def test_link_2_shifted_plan_after_a_failed_solve(scenario):
    c = ctrl(scenario, mpc_burst_s=0.2, mpc_burst_start_s=0.2)
    first = c.step(follow_obs(0.0, 0.0), np.full(41, 12.0))
    s1 = float(first.predicted_v_mps[0] + first.predicted_v_mps[1]) * 0.1
    res = c.step(follow_obs(0.2, s1, v=float(first.predicted_v_mps[1]), gap=25.0), np.full(41, 12.0))
    assert (res.source, res.status) == ("shifted", "solver_failed")
    assert res.torque_nm == pytest.approx(first.predicted_torque_nm[1])


def test_link_3_braking_without_a_plan(scenario):
    res = ctrl(scenario, mpc_failure_prob=1.0).step(follow_obs(0.0, 0.0, gap=8.0), np.full(41, 12.0))
    assert (res.source, res.status) == ("braking", "solver_failed") and res.torque_nm < 0.0


@pytest.mark.parametrize("field,value", [("v_mps", math.nan), ("v_mps", -2.0), ("s_m", math.inf)])
def test_link_3_blind_braking_on_invalid_input(scenario, field, value):
    o = dataclasses.replace(follow_obs(0.0, 0.0), **{field: value})
    res = ctrl(scenario).step(o, np.full(41, 12.0))
    assert (res.source, res.status) == ("braking", "invalid_input") and res.torque_nm < 0.0


@pytest.mark.parametrize("burst_s,links", [(2.0, {"shifted"}), (10.0, {"shifted", "braking"})])
def test_closed_loop_burst_behind_a_lead(scenario, burst_s, links):
    """A burst of solver failures while following: the shifted plan bridges it; a burst longer than
    the horizon (8 s) ends in deterministic braking; no collision either way."""
    faults = FaultSpec(mpc_burst_s=burst_s, mpc_burst_start_s=5.0)
    ep = run_faulty_episode(
        scenario,
        seed=0,
        faults=faults,
        loop_options=LoopOptions(controller="acc-only", max_time_s=30.0),
        env_options=EnvOptions(
            initial_v_mps=12.0,
            density_veh_per_km=0.0,
            events=(TrafficEvent(kind="slow_vehicle", t_s=0.0, gap_m=20.0, speed_mps=10.0),),
        ),
    )
    src = ep.evaluation["control_sources"]
    assert links <= set(src) and ep.evaluation["collisions"] == []
    # neither link lets the gap fall below the following gap the ACC keeps behind a 10 m/s lead,
    # d_min + time_gap * v_L (13 m), by more than the d_min tolerance (measured: 14.0 m)
    acc = scenario.acc
    assert ep.evaluation["min_gap_m"] >= (acc.d_min_m + acc.time_gap_s * 10.0) * (1.0 - D_MIN_TOL)
    assert ep.evaluation["d_min_violations_avoidable"] == ep.evaluation["d_min_violations_unavoidable"] == 0


@pytest.mark.parametrize("rate", [0.01, 0.1])
def test_closed_loop_random_failures_at_a_red(scenario, rate):
    faults = FaultSpec(mpc_failure_prob=rate)
    sig = SignalConfig(position_m=150.0, cycle_s=264.0, red_s=60.0, yellow_s=4.0, offset_s=40.0)
    sc = scenario.replace(signals=(sig,))
    ep = run_faulty_episode(
        sc,
        seed=1,
        faults=faults,
        loop_options=LoopOptions(controller="acc-only", max_time_s=120.0),
        env_options=EnvOptions(initial_v_mps=12.0, density_veh_per_km=0.0),
    )
    assert ep.evaluation["red_light_violations"] == 0 and ep.evaluation["completed"]
    if rate >= 0.1:
        assert ep.evaluation["control_sources"].get("shifted", 0) > 0


@pytest.mark.parametrize("outage_s", [1.0, 3.0, 10.0])
def test_spat_outage_approaching_a_green_is_treated_as_red(scenario, outage_s):
    """SPaT lost for longer than 1 s while approaching: the line is treated as red, no red is run,
    and the trip goes on once SPaT is back."""
    sig = SignalConfig(position_m=200.0, cycle_s=100.0, red_s=30.0, yellow_s=4.0, offset_s=0.0)
    sc = scenario.replace(signals=(sig,))
    ep = run_faulty_episode(
        sc,
        seed=0,
        faults=FaultSpec(spat_outage_s=outage_s, spat_outage_start_s=8.0),
        loop_options=LoopOptions(controller="acc-only", max_time_s=90.0),
        env_options=EnvOptions(initial_v_mps=12.0, density_veh_per_km=0.0),
        traffic="none",
    )
    assert ep.evaluation["red_light_violations"] == 0 and ep.evaluation["completed"]
