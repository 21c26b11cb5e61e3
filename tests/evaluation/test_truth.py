"""The ground-truth evaluator counts what it claims to, on hand-written true-state logs whose
answer follows from the kinematics (oracle written here, not from the evaluator's code), and the
loop's live counters are checked against it.

Each log is scripted: a constant speed, a constant acceleration or a list of states, so that the
crossing time, the contact, the stretches above a limit and the work done are known in closed
form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecoacc.config.scenario import RoadConfig, SignalConfig, SpeedZone, load_scenario
from ecoacc.evaluation.metrics import D_MIN_TOL, LEAD_ACCEL_BOUND_MPS2, SPEEDING_TOL_MPS
from ecoacc.evaluation.truth import TruthLog, evaluate_truth, stop_line_crossings
from ecoacc.sim.summary import EpisodeMetrics, counter_mismatches

DT = 0.2


def _scenario(signals=(), road=None):
    sc = load_scenario("arcadia")
    return sc.replace(road=road or RoadConfig(length_m=1000.0, speed_limit_mps=15.0), signals=tuple(signals))


def _log(t, s, v, *, torque=None, gap=None, lead=None, sources=None) -> TruthLog:
    log = TruthLog(dt_s=DT)
    n = len(t) - 1
    gap = [math.nan] * (n + 1) if gap is None else gap
    lead = [math.nan] * (n + 1) if lead is None else lead
    log.start(t[0], s[0], v[0], gap[0], lead[0])
    for k in range(1, n + 1):
        log.add(t_s=t[k], s_m=s[k], v_mps=v[k], torque_nm=0.0 if torque is None else torque[k - 1],
                gap_m=gap[k], lead_v_mps=lead[k], source="mpc" if sources is None else sources[k - 1])
    return log


def _constant_accel(v0, a, steps, s0=0.0):
    t = np.arange(steps + 1) * DT
    v = np.maximum(v0 + a * t, 0.0)
    s = s0 + v0 * t + 0.5 * a * t * t
    return t, s, v


def test_the_crossing_time_is_that_of_the_constant_acceleration_motion():
    """From rest at 2 m/s^2 the bumper reaches 9 m at t = sqrt(2 * 9 / 2) = 3 s, speed 6 m/s."""
    t, s, v = _constant_accel(0.0, 2.0, 30)
    (i, tc, vc), = stop_line_crossings(t, s, v, [9.0], DT)
    assert i == 0 and tc == pytest.approx(3.0, abs=1e-9) and vc == pytest.approx(6.0, abs=1e-9)
    t, s, v = _constant_accel(12.0, 0.0, 50)  # constant speed: 100 m at 100 / 12 s
    (_, tc, _), = stop_line_crossings(t, s, v, [100.0], DT)
    assert tc == pytest.approx(100.0 / 12.0, abs=1e-9)


@pytest.mark.parametrize(("red", "counted"), [
    ((8.0, 30.0), 1),  # red from 8 s: the crossing at 8.333 s is in it
    ((8.4, 30.0), 0),  # red from 8.4 s: crossed 0.067 s before it
    ((0.0, 8.3), 0),  # the red ended at 8.3 s: crossed 0.033 s after it, on green
    ((0.0, 8.34), 1),  # ... or 0.007 s before the end: red
])
def test_a_red_crossing_counts_exactly_when_the_bumper_is_at_the_line_during_red(red, counted):
    sc = _scenario([SignalConfig(position_m=100.0, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=0.0)])
    t, s, v = _constant_accel(12.0, 0.0, 60)  # at the line at 100 / 12 = 8.333 s
    ev = evaluate_truth(sc, _log(t, s, v), [np.array([red])])
    assert ev.red_light_violations == counted
    if counted:
        assert ev.red_light_crossings[0].t_s == pytest.approx(100.0 / 12.0, abs=1e-9)
        assert ev.red_light_crossings[0].v_mps == pytest.approx(12.0, abs=1e-9)


def test_two_reds_and_a_green_of_three_signals_count_two_a_stop_before_the_line_none():
    sigs = [SignalConfig(position_m=p, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=0.0) for p in (50.0, 100.0, 150.0)]
    sc = _scenario(sigs)
    t, s, v = _constant_accel(10.0, 0.0, 100)  # lines at 5, 10, 15 s
    reds = [np.array([[4.0, 6.0]]), np.array([[11.0, 20.0]]), np.array([[14.0, 16.0], [70.0, 90.0]])]
    ev = evaluate_truth(sc, _log(t, s, v), reds)
    assert [(c.signal_index, round(c.t_s, 6)) for c in ev.red_light_crossings] == [(0, 5.0), (2, 15.0)]
    # braking from 10 m/s at 1 m/s^2 stops after 50 m: exactly at the first line, never past it
    t, s, v = _constant_accel(10.0, -1.0, 60)
    s = np.minimum(s, 50.0 - 1e-6)
    assert evaluate_truth(sc, _log(t, s, v), [np.array([[0.0, 100.0]])] * 3).red_light_violations == 0


def test_a_contact_counts_once_per_contact_and_one_passed_through_within_a_step_counts():
    sc = _scenario()
    n = 30
    t, s, v = _constant_accel(10.0, 0.0, n)
    # a car standing 15 m ahead of the start: gap = 15 - s, contact from s >= 15 (t = 1.5 s) ...
    gap = list(15.0 - s)
    lead = [0.0] * (n + 1)
    ev = evaluate_truth(sc, _log(t, s, v, gap=gap, lead=lead), [])
    assert len(ev.collisions) == 1 and ev.collisions[0]["t_s"] == pytest.approx(1.6, abs=1e-9)
    # ... separated: one step overlapping, then a new car 45 m from the start, overlapped from t = 4.6 s
    gap2 = [15.0 - x if x < 17.0 else 45.0 - x for x in s]
    ev2 = evaluate_truth(sc, _log(t, s, v, gap=gap2, lead=lead), [])
    assert [c["t_s"] for c in ev2.collisions] == pytest.approx([1.6, 4.6])
    # tunnelling: at 30 m/s a stopped car 0.1 m ahead is 6 m behind after one step; the next
    # sample shows another car far ahead. The swept gap shows the contact.
    t, s, v = _constant_accel(30.0, 0.0, 5)
    gap3 = [math.nan, 0.1, 80.0, 74.0, 68.0, 62.0]
    lead3 = [math.nan, 0.0, 0.0, 0.0, 0.0, 0.0]
    ev3 = evaluate_truth(sc, _log(t, s, v, gap=gap3, lead=lead3), [])
    assert len(ev3.collisions) == 1 and ev3.collisions[0]["t_s"] == pytest.approx(0.4, abs=1e-9)
    assert ev3.min_swept_gap_m == pytest.approx(0.1 + 0.5 * LEAD_ACCEL_BOUND_MPS2 * DT**2 - 30.0 * DT, abs=1e-9) and ev3.min_gap_m == pytest.approx(0.1)


def test_speeding_stretches_follow_the_zone_limits():
    zone = SpeedZone(start_m=100.0, end_m=200.0, limit_mps=8.0)
    sc = _scenario(road=RoadConfig(length_m=1000.0, speed_limit_mps=15.0, speed_zones=(zone,)))
    t, s, v = _constant_accel(10.0, 0.0, 200)  # 10 m/s: 2 m/s over the zone's 8 (> 0.5 tol), under 15
    ev = evaluate_truth(sc, _log(t, s, v), [])
    assert ev.speed_limit_violations == 1
    assert ev.max_speed_excess_mps == pytest.approx(2.0, abs=1e-9)
    # 8.4 m/s in the zone is within the 0.5 m/s tolerance: no stretch, the excess still reported
    t, s, v = _constant_accel(8.0 + SPEEDING_TOL_MPS - 0.1, 0.0, 200)
    ev = evaluate_truth(sc, _log(t, s, v), [])
    assert ev.speed_limit_violations == 0 and ev.max_speed_excess_mps == pytest.approx(0.4, abs=1e-9)


def test_d_min_breaches_are_stretches_below_the_floor_and_exclude_contacts():
    sc = _scenario()
    floor = sc.acc.d_min_m * (1.0 - D_MIN_TOL)
    t, s, v = _constant_accel(10.0, 0.0, 10)
    gap = [10.0, 8.0, floor - 0.5, floor - 1.0, 8.0, floor - 0.2, 9.0, 9.0, 9.0, 9.0, 9.0]
    lead = [10.0] * 11
    ev = evaluate_truth(sc, _log(t, s, v, gap=gap, lead=lead), [])
    assert ev.d_min_violations == 2 and not ev.collisions
    assert [b["t_s"] for b in ev.d_min_breaches] == pytest.approx([0.4, 1.0])


def test_stops_count_each_fall_below_walking_pace_after_moving():
    sc = _scenario()
    v = [0.0, 0.0, 3.0, 6.0, 3.0, 0.0, 0.0, 4.0, 0.05, 0.05, 2.0, 0.0]  # moves, stops, moves, stops, moves, stops
    s = np.concatenate(([0.0], np.cumsum(0.5 * (np.array(v[1:]) + np.array(v[:-1])) * DT)))
    t = np.arange(len(v)) * DT
    assert evaluate_truth(sc, _log(t, s, v), []).stops == 3


def test_energy_is_the_positive_work_of_the_applied_torque():
    sc = _scenario()
    r = sc.vehicle.wheel_radius_m
    t, s, v = _constant_accel(10.0, 0.0, 10)  # 2 m a step
    torque = [500.0] * 5 + [-800.0] * 5  # braking work does not pay back
    ev = evaluate_truth(sc, _log(t, s, v, torque=torque), [])
    assert ev.energy_j == pytest.approx(500.0 / r * 2.0 * 5, rel=1e-12)


def test_the_live_counters_are_checked_against_the_evaluator():
    """A live counter that drifts from the evaluator is named with both values."""
    sc = _scenario([SignalConfig(position_m=100.0, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=0.0)])
    t, s, v = _constant_accel(12.0, 0.0, 60)
    ev = evaluate_truth(sc, _log(t, s, v, torque=[300.0] * 60), [np.array([[8.0, 30.0]])])
    live = EpisodeMetrics(sc)
    assert set(counter_mismatches(live, ev)) == {"red_light_violations", "energy_j"}
    live.energy_j = ev.energy_j * (1.0 + 1e-6)
    live.stops = 1
    mm = counter_mismatches(live, ev)
    assert mm["stops"] == [1, 0] and mm["red_light_violations"] == [0, 1] and "energy_j" in mm


def test_bad_red_windows_are_refused():
    sc = _scenario([SignalConfig(position_m=100.0, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=0.0)])
    t, s, v = _constant_accel(12.0, 0.0, 5)
    with pytest.raises(ValueError, match="red_windows"):
        evaluate_truth(sc, _log(t, s, v), [])
