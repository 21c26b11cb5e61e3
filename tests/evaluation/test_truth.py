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
from ecoacc.models.kinematics import STOP_SPEED_MPS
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
    """From rest at 2 m/s^2 the bumper reaches 8.41 m at t = sqrt(8.41) = 2.9 s (mid-step), at
    5.8 m/s; at a constant 12 m/s, 100 m at 100 / 12 s; creeping at 0.5 m/s, 1.05 m at 2.1 s."""
    t, s, v = _constant_accel(0.0, 2.0, 30)
    (i, tc, vc), = stop_line_crossings(t, s, v, [8.41], DT)
    assert i == 0 and tc == pytest.approx(2.9, abs=1e-9) and vc == pytest.approx(5.8, abs=1e-9)
    t, s, v = _constant_accel(12.0, 0.0, 50)
    (_, tc, vc), = stop_line_crossings(t, s, v, [100.0], DT)
    assert tc == pytest.approx(100.0 / 12.0, abs=1e-9) and vc == pytest.approx(12.0, abs=1e-9)
    t, s, v = _constant_accel(0.5, 0.0, 20)
    (_, tc, vc), = stop_line_crossings(t, s, v, [1.05], DT)
    assert tc == pytest.approx(2.1, abs=1e-9) and vc == pytest.approx(0.5, abs=1e-9)
    # braking from 1 m/s at 0.5 m/s^2: 0.5 m = t - t^2 / 4 at t = 2 - sqrt(2), speed 1 / sqrt(2)
    t, s, v = _constant_accel(1.0, -0.5, 5)
    (_, tc, vc), = stop_line_crossings(t, s, v, [0.5], DT)
    assert tc == pytest.approx(2.0 - math.sqrt(2.0), abs=1e-9) and vc == pytest.approx(math.sqrt(0.5), abs=1e-9)


def test_crossings_are_listed_in_time_order():
    """Braking from 10 m/s at 1 m/s^2: the line at 20 m is passed before the one at 40 m, and
    faster (the order by time is not the order by speed)."""
    t, s, v = _constant_accel(10.0, -1.0, 40)
    got = stop_line_crossings(t, s, v, [20.0, 40.0], DT)
    assert [c[0] for c in got] == [0, 1] and got[0][2] > got[1][2]
    assert [c[1] for c in got] == pytest.approx([10.0 - math.sqrt(60.0), 10.0 - math.sqrt(20.0)], abs=1e-9)


@pytest.mark.parametrize(("red", "counted"), [((0.625, 10.0), 1), ((0.0, 0.625), 0)])
def test_a_red_interval_holds_from_its_onset_and_ends_before_its_end(red, counted):
    """Exact binary fractions: 8 m/s, 0.25 s steps, the line at 5 m is reached at 0.625 s."""
    sc = _scenario([SignalConfig(position_m=5.0, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=0.0)])
    log = TruthLog(dt_s=0.25)
    log.start(0.0, 0.0, 8.0)
    for k in range(1, 8):
        log.add(t_s=0.25 * k, s_m=2.0 * k, v_mps=8.0, torque_nm=0.0, gap_m=None, lead_v_mps=None, source="mpc")
    assert evaluate_truth(sc, log, [np.array([red])]).red_light_violations == counted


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
    sigs = [SignalConfig(position_m=p, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=0.0)
            for p in (50.0, 100.0, 150.0)]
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
    assert ev.collisions[0]["source"] == "gap" and ev.collisions[0]["row"] == 8  # the state after step 8
    # a contact right after the first step counts too
    ev1 = evaluate_truth(sc, _log(t, s, v, gap=[1.0, -1.0] + [math.nan] * (n - 1), lead=lead), [])
    assert [c["t_s"] for c in ev1.collisions] == pytest.approx([0.2])
    # touching counts: a gap of exactly 0 m
    gap0 = [1.0, 0.5, 0.0, 0.0, 2.0] + [math.nan] * (n - 4)
    assert len(evaluate_truth(sc, _log(t, s, v, gap=gap0, lead=lead), []).collisions) == 1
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
    swept = 0.1 + 0.5 * LEAD_ACCEL_BOUND_MPS2 * DT**2 - 30.0 * DT
    assert ev3.min_swept_gap_m == pytest.approx(swept, abs=1e-9) and ev3.min_gap_m == pytest.approx(0.1)


def test_simulator_reports_add_the_contacts_the_gaps_do_not_show():
    """A follower's rear-end (no gap of the ego shows it) is added as unavoidable; a report at a
    contact the gaps show is that contact, not a second one."""
    sc = _scenario()
    n = 30
    t, s, v = _constant_accel(10.0, 0.0, n)
    gap = list(15.0 - s)
    lead = [0.0] * (n + 1)
    reports = [{"t_s": 1.6, "other": "lead", "ego_role": "collider", "same_lane": True},
               {"t_s": 4.0, "other": "follower", "ego_role": "victim", "same_lane": True}]
    reports[1].update(type="collision", s_m=40.0, v_mps=10.0)
    ev = evaluate_truth(sc, _log(t, s, v, gap=gap, lead=lead), [], env_collisions=reports)
    assert [(c["t_s"], c["source"]) for c in ev.collisions] == [(pytest.approx(1.6), "gap"), (4.0, "simulator")]
    rec = ev.collisions[1]
    assert rec["avoidable"] is False and rec["reason"] == "a follower on the ego's lane hit the ego"
    assert (rec["ego_role"], rec["type"], rec["other"], rec["same_lane"], rec["s_m"], rec["v_mps"]) == (
        "victim", "collision", "follower", True, 40.0, 10.0)
    assert evaluate_truth(sc, _log(t, s, v), [], env_collisions=reports[1:]).collisions[0]["t_s"] == 4.0
    # the other two kinds of report: the ego hit something its gap did not show; crossing traffic
    others = [{"t_s": 5.0, "other": "x", "ego_role": "collider", "same_lane": True},
              {"t_s": 6.0, "other": "y", "ego_role": "victim", "same_lane": False}]
    got = evaluate_truth(sc, _log(t, s, v), [], env_collisions=others).collisions
    assert [(c["avoidable"], c["reason"]) for c in got] == [
        (True, "the ego hit a vehicle the true gap did not show"),
        (True, "crossing or merging traffic hit the ego (e.g. still in the junction)")]


def test_a_log_without_a_step_counts_nothing():
    sc = _scenario([SignalConfig(position_m=100.0, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=0.0)])
    log = TruthLog(dt_s=DT)
    log.start(0.0, 0.0, 10.0)
    ev = evaluate_truth(sc, log, [np.array([[0.0, 60.0]])])
    assert (ev.steps, ev.energy_j, ev.stops, ev.red_light_violations, len(ev.collisions)) == (0, 0.0, 0, 0, 0)
    assert ev.longest_standstill_s == 0.0 and not ev.comfort["comfort_exceedance"]


def test_the_counts_of_an_empty_road():
    """No vehicle ahead: no gap figures at all (None, not NaN), no contacts, and the number of
    steps is the log's."""
    sc = _scenario()
    t, s, v = _constant_accel(10.0, 0.0, 12)
    ev = evaluate_truth(sc, _log(t, s, v), [])
    assert ev.steps == 12 and ev.min_gap_m is None and ev.min_swept_gap_m is None and not ev.collisions


def test_hard_braking_is_a_comfort_exceedance_unless_the_braking_fallback_commanded_it():
    """After 5 s at 20 m/s (past the initial transient), 6 m/s^2 for 3 s exceeds the ISO 15622 2 s
    average deceleration limit (3.5 m/s^2 at 20 m/s up to 5 at 5 m/s) where the MPC commanded it;
    commanded by the braking fallback, it is emergency braking."""
    sc = _scenario(road=RoadConfig(length_m=1000.0, speed_limit_mps=20.0))
    tb, sb, vb = _constant_accel(20.0, -6.0, 15)
    t = np.concatenate((np.arange(25) * DT, 5.0 + tb))
    s = np.concatenate((np.arange(25) * DT * 20.0, 100.0 + sb))
    v = np.concatenate((np.full(25, 20.0), vb))
    n = len(t) - 1
    ev = evaluate_truth(sc, _log(t, s, v, sources=["mpc"] * n), [])
    dec = ev.comfort["comfort_detail"]["decel"]
    assert ev.comfort["comfort_exceedance"] and dec["limit"] < dec["value"] <= 6.0 + 1e-9
    assert ev.comfort["peak_decel_mps2"] == pytest.approx(6.0, abs=1e-9)
    assert not evaluate_truth(sc, _log(t, s, v, sources=["braking"] * n), []).comfort["comfort_exceedance"]


def test_the_longest_standstill_is_the_longest_run_of_standing_steps():
    sc = _scenario()
    v = [5.0, 2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0]
    s = np.concatenate(([0.0], np.cumsum(0.5 * (np.array(v[1:]) + np.array(v[:-1])) * DT)))
    t = np.arange(len(v)) * DT
    assert evaluate_truth(sc, _log(t, s, v), []).longest_standstill_s == pytest.approx(6 * DT)
    # STOP_SPEED_MPS itself is moving; a log that never stands has no standstill
    for v, longest in (([1.0, STOP_SPEED_MPS, STOP_SPEED_MPS, 1.0], 0.0), ([3.0, 2.0, 1.0], 0.0)):
        s = np.concatenate(([0.0], np.cumsum(0.5 * (np.array(v[1:]) + np.array(v[:-1])) * DT)))
        assert evaluate_truth(sc, _log(np.arange(len(v)) * DT, s, v), []).longest_standstill_s == longest


def test_speeding_stretches_follow_the_zone_limits():
    zone = SpeedZone(start_m=100.0, end_m=200.0, limit_mps=8.0)
    sc = _scenario(road=RoadConfig(length_m=1000.0, speed_limit_mps=15.0, speed_zones=(zone,)))
    t, s, v = _constant_accel(10.0, 0.0, 200)  # 10 m/s: 2 m/s over the zone's 8 (> 0.5 tol), under 15
    ev = evaluate_truth(sc, _log(t, s, v), [])
    assert ev.speed_limit_violations == 1
    assert ev.max_speed_excess_mps == pytest.approx(2.0, abs=1e-9)
    assert ev.speed_limit_violation_events[0]["t_s"] == pytest.approx(10.0)  # at 100 m
    # 8.4 m/s in the zone is within the 0.5 m/s tolerance: no stretch, the excess still reported
    t, s, v = _constant_accel(8.0 + SPEEDING_TOL_MPS - 0.1, 0.0, 200)
    ev = evaluate_truth(sc, _log(t, s, v), [])
    assert ev.speed_limit_violations == 0 and ev.max_speed_excess_mps == pytest.approx(0.4, abs=1e-9)


def test_d_min_breaches_are_stretches_below_the_floor_and_exclude_contacts():
    sc = _scenario()
    floor = sc.acc.d_min_m * (1.0 - D_MIN_TOL)
    t, s, v = _constant_accel(10.0, 0.0, 10)
    # 3.0 m is d_min itself: above the floor 0.9 d_min = 2.7 m; exactly at the floor is no breach
    gap = [10.0, 8.0, floor - 0.5, floor - 1.0, 8.0, floor - 0.2, 3.0, floor, 9.0, 9.0, 9.0]
    lead = [10.0] * 11
    ev = evaluate_truth(sc, _log(t, s, v, gap=gap, lead=lead), [])
    assert ev.d_min_violations == 2 and not ev.collisions
    assert [b["t_s"] for b in ev.d_min_breaches] == pytest.approx([0.4, 1.0])
    first = ev.d_min_breaches[0]
    assert first["gap_m"] == pytest.approx(floor - 0.5) and first["floor_m"] == pytest.approx(2.7)


def test_stops_count_each_fall_below_walking_pace_after_moving():
    sc = _scenario()
    v = [0.0, 0.0, 3.0, 6.0, 3.0, 0.0, 0.0, 4.0, 0.05, 0.05, 2.0, 0.0]  # moves, stops, moves, stops, moves, stops
    s = np.concatenate(([0.0], np.cumsum(0.5 * (np.array(v[1:]) + np.array(v[:-1])) * DT)))
    t = np.arange(len(v)) * DT
    assert evaluate_truth(sc, _log(t, s, v), []).stops == 3
    # at the threshold: STOP_SPEED_MPS is moving, anything below it is standing
    for v, stops in (([0.0, STOP_SPEED_MPS, 0.0], 1), ([0.0, 0.09, 0.0], 0), ([1.0, STOP_SPEED_MPS, 1.0], 0),
                     ([0.0, 1.0, 2.0], 0)):
        s = np.concatenate(([0.0], np.cumsum(0.5 * (np.array(v[1:]) + np.array(v[:-1])) * DT)))
        assert evaluate_truth(sc, _log(np.arange(3) * DT, s, v), []).stops == stops, v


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


def test_a_log_must_start_before_it_grows():
    with pytest.raises(ValueError, match="^TruthLog.add before TruthLog.start$"):
        TruthLog(dt_s=DT).add(t_s=0.2, s_m=1.0, v_mps=5.0, torque_nm=0.0, gap_m=None, lead_v_mps=None, source="mpc")


def test_bad_red_windows_are_refused():
    sc = _scenario([SignalConfig(position_m=100.0, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=0.0)])
    t, s, v = _constant_accel(12.0, 0.0, 5)
    with pytest.raises(ValueError, match="red_windows"):
        evaluate_truth(sc, _log(t, s, v), [])
