"""A plan from a standstill may begin with a wait (``eco.max_wait_s``): a car standing just
before a red line has a plan that meets the window, not the cruise fallback.

Every move of the DP is at least ``eco.min_speed_mps`` fast, so without the wait a car standing
0.6 m before a red line crosses within a few seconds in every plan. The figures below are
computed here from the signal's program and the trajectory (the crossing time, the window's
start), not from the planner's own checks.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_dp_reference import quantile

from ecoacc.config.scenario import Pmf, RoadConfig, SignalConfig, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.planning.dp import EcoPlanner, PlannerState
from ecoacc.sim.loop import LoopOptions, run_episode

CTRL_DT_S = 0.2  # [s] the reference task's step


@pytest.fixture(scope="module")
def arcadia():
    return load_scenario("arcadia")


def _window_start(sc, sig, t_s: float) -> float:
    """The next green onset after ``t_s`` plus the chance constraint's margin: the program's onset
    ``offset + n cycle``, then at least the ACC's hold and the eta-quantile of the queue delay
    (the two-signal reference's quantile, independent of the planner's)."""
    n = np.ceil((t_s - sig.offset_s) / sig.cycle_s)
    onset = sig.offset_s + n * sig.cycle_s
    return onset + max(quantile(sig.queue_delay_s, sc.eco.reliability), sc.crossing_hold_s)


@pytest.mark.parametrize("t_s", [30.0, 40.0])
def test_a_car_standing_before_a_red_line_waits_for_the_window(arcadia, t_s):
    """Signal 1 of arcadia is red from 14 to 52 s (offset 50 s, cycle 90 s, red 38 s); a car
    stands 0.6 m before it. The plan is feasible, stands still at the start and crosses at
    the window's start, within a second of it (the move off is about 2 s long)."""
    sig = arcadia.signals[0]
    start = _window_start(arcadia, sig, t_s)
    res = EcoPlanner(arcadia).solve(PlannerState(sig.position_m - 0.6, 0.0, t_s))
    assert res.feasible, res.message
    tr = res.trajectory
    assert tr.s_m[1] == tr.s_m[0] and tr.v_mps[1] == 0.0  # a wait: the same place, later
    assert tr.wheel_torque_nm[0] == 0.0  # the brakes hold the car
    crossing = res.crossings[0]
    assert start - 1e-6 <= crossing.time_s <= start + 1.0
    assert tr.t_s[1] <= crossing.time_s <= tr.t_s[1] + 3.0


@pytest.mark.parametrize("s_m", [37.75, 37.85, 37.9, 40.0])
def test_the_wait_lengthens_the_stage_the_car_stands_in(arcadia, s_m):
    """Eq. 4's time term is the sum of the stages' squared times; a wait at a standstill adds to
    the stage the car stands in. Standing in the back half of arcadia's stage 32..42 m (the first
    move then goes on to 52 m), the plan's reported time term equals the sum over its stages of
    (t at the stage's end - t at its start)^2, the wait inside the first, to 1e-9 relative.
    (The wait used to be charged on the whole two-stage move: 82 s^2 too much at 37.85 m.)"""
    sc = arcadia.with_eco(trade_off="lambda")
    res = EcoPlanner(sc).solve(PlannerState(s_m, 0.0, 30.0))
    assert res.feasible, res.message
    tr = res.trajectory
    assert tr.s_m[1] == tr.s_m[0] and tr.t_s[1] > tr.t_s[0] + 1.0  # it waits
    moved = np.r_[True, np.diff(tr.s_m) > 0.0]
    t_ends = np.asarray(tr.t_s)[moved]
    stage_s = np.diff(np.r_[tr.t_s[0], t_ends[1:]])  # the first stage from the start, wait included
    assert res.time_cost_s2 == pytest.approx(float(np.sum(stage_s ** 2)), rel=1e-9)


def test_the_value_of_a_standing_car_has_no_step_where_its_first_move_reaches_further(arcadia):
    """10 cm either side of the point where the first move from rest goes on to the next
    boundary (37.8 m, the middle of the stage before the 42 m line), standing at a red line, the
    plan's cost moves by less than 0.5 % (it moved by 1.9 % when the wait was charged on the
    whole move)."""
    sc = arcadia.with_eco(trade_off="lambda")
    planner = EcoPlanner(sc)
    a, b = (planner.solve(PlannerState(s, 0.0, 30.0)) for s in (37.75, 37.85))
    assert a.feasible and b.feasible
    assert abs(b.cost - a.cost) <= 0.005 * a.cost


def test_a_car_creeping_at_the_standstill_speed_is_planned_at_rest(arcadia):
    """A car at 0.05 m/s stands (``kernel.STANDSTILL_MPS``): its plan is that of the car at rest,
    point for point, and the offline reference that follows the plan's speed over time
    (``offline_reference``, eco-offline's) is 0 after its first entry until the wait ends and reaches the line
    no earlier than the window. (The plan used to keep 0.05 m/s through the wait, and the
    offline reference rolled the car to the line 0.6 s before the window, at 51.6 s.)"""
    from ecoacc.sim.eco_task import offline_reference

    sc = arcadia.with_eco(trade_off="lambda")
    sig = sc.signals[0]
    s0, t0 = sig.position_m - 0.6, 30.0
    rest, creep = (EcoPlanner(sc).solve(PlannerState(s0, v0, t0)) for v0 in (0.0, 0.05))
    assert rest.feasible and creep.feasible
    np.testing.assert_allclose(creep.trajectory.v_mps, rest.trajectory.v_mps, atol=1e-12)
    np.testing.assert_allclose(creep.trajectory.t_s, rest.trajectory.t_s, atol=1e-12)
    assert creep.cost == pytest.approx(rest.cost, rel=1e-12)
    wait_end = creep.trajectory.t_s[1]
    ref = offline_reference(creep, t0, 0.05, CTRL_DT_S, 150)
    t = t0 + CTRL_DT_S * np.arange(len(ref))
    assert ref[0] == pytest.approx(0.05)  # the reference's first entry is the car's own speed
    assert np.all(ref[1:][t[1:] < wait_end - 1e-9] == 0.0)
    s = s0 + np.concatenate([[0.0], np.cumsum(0.5 * (ref[1:] + ref[:-1]) * CTRL_DT_S)])
    assert t[np.argmax(s >= sig.position_m)] >= _window_start(sc, sig, t0) - 1e-6


def test_without_the_wait_the_same_car_has_no_plan(arcadia):
    """The case is what it claims: with ``eco.max_wait_s = 0`` every plan crosses early."""
    sc = arcadia.with_eco(max_wait_s=0.0)
    sig = sc.signals[0]
    res = EcoPlanner(sc).solve(PlannerState(sig.position_m - 0.6, 0.0, 30.0))
    assert not res.feasible
    assert res.crossings[0].time_s < _window_start(sc, sig, 30.0) - 5.0


def test_the_reference_holds_the_car_at_rest_until_the_wait_ends(arcadia):
    """The policy's time-domain reference (what the ACC tracks) is 0 while the plan waits and
    moves off at its end; integrated, it reaches the line no earlier than the window opens."""
    sig = arcadia.signals[0]
    s0, t0 = sig.position_m - 0.6, 30.0
    res = EcoPlanner(arcadia).solve(PlannerState(s0, 0.0, t0))
    wait_end = float(res.trajectory.t_s[1])
    ref = res.policy.reference(s0, 0.0, t0, CTRL_DT_S, 200)
    t = t0 + CTRL_DT_S * np.arange(len(ref))
    assert np.all(ref[t < wait_end - CTRL_DT_S] == 0.0)
    moving = t[ref > 0.0]
    assert moving.size and abs(moving[0] - wait_end) <= 1.5 * CTRL_DT_S
    s = s0 + np.concatenate([[0.0], np.cumsum(0.5 * (ref[1:] + ref[:-1]) * CTRL_DT_S)])
    t_line = t[np.argmax(s >= sig.position_m)]
    assert t_line >= _window_start(arcadia, sig, t0) - CTRL_DT_S


def test_only_a_standing_car_waits(arcadia):
    """The policy holds a car at rest (no torque: the brakes), brakes one that still rolls at
    standstill speed (``kernel.STANDSTILL_MPS``), and never stops a car already moving off: its
    move would start again from rest, not from its speed."""
    sig = arcadia.signals[0]
    s0 = sig.position_m - 0.6
    res = EcoPlanner(arcadia).solve(PlannerState(s0, 0.0, 30.0))
    assert res.policy.control(s0, 0.0, 30.0) == (0.0, 0.0, 0.0)
    v_next, a, torque = res.policy.control(s0, 0.04, 30.0)
    assert v_next == 0.0 and a == arcadia.vehicle.accel_min_mps2 and torque < 0.0
    v_next, a, _ = res.policy.control(s0, 0.3, 30.0)
    assert v_next >= arcadia.eco.min_speed_mps and a > 0.0


# --- closed loop: the car starts 5 m before a line that is red until 25 s -------------------------
SIGNAL = SignalConfig(position_m=5.0, cycle_s=60.0, red_s=30.0, yellow_s=3.0, offset_s=25.0,
                      queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))


def _standing_start(max_wait_s: float):
    base = load_scenario("arcadia")
    return base.replace(road=RoadConfig(length_m=400.0, speed_limit_mps=15.0), signals=(SIGNAL,),
                        eco=dataclasses.replace(base.eco, max_travel_time_s=150.0, max_wait_s=max_wait_s))


@pytest.mark.parametrize(("max_wait_s", "planned"), [(120.0, True), (0.0, False)])
def test_a_trip_that_starts_at_a_red_line_follows_a_plan_that_waits(max_wait_s, planned):
    """From rest 5 m before a line that turns green at 25 s: with the wait every plan of the trip
    is followable and the reference stays at 0 until the green (the ACC is not asked to run
    at the red); without it the first plans are infeasible and the reference is the cruise
    speed (counted in ``planner_infeasible_steps``). Either way the car stands until the green
    and crosses on it (computed from the trace)."""
    sc = _standing_start(max_wait_s)
    res = run_episode(sc, BuiltinCorridorEnv(sc, traffic="none"), seed=0,
                      options=LoopOptions(controller="eco-acc", max_time_s=120.0))
    t, s, v_ref = res.trace.array("t_s"), res.trace.array("s_m"), res.trace.array("v_ref_mps")
    onset = SIGNAL.offset_s
    t_cross = t[np.argmax(s >= SIGNAL.position_m)]
    assert onset <= t_cross <= onset + 6.0
    assert res.summary.red_light_violations == 0
    before = t < onset - 1.0
    if planned:
        assert res.summary.planner_infeasible_steps == 0
        assert np.all(v_ref[before] <= 0.05)
    else:
        assert res.summary.planner_infeasible_steps > 0.5 * before.sum()
        assert np.median(v_ref[before]) > 10.0
