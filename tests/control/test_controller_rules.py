"""The ACC controller's own rules (``ecoacc.control.controller``), each with numbers worked out
by hand: the comfort envelopes that shape the reference, the required deceleration of the
emergency switch at its floors and thresholds, the speed limits ahead, the brake limit on a
grade, and what the fallback chain commands when the MPC fails or the input is invalid.

Envelope numbers: comfort deceleration b = 2 m/s^2, so a stop envelope at distance d allows
sqrt(4 d) (d = 9 m: 6 m/s), a lower limit v_c at distance d allows sqrt(v_c^2 + 4 d)
(6 m/s at 16 m: 10 m/s), a lead at v_L with the gap G - D beyond the desired one allows
sqrt(v_L^2 + 4 (G - D)); dt 0.2 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecoacc.config.scenario import RoadConfig, SpeedZone, load_scenario
from ecoacc.control.controller import EMERGENCY_HOLD_S, AccController, shape_reference
from ecoacc.control.mpc import TL_HARD, AccMpc, MpcResult
from ecoacc.control.signal_logic import DECISION_STOP, StopLinePlan
from ecoacc.models.kinematics import LEAD_BRAKING_MPS2, MIN_ROOM_M
from ecoacc.models.observation import Observation, RadarTrack
from ecoacc.units import GRAVITY_MPS2

SC = load_scenario("arcadia")
ACC = SC.acc
N = ACC.horizon_steps
DT = 0.2


def _shape(v_ref, **kw):
    args = dict(dt_s=DT, comfort_decel_mps2=2.0, accel_mps2=2.0, stop_distance_m=None,
                stop_until_s=math.inf, gap_m=None, lead_speed_mps=0.0, desired_gap_m=0.0,
                open_speed_mps=2.0, open_time_s=1.0)
    args.update(kw)
    return shape_reference(np.asarray(v_ref, dtype=float), **args)


# ---- shape_reference --------------------------------------------------------------------------

def test_nothing_ahead_leaves_the_reference_and_clips_it_at_zero():
    out = _shape([10.0, 12.0, -1.0, 3.0])
    assert out.tolist() == [10.0, 12.0, 0.0, 3.0]


def test_the_stop_envelope_by_hand():
    """d = 9 m: step 0 and step 1 are at s = 0 (6 m/s); step 2 at s = 0.1 (6 + 6) = 1.2 m."""
    out = _shape(np.full(4, 15.0), stop_distance_m=9.0)
    assert out[0] == 6.0 and out[1] == 6.0
    assert out[2] == pytest.approx(math.sqrt(4.0 * (9.0 - 1.2)), abs=1e-12)
    s3 = 1.2 + 0.1 * (6.0 + out[2])  # 6 m/s -> out[2] (a decrease: not accel-limited)
    assert out[3] == pytest.approx(math.sqrt(4.0 * (9.0 - s3)), abs=1e-12)


def test_the_stop_envelope_is_zero_past_the_line():
    assert _shape(np.full(3, 15.0), stop_distance_m=-2.0).tolist() == [0.0, 0.0, 0.0]


def test_the_stop_envelope_applies_while_step_k_minus_1_is_before_the_red_end():
    """stop_until 0.4 s: steps 0, 1, 2 ((k - 1) dt = -0.2, 0, 0.2 < 0.4) stop, step 3 does not."""
    out = _shape(np.full(5, 10.0), stop_distance_m=0.0, stop_until_s=0.4)
    assert out.tolist() == [0.0, 0.0, 0.0, 10.0, 10.0]


def test_the_travel_uses_the_acceleration_limit():
    """From 0 m/s (the reference at step 0), 2 m/s^2: 0.4, 0.8 m/s at steps 1, 2; the travel to
    step 3 is 0.1 (0 + 0.4) + 0.1 (0.4 + 0.8) = 0.16 m, so step 3's stop envelope at d = 1 m is
    sqrt(4 x 0.84)."""
    out = _shape([0.0, 15.0, 15.0, 15.0], stop_distance_m=1.0)
    assert out[0] == 0.0 and out[1] == 2.0
    assert out[2] == pytest.approx(math.sqrt(4.0 * (1.0 - 0.04)), abs=1e-12)
    assert out[3] == pytest.approx(math.sqrt(4.0 * (1.0 - 0.16)), abs=1e-12)


def test_a_lower_speed_limit_ahead_by_hand():
    out = _shape(np.full(3, 15.0), speed_caps=((16.0, 6.0),))
    assert out[0] == 10.0 and out[1] == 10.0
    assert out[2] == pytest.approx(math.sqrt(36.0 + 4.0 * (16.0 - 2.0)), abs=1e-12)  # s = 0.1 (10 + 10)
    assert _shape(np.full(2, 15.0), speed_caps=((-1.0, 6.0),)).tolist() == [6.0, 6.0]  # inside the zone


def test_the_lead_envelope_beyond_the_desired_gap():
    """G = 31, D = 20, v_L = 10: sqrt(100 + 44) = 12 at step 0; step 1's gap is 31 + 10 x 0.2 -
    0.2 x 12 = 30.6, so sqrt(100 + 4 x 10.6)."""
    out = _shape(np.full(2, 15.0), gap_m=31.0, lead_speed_mps=10.0, desired_gap_m=20.0)
    assert out[0] == 12.0
    assert out[1] == pytest.approx(math.sqrt(100.0 + 4.0 * (30.6 - 20.0)), abs=1e-12)


@pytest.mark.parametrize(("gap", "expected"), [(18.5, 8.5), (15.0, 8.0), (20.0, 10.0)])
def test_inside_the_desired_gap_it_runs_below_the_lead(gap, expected):
    """Short by 1.5 m: 1.5 / 1 s below the lead; short by 5 m: at most 2 m/s below; exactly at
    the desired gap: the lead's speed."""
    out = _shape([15.0], gap_m=gap, lead_speed_mps=10.0, desired_gap_m=20.0)
    assert out[0] == pytest.approx(expected, abs=1e-12)


# ---- the required deceleration (emergency switch) ---------------------------------------------

def _obs(v, gap=None, v_lead=None, t=0.0, s=0.0):
    radar = None if gap is None else RadarTrack(gap_m=gap, rel_speed_mps=v_lead - v)
    return Observation(t_s=t, s_m=s, v_mps=v, a_mps2=0.0, radar=radar, spat=(), done=False)


def _stop(decision="none", modes=(), distance=40.0):
    mode = np.zeros(N + 1, dtype=int)
    for k in modes:
        mode[k] = TL_HARD
    return StopLinePlan(signal_index=0 if decision != "none" else None, distance_m=distance, decision=decision,
                        tl_mode=mode, terminal_tl=False, red_start_s=0.0, red_end_s=30.0)


def test_a_lead_inside_d_min_uses_the_room_floor():
    ctrl = AccController(SC)
    need = ctrl.emergency_decel_mps2(_obs(15.0, gap=2.0, v_lead=13.0), _stop())
    assert need == pytest.approx(4.0 / (2.0 * MIN_ROOM_M), abs=1e-9)


def test_a_faster_lead_needs_no_deceleration():
    ctrl = AccController(SC)
    assert ctrl.emergency_decel_mps2(_obs(10.0, gap=5.0, v_lead=13.0), _stop()) == 0.0


def test_a_lead_braking_at_the_threshold_is_not_a_braking_lead():
    ctrl = AccController(SC)
    o = _obs(15.0, gap=20.0, v_lead=15.0)
    assert ctrl.emergency_decel_mps2(o, _stop(), lead_decel_mps2=LEAD_BRAKING_MPS2) == 0.0
    above = ctrl.emergency_decel_mps2(o, _stop(), lead_decel_mps2=4.0)
    assert above == pytest.approx(225.0 / (2.0 * (17.0 + 225.0 / 8.0)), abs=1e-9)


def test_the_red_line_counts_only_for_a_stop_with_hard_rows_after_now():
    ctrl = AccController(SC)
    assert ctrl.emergency_decel_mps2(_obs(15.0), _stop(DECISION_STOP, modes=(0,))) == 0.0
    assert ctrl.emergency_decel_mps2(_obs(15.0), _stop("go", modes=(1, 2))) == 0.0
    assert ctrl.emergency_decel_mps2(_obs(15.0), _stop(DECISION_STOP, modes=(N,))) == pytest.approx(
        225.0 / 80.0, abs=1e-6)


def test_an_emergency_lifts_comfort_for_exactly_the_hold():
    """A lead 2 m/s slower 3.5 m ahead at 15 m/s needs 4 / 1 = 4 m/s^2: above the comfort limit;
    comfort returns EMERGENCY_HOLD_S after the last emergency step."""
    ctrl = AccController(SC)
    assert not ctrl._comfort_applies(_obs(15.0, gap=3.5, v_lead=13.0, t=5.0), _stop())
    far = dict(gap=80.0, v_lead=15.0)
    assert not ctrl._comfort_applies(_obs(15.0, t=5.0 + EMERGENCY_HOLD_S - 0.2, **far), _stop())
    assert ctrl._comfort_applies(_obs(15.0, t=5.0 + EMERGENCY_HOLD_S, **far), _stop())


# ---- the road ahead ---------------------------------------------------------------------------

def _zoned():
    zones = (SpeedZone(start_m=300.0, end_m=400.0, limit_mps=8.0), SpeedZone(start_m=600.0, end_m=700.0,
                                                                                 limit_mps=20.0))
    return SC.replace(road=RoadConfig(length_m=1000.0, speed_limit_mps=15.0, speed_zones=zones), signals=())


def test_speed_caps_list_the_lower_limits_within_reach():
    ctrl = AccController(_zoned())
    reach = 15.0**2 / (2.0 * ACC.comfort_decel_mps2) + 15.0 * N * ACC.dt_s
    assert ctrl.speed_caps(150.0, 15.0) == ((150.0, 8.0),)
    assert ctrl.speed_caps(300.0 - reach, 15.0) == ((reach, 8.0),)  # exactly at reach: in
    assert ctrl.speed_caps(300.0 - reach - 0.5, 15.0) == ()
    assert ctrl.speed_caps(300.0, 15.0) == ()  # at the zone start: it is here, not ahead
    assert ctrl.speed_caps(350.0, 8.0) == ()  # the zone end (back to 15) is not lower
    assert ctrl.speed_caps(550.0, 15.0) == ()  # 20 m/s ahead: higher


def test_the_brake_limit_on_a_grade():
    ctrl = AccController(SC)
    veh = SC.vehicle
    flat = -veh.wheel_torque_min_nm / (veh.mass_kg * veh.wheel_radius_m) + GRAVITY_MPS2 * veh.rolling_coef
    assert ctrl._brake_limit_mps2(0.0) == pytest.approx(flat, rel=1e-12)
    g = math.atan(-0.06)
    down = flat - GRAVITY_MPS2 * veh.rolling_coef + GRAVITY_MPS2 * (math.cos(g) * veh.rolling_coef + math.sin(g))
    assert ctrl._brake_limit_mps2(g) == pytest.approx(down, rel=1e-12)
    assert ctrl._brake_limit_mps2(g) < flat - 0.5


# ---- the fallback chain's commands -------------------------------------------------------------

class FailingMpc(AccMpc):
    def solve(self, inp):
        return MpcResult(success=False, status="infeasible", message="forced", torque_nm=np.zeros(self.N),
                         v_mps=np.zeros(self.N + 1), d_tl_m=np.zeros(self.N + 1), d_f_m=np.zeros(self.N + 1),
                         solve_time_s=0.001)


def test_a_failed_solve_on_a_free_road_coasts_with_the_status_and_time():
    ctrl = AccController(SC.replace(signals=()), mpc=FailingMpc(SC.replace(signals=())))
    res = ctrl.step(_obs(10.0, s=100.0), np.full(N + 1, 10.0))
    assert (res.success, res.status, res.source, res.torque_nm, res.solve_time_s) == (
        False, "infeasible", "braking", 0.0, 0.001)
    assert res.predicted_v_mps.tolist() == [10.0] * (N + 1) and res.predicted_torque_nm.tolist() == [0.0] * N


def test_a_failed_solve_behind_a_close_lead_brakes_at_the_profile():
    """A lead standing 20 m ahead at 10 m/s: d = 20 - 3 - 1 = 16 <= 100 / 8 + 2 = 14.5? No: 16 >
    14.5 and 1.1 x 100 / 32 = 3.44 < 4: coast; 15 m ahead: d = 11: 1.1 x 100 / 22 = 5 m/s^2."""
    sc = SC.replace(signals=())
    ctrl = AccController(sc, mpc=FailingMpc(sc))
    assert ctrl.step(_obs(10.0, gap=20.0, v_lead=0.0, s=100.0), np.full(N + 1, 10.0)).torque_nm == 0.0
    res = ctrl.step(_obs(10.0, gap=15.0, v_lead=0.0, s=100.2, t=0.2), np.full(N + 1, 10.0))
    expected = float(ctrl.vehicle.torque_for_accel_nm(-5.0, 10.0, 0.0))
    assert res.source == "braking" and res.torque_nm == pytest.approx(expected, rel=1e-9)
    assert res.predicted_v_mps[:3] == pytest.approx([10.0, 9.0, 8.0], abs=1e-9)


def test_an_invalid_input_is_a_firm_stop_with_the_steepest_downhill_torque():
    sc = SC.replace(signals=())
    ctrl = AccController(sc)
    ctrl.step(_obs(10.0, s=100.0), np.full(N + 1, 10.0))
    bad = Observation(t_s=0.2, s_m=102.0, v_mps=math.nan, a_mps2=0.0, radar=None, spat=(), done=False)
    res = ctrl.step(bad, np.full(N + 1, 10.0))
    assert (res.success, res.status, res.source) == (False, "invalid_input", "braking")
    grade = ctrl.mpc.grade_range_rad[0]
    v_last = 10.0  # the last valid speed
    expected = max(float(ctrl.vehicle.torque_for_accel_nm(-ACC.brake_decel_mps2, v_last, grade)),
                   sc.vehicle.wheel_torque_min_nm)
    assert res.torque_nm == pytest.approx(min(expected, 0.0), rel=1e-9)
    assert res.predicted_v_mps[1] == pytest.approx(v_last - ACC.brake_decel_mps2 * ACC.dt_s, abs=1e-12)


def test_a_bad_reference_is_an_invalid_input():
    ctrl = AccController(SC.replace(signals=()))
    for ref in (np.full(N, 10.0), np.full(N + 1, -1.0), np.full(N + 1, math.nan), "fast"):
        res = ctrl.step(_obs(10.0, s=100.0), ref)
        assert res.status == "invalid_input" and f"{N + 1} finite speeds" in res.message


# ---- the fallback chain against the road, the signals and the lead ----------------------------

class FailAfter(AccMpc):
    """Solves ``ok`` times, then fails (no wall-clock deadline)."""

    def __init__(self, scenario, ok=0):
        super().__init__(scenario, enforce_deadline=False)
        self.ok, self.calls = ok, 0

    def solve(self, inp):
        self.calls += 1
        if self.calls > self.ok:
            return MpcResult(success=False, status="infeasible", message="forced", solve_time_s=0.0)
        return super().solve(inp)


def _road(length=300.0, signals=(), **road):
    return SC.replace(road=RoadConfig(length_m=length, speed_limit_mps=15.0, **road), signals=signals)


def _spat(i, pos, phase, ttc=20.0, t=0.0):
    from ecoacc.models.observation import SpatMessage

    return SpatMessage(signal_index=i, position_m=pos, phase=phase, time_to_change_s=ttc, timestamp_s=t)


def _at(t, s, v, *, spat=(), gap=None, v_lead=None):
    radar = None if gap is None else RadarTrack(gap_m=gap, rel_speed_mps=v_lead - v)
    return Observation(t_s=t, s_m=s, v_mps=v, a_mps2=0.0, radar=radar, spat=tuple(spat), done=False)


def _sig(p):
    from ecoacc.config.scenario import SignalConfig

    return SignalConfig(position_m=p, cycle_s=60.0, red_s=30.0, yellow_s=3.0)


def test_a_failed_solve_at_a_red_brakes_for_the_line_less_half_the_stop_margin():
    """Red 15 m ahead at 10 m/s: the braking profile's line is 15 - 0.5 = 14.5 m away, less the
    half step 1 m: 1.1 x 100 / 27 = 4.07 m/s^2."""
    from ecoacc.models.signals import Phase

    sc = _road(signals=(_sig(115.0),))
    ctrl = AccController(sc, mpc=FailAfter(sc))
    res = ctrl.step(_at(0.0, 100.0, 10.0, spat=[_spat(0, 115.0, Phase.RED)]), np.full(N + 1, 10.0))
    assert (res.decision, res.source) == ("stop", "braking") and ACC.stop_margin_m == 1.0
    expected = float(ctrl.vehicle.torque_for_accel_nm(-1.1 * 100.0 / 27.0, 10.0, 0.0))
    assert res.torque_nm == pytest.approx(expected, rel=1e-9)


def _close_signals():
    """A green 10 m ahead, a red 25 m ahead: the stop binds the second line."""
    from ecoacc.models.signals import Phase

    sc = _road(signals=(_sig(110.0), _sig(125.0)))
    spat = [_spat(0, 110.0, Phase.GREEN, 30.0), _spat(1, 125.0, Phase.RED, 30.0)]
    return sc, spat


def test_the_braking_fallback_stops_for_the_line_the_stop_binds_not_the_nearest():
    """At 10 m/s the second line (24.5 - 1 = 23.5 m > 14.5 m, 110 / 47 < 4) needs no braking
    yet; the nearest (8.5 m) would need 6.5 m/s^2."""
    sc, spat = _close_signals()
    ctrl = AccController(sc, mpc=FailAfter(sc))
    res = ctrl.step(_at(0.0, 100.0, 10.0, spat=spat), np.full(N + 1, 10.0))
    assert (res.decision, res.source, res.torque_nm) == ("stop", "braking", 0.0)


def test_the_shifted_plan_is_matched_on_the_binding_signal():
    """A plan made for the red behind the green is used after a failure one step later."""
    sc, spat = _close_signals()
    ctrl = AccController(sc, mpc=FailAfter(sc, ok=1), realtime=False)
    first = ctrl.step(_at(0.0, 100.0, 10.0, spat=spat), np.full(N + 1, 10.0))
    v0, v1 = first.predicted_v_mps[:2]
    s1 = 100.0 + 0.5 * DT * (v0 + v1)
    res = ctrl.step(_at(DT, s1, float(v1), spat=spat), np.full(N + 1, 10.0))
    assert first.source == "mpc" and res.source == "shifted"
    assert res.torque_nm == pytest.approx(first.predicted_torque_nm[1], abs=1e-9)


def test_the_shifted_plan_is_refused_when_the_lead_gap_is_not_the_predicted_one():
    sc = _road()
    for gap_error, source in ((0.0, "shifted"), (-2.5, "braking")):
        ctrl = AccController(sc, mpc=FailAfter(sc, ok=1), realtime=False)
        first = ctrl.step(_at(0.0, 100.0, 10.0, gap=30.0, v_lead=10.0), np.full(N + 1, 10.0))
        v0, v1 = first.predicted_v_mps[:2]
        s1 = 100.0 + 0.5 * DT * (v0 + v1)
        gap1 = 30.0 + 10.0 * DT - (s1 - 100.0) + gap_error
        res = ctrl.step(_at(DT, s1, float(v1), gap=gap1, v_lead=10.0), np.full(N + 1, 10.0))
        assert res.source == source, gap_error


def test_standing_still_the_fallback_predicts_standing_still():
    sc = _road()
    ctrl = AccController(sc, mpc=FailAfter(sc))
    ctrl.step(_at(0.0, 100.0, 10.0), np.full(N + 1, 10.0))
    res = ctrl.step(_at(0.2, 102.0, 0.0), np.full(N + 1, 10.0))
    assert res.torque_nm == 0.0 and np.all(res.predicted_v_mps == 0.0)


def test_a_negative_speed_is_replaced_by_the_last_valid_one():
    sc = _road()
    ctrl = AccController(sc, mpc=FailAfter(sc))
    ctrl.step(_at(0.0, 100.0, 10.0), np.full(N + 1, 10.0))
    res = ctrl.step(_at(0.2, 102.0, -1.0), np.full(N + 1, 10.0))
    assert res.status == "invalid_input"
    assert res.predicted_v_mps[:2] == pytest.approx([10.0, 10.0 - ACC.brake_decel_mps2 * DT], abs=1e-12)


def test_a_failed_solve_on_a_grade_brakes_with_the_grade_there():
    from ecoacc.config.scenario import GradeProfile

    sc = _road(grade=GradeProfile(positions_m=(0.0, 300.0), grade_percent=(-6.0, -6.0)))
    ctrl = AccController(sc, mpc=FailAfter(sc))
    res = ctrl.step(_at(0.0, 100.0, 10.0, gap=15.0, v_lead=0.0), np.full(N + 1, 10.0))
    assert res.status == "infeasible" and res.source == "braking"
    g = sc.road.grade_rad_at(100.0)
    assert g == pytest.approx(math.atan(-0.06), abs=1e-12)
    assert res.torque_nm == pytest.approx(float(ctrl.vehicle.torque_for_accel_nm(-5.0, 10.0, g)), rel=1e-9)


def test_the_braking_fallback_counts_on_the_lead_moving_on():
    """A lead at 10 m/s 15 m ahead: its stopping point 15 - 3 + 100 / 12 - 1 = 19.3 m away at
    10 m/s needs 2.8 m/s^2 < 4 from beyond 14.5 m: coast (a standing lead would need 5)."""
    sc = _road()
    ctrl = AccController(sc, mpc=FailAfter(sc))
    assert ctrl.step(_at(0.0, 100.0, 10.0, gap=15.0, v_lead=10.0), np.full(N + 1, 10.0)).torque_nm == 0.0


def test_above_the_limit_here_the_fallback_brakes_the_excess_off_in_a_second():
    sc = _road()
    ctrl = AccController(sc, mpc=FailAfter(sc))
    res = ctrl.step(_at(0.0, 100.0, 17.0), np.full(N + 1, 15.0))
    assert res.torque_nm == pytest.approx(float(ctrl.vehicle.torque_for_accel_nm(-2.0, 17.0, 0.0)), rel=1e-9)


def test_the_limit_here_is_the_zones_also_in_the_first_metre():
    sc = _road(speed_zones=(SpeedZone(start_m=0.0, end_m=0.8, limit_mps=5.0),))
    ctrl = AccController(sc, mpc=FailAfter(sc))
    res = ctrl.step(_at(0.0, 0.2, 10.0), np.full(N + 1, 5.0))
    assert res.torque_nm == pytest.approx(float(ctrl.vehicle.torque_for_accel_nm(-5.0, 10.0, 0.0)), rel=1e-9)


def test_blind_on_a_hilly_road_the_firm_stop_takes_the_steepest_downhill_torque():
    """Invalid input: the position is unknown, so the brake torque is the one 4 m/s^2 takes on
    the steepest descent of the road (-6 %), not on its steepest climb (+2 %)."""
    from ecoacc.config.scenario import GradeProfile

    sc = _road(grade=GradeProfile(positions_m=(0.0, 100.0, 200.0), grade_percent=(2.0, -6.0, 0.0)))
    ctrl = AccController(sc)
    lo, hi = ctrl.mpc.grade_range_rad
    assert lo == pytest.approx(math.atan(-0.06), abs=1e-9) and hi == pytest.approx(math.atan(0.02), abs=1e-9)
    res = ctrl.step(_at(0.0, math.nan, 10.0), np.full(N + 1, 10.0))
    assert res.status == "invalid_input"
    expected = float(ctrl.vehicle.torque_for_accel_nm(-ACC.brake_decel_mps2, 10.0, lo))
    assert res.torque_nm == pytest.approx(expected, rel=1e-9)


def test_each_fallback_status_is_logged_with_what_happened(caplog):
    import logging

    sc = _road()
    ctrl = AccController(sc, mpc=FailAfter(sc))
    with caplog.at_level(logging.WARNING, logger="ecoacc.control.controller"):
        ctrl.step(_at(0.0, 100.0, 10.0), np.full(N + 1, 10.0))  # infeasible
        ctrl.step(_at(0.2, 102.0, 10.0), np.full(N, 10.0))  # invalid reference: another status
        ctrl.step(_at(0.4, 104.0, 10.0), np.full(N + 1, 10.0))  # infeasible again, within 5 s: not logged
    lines = [r.getMessage() for r in caplog.records]
    assert lines[0] == "ACC fallback at t=0.0 s: infeasible (forced) -> braking"
    assert lines[1].startswith("ACC fallback at t=0.2 s: invalid_input (v_ref_mps must be") and len(lines) == 2


def test_blind_and_standing_the_firm_stop_predicts_standing():
    """Position unknown, speed 0 (valid): the speed of the firm stop is 0, not the last one."""
    sc = _road()
    ctrl = AccController(sc)
    ctrl.step(_at(0.0, 100.0, 10.0), np.full(N + 1, 10.0))
    res = ctrl.step(_at(0.2, math.nan, 0.0), np.full(N + 1, 10.0))
    assert res.status == "invalid_input" and np.all(res.predicted_v_mps == 0.0)


def test_a_solved_step_reports_what_the_mpc_did():
    from ecoacc.models.signals import Phase

    sc = _road(signals=(_sig(160.0),))
    ctrl = AccController(sc, realtime=False)
    res = ctrl.step(_at(0.0, 100.0, 10.0, spat=[_spat(0, 160.0, Phase.RED)]), np.full(N + 1, 10.0))
    assert (res.success, res.status, res.source, res.decision, res.emergency) == (True, "solved", "mpc", "stop",
                                                                                  False)
    assert res.message == f"{sc.acc.qp_solver.upper()}: solved"
    assert len(res.predicted_v_mps) == N + 1 and len(res.predicted_torque_nm) == N
    assert res.torque_nm == pytest.approx(res.predicted_torque_nm[0], abs=1e-6)
    # a lead 2 m/s slower 3.5 m ahead: an emergency (4 m/s^2 needed), comfort off
    emerg = AccController(_road(), realtime=False).step(_at(0.0, 100.0, 15.0, gap=3.5, v_lead=13.0),
                                                         np.full(N + 1, 15.0))
    assert emerg.success and emerg.emergency is True


def test_the_mpc_inputs_the_controller_builds():
    """Stop 26 m ahead at 10 m/s (1.9 m/s^2: comfort): the reference starts at
    sqrt(2 x 2 x (26 - stop margin 1)) = 10 m/s; no lead: gap state 0 and no lead speeds; the
    stop's terminal set and the comfort rows on."""
    stop = StopLinePlan(signal_index=0, distance_m=26.0, decision=DECISION_STOP,
                        tl_mode=np.full(N + 1, TL_HARD), terminal_tl=True, red_start_s=0.0, red_end_s=30.0)
    sc = _road(signals=(_sig(126.0),))
    ctrl = AccController(sc, realtime=False)
    inp = ctrl._inputs(_at(0.0, 100.0, 10.0), np.full(N + 1, 15.0), stop)
    assert inp.v_ref_mps[0] == 10.0 and inp.x0.tolist() == [26.0, 0.0, 10.0]
    assert inp.v_ref_mps[1] == 10.0 and inp.v_ref_mps[2] < 10.0
    assert inp.lead_speed_mps is None and inp.terminal_tl is True and inp.comfort is True
    assert inp.v_max_mps == 15.0 and inp.s0_m == 100.0


def test_the_mpc_inputs_open_a_short_gap_at_the_configured_rate():
    """A lead at 10 m/s 12 m ahead, desired 3 + 1 + 1 x 10 = 14 m: short by 2 m, the reference
    runs min(gap_open_speed, 2 / gap_open_time) below the lead."""
    ctrl = AccController(_road(), realtime=False)
    inp = ctrl._inputs(_at(0.0, 100.0, 10.0, gap=12.0, v_lead=10.0), np.full(N + 1, 15.0), _stop())
    desired = ACC.d_min_m + ACC.stop_margin_m + ACC.time_gap_s * 10.0
    expected = 10.0 - min(ACC.gap_open_speed_mps, (desired - 12.0) / ACC.gap_open_time_s)
    assert desired == 14.0 and inp.v_ref_mps[0] == pytest.approx(expected, abs=1e-12)
    assert inp.x0.tolist() == [40.0, 12.0, 10.0] and inp.lead_speed_mps.tolist() == [10.0] * (N + 1)


def test_by_default_the_shaped_reference_closes_no_gap_below_the_lead():
    out = shape_reference(np.array([15.0]), dt_s=DT, comfort_decel_mps2=2.0, accel_mps2=2.0,
                          stop_distance_m=None, stop_until_s=0.0, gap_m=12.0, lead_speed_mps=10.0,
                          desired_gap_m=14.0)
    assert out[0] == 10.0  # open_speed_mps 0 by default: at the lead's speed


# ---- the lead's deceleration from the radar track (window 0.6 s, new lead beyond 2 m) ----------

def _feed_lead(ctrl, times, ego_v, lead_v, gap):
    """Fixes at ``times`` of a lead with speed ``lead_v(t)`` and gap ``gap(t)``; the ego at
    ``ego_v`` (the controller's last speed set as the loop would); the estimates returned."""
    out = []
    for t in times:
        out.append(ctrl._track_lead(_obs(ego_v, gap=gap(t), v_lead=lead_v(t), t=t)))
        ctrl._v_last_mps = ego_v
    return out


def _braking_lead(a, v0=15.0, ego=15.0, g0=30.0):
    """A lead braking at ``a`` from ``v0`` behind which the ego holds ``ego``: the trapezoid
    travel of both is exact for linear speeds."""
    return (lambda t: v0 - a * t), (lambda t: g0 + (v0 - ego) * t - 0.5 * a * t * t)


def test_the_estimate_needs_half_the_window_of_history_two_fixes_suffice():
    vl, gap = _braking_lead(5.0)
    assert _feed_lead(AccController(SC), [0.0, 0.15], 15.0, vl, gap) == [0.0, 0.0]  # 0.15 s < 0.3 s
    est = _feed_lead(AccController(SC), [0.0, 0.3], 15.0, vl, gap)  # exactly half the window
    assert est[0] == 0.0 and est[1] == pytest.approx(5.0, abs=1e-9)


def test_fixes_further_apart_than_the_window_give_no_estimate():
    vl, gap = _braking_lead(1.0)
    assert _feed_lead(AccController(SC), [0.0, 0.8], 15.0, vl, gap) == [0.0, 0.0]


def test_the_estimate_is_over_the_last_window_only():
    """2 m/s^2 until t = 1 s, then 6 m/s^2; at t = 1.4 s the window [0.8, 1.4] saw
    2 x 0.2 + 6 x 0.4 = 2.8 m/s of speed lost: 2.8 / 0.6."""
    def vl(t):
        return 15.0 - 2.0 * min(t, 1.0) - 6.0 * max(t - 1.0, 0.0)

    def gap(t):  # the ego at 15 m/s: the gap loses the lead's lost travel
        lost = 1.0 * min(t, 1.0) ** 2 + (2.0 * 1.0 * max(t - 1.0, 0.0) + 3.0 * max(t - 1.0, 0.0) ** 2)
        return 30.0 - lost

    est = _feed_lead(AccController(SC), [0.2 * k for k in range(8)], 15.0, vl, gap)
    assert est[-1] == pytest.approx(2.8 / 0.6, abs=1e-6)


def test_a_lead_closing_fast_is_the_same_lead():
    """Ego 25 m/s behind a lead braking at 5 m/s^2 from 12 m/s: the gap closes 2.7 m in the
    first step, as both trapezoids predict: one lead, estimate 5."""
    vl, gap = _braking_lead(5.0, v0=12.0, ego=25.0, g0=40.0)
    est = _feed_lead(AccController(SC), [0.0, 0.2, 0.4, 0.6], 25.0, vl, gap)
    assert est[-1] == pytest.approx(5.0, abs=1e-9)


@pytest.mark.parametrize(("jump", "same"), [(2.0, True), (2.25, False), (-2.25, False)])
def test_a_gap_jump_beyond_2_m_is_a_new_lead(jump, same):
    vl, gap = _braking_lead(5.0)
    ctrl = AccController(SC)
    _feed_lead(ctrl, [0.0, 0.2, 0.4], 15.0, vl, gap)
    est = _feed_lead(ctrl, [0.6], 15.0, vl, lambda t: gap(t) + jump)[0]
    assert (est > 0.0) is same


def test_a_repeated_radar_time_restarts_the_estimate():
    vl, gap = _braking_lead(5.0)
    ctrl = AccController(SC)
    assert _feed_lead(ctrl, [0.0, 0.2, 0.4], 15.0, vl, gap)[-1] == pytest.approx(5.0, abs=1e-9)
    assert _feed_lead(ctrl, [0.4], 15.0, vl, gap) == [0.0]


def test_an_accelerating_lead_has_no_deceleration():
    vl, gap = _braking_lead(-2.0)
    assert _feed_lead(AccController(SC), [0.0, 0.2, 0.4], 15.0, vl, gap)[-1] == 0.0


def test_a_braking_lead_far_ahead_is_an_emergency_through_its_estimate_alone():
    """Ego 20 m/s; lead from 20 m/s braking at 5 m/s^2 for 0.6 s, 29.1 m ahead at 17 m/s: the
    constant-speed rule needs 9 / 52.2 = 0.17 m/s^2, the braking-lead rule
    400 / (2 (26.1 + 28.9)) = 3.64 m/s^2, above the comfort limit: comfort off."""
    from ecoacc.models.comfort import decel_limit_mps2

    vl, gap = _braking_lead(5.0, v0=20.0, ego=20.0)
    ctrl = AccController(SC)
    _feed_lead(ctrl, [0.0, 0.2, 0.4], 20.0, vl, gap)
    limit = ACC.comfort_fraction * float(decel_limit_mps2(20.0))
    assert 0.2 < limit < 3.6
    assert not ctrl._comfort_applies(_obs(20.0, gap=gap(0.6), v_lead=vl(0.6), t=0.6), _stop())


def test_the_constant_speed_lead_rule_is_quadratic_in_the_closing_speed():
    ctrl = AccController(SC)
    assert ctrl.emergency_decel_mps2(_obs(16.0, gap=7.5, v_lead=13.0), _stop()) == pytest.approx(9.0 / 9.0, abs=1e-12)


def test_a_hard_row_at_the_first_predicted_step_counts():
    ctrl = AccController(SC)
    assert ctrl.emergency_decel_mps2(_obs(15.0), _stop(DECISION_STOP, modes=(1,))) == pytest.approx(225.0 / 80.0,
                                                                                                     abs=1e-6)


def test_the_gap_opens_at_short_over_open_time():
    out = _shape([15.0], gap_m=18.5, lead_speed_mps=10.0, desired_gap_m=20.0, open_time_s=2.0)
    assert out[0] == pytest.approx(10.0 - 0.75, abs=1e-12)


def test_an_integer_reference_is_shaped_in_floats():
    out = shape_reference([15, 15, 15], dt_s=DT, comfort_decel_mps2=2.0, accel_mps2=2.0, stop_distance_m=9.0,
                          stop_until_s=math.inf, gap_m=None, lead_speed_mps=0.0, desired_gap_m=0.0)
    assert out[2] == pytest.approx(math.sqrt(4.0 * (9.0 - 1.2)), abs=1e-12)


def test_an_invalid_input_took_no_solve_time():
    res = AccController(SC.replace(signals=())).step(_at(0.0, math.nan, 10.0), np.full(N + 1, 10.0))
    assert res.status == "invalid_input" and res.solve_time_s == 0.0


def test_the_mpc_reference_slows_for_a_lower_limit_ahead():
    """An 8 m/s zone 30 m ahead at 15 m/s: the reference starts at sqrt(64 + 4 x 30)."""
    sc = _road(speed_zones=(SpeedZone(start_m=130.0, end_m=200.0, limit_mps=8.0),))
    inp = AccController(sc, realtime=False)._inputs(_at(0.0, 100.0, 15.0), np.full(N + 1, 15.0), _stop())
    assert inp.v_ref_mps[0] == pytest.approx(math.sqrt(64.0 + 4.0 * 30.0), abs=1e-12)


def test_a_shifted_plan_that_would_cross_while_the_red_runs_late_is_refused():
    """Pinned campaign fix, in the controller: standing 1 m before the line, a red ending in
    0.2 s; the MPC plans to go once the green (plus its margin) comes, then fails at every later
    step while the red runs on (an actuated extension). The stored plan is followed while it
    stays behind the line; the step it would cross in, the braking profile takes over."""
    from ecoacc.models.signals import Phase

    sc = _road(signals=(_sig(110.0),))
    ctrl = AccController(sc, mpc=FailAfter(sc, ok=1), realtime=False)
    first = ctrl.step(_at(0.0, 109.0, 0.0, spat=[_spat(0, 110.0, Phase.RED, 0.2)]), np.full(N + 1, 10.0))
    assert first.source == "mpc" and first.decision == "stop"
    v = first.predicted_v_mps
    d_tl = 1.0 - np.concatenate([[0.0], np.cumsum(0.5 * DT * (v[:-1] + v[1:]))])
    cross = int(np.flatnonzero(d_tl < 0.0)[0])  # the plan's first step past the line
    assert 2 <= cross < N
    sources = []
    for k in range(1, cross):
        t = DT * k
        res = ctrl.step(_at(t, 110.0 - d_tl[k], max(float(v[k]), 0.0), spat=[_spat(0, 110.0, Phase.RED, 30.0, t)]),
                        np.full(N + 1, 10.0))
        sources.append(res.source)
    assert sources[:-1] == ["shifted"] * (cross - 2) and sources[-1] == "braking"


class RaisingMpc(AccMpc):
    def solve(self, inp):
        raise RuntimeError("boom")


def test_an_exception_in_the_solve_is_a_blind_firm_stop_with_the_error():
    sc = _road()
    ctrl = AccController(sc, mpc=RaisingMpc(sc))
    res = ctrl.step(_at(0.0, 100.0, 10.0), np.full(N + 1, 10.0))
    assert (res.success, res.status, res.source, res.message, res.solve_time_s) == (
        False, "error", "braking", "RuntimeError: boom", 0.0)
    expected = float(ctrl.vehicle.torque_for_accel_nm(-ACC.brake_decel_mps2, 10.0, 0.0))
    assert res.torque_nm == pytest.approx(expected, rel=1e-9)


def test_when_the_fallback_itself_fails_half_the_brake_torque_is_commanded(monkeypatch):
    sc = _road()
    ctrl = AccController(sc, mpc=RaisingMpc(sc))

    def broken(*args, **kwargs):
        raise ValueError("fallback down")

    monkeypatch.setattr(ctrl, "_fallback", broken)
    res = ctrl.step(_at(0.0, 100.0, 10.0), np.full(N + 1, 10.0))
    assert (res.success, res.status, res.source, res.solve_time_s) == (False, "error", "braking", 0.0)
    assert res.torque_nm == 0.5 * sc.vehicle.wheel_torque_min_nm
    assert "boom" in res.message and "fallback down" in res.message


def test_the_estimate_window_is_measured_from_the_first_fix_not_from_time_zero():
    vl, gap = _braking_lead(5.0)
    t0 = 10.0
    est = _feed_lead(AccController(SC), [t0, t0 + 0.15, t0 + 0.3], 15.0, lambda t: vl(t - t0), lambda t: gap(t - t0))
    assert est[:2] == [0.0, 0.0] and est[2] == pytest.approx(5.0, abs=1e-6)


def test_the_fallback_brakes_with_the_grade_also_in_the_first_metre():
    """Grade 0 % at 0 m rising to 10 % at 2 m: at 0.5 m it is 2.5 %."""
    from ecoacc.config.scenario import GradeProfile

    sc = _road(grade=GradeProfile(positions_m=(0.0, 2.0), grade_percent=(0.0, 10.0)))
    ctrl = AccController(sc, mpc=FailAfter(sc))
    res = ctrl.step(_at(0.0, 0.5, 10.0, gap=15.0, v_lead=0.0), np.full(N + 1, 10.0))
    g = sc.road.grade_rad_at(0.5)
    assert g == pytest.approx(math.atan(0.025), abs=1e-12)
    assert res.torque_nm == pytest.approx(float(ctrl.vehicle.torque_for_accel_nm(-5.0, 10.0, g)), rel=1e-9)


def test_the_gap_opening_settings_reach_the_reference():
    import dataclasses

    sc = _road()
    sc = sc.replace(acc=dataclasses.replace(sc.acc, gap_open_speed_mps=3.0, gap_open_time_s=4.0))
    inp = AccController(sc, realtime=False)._inputs(_at(0.0, 100.0, 10.0, gap=12.0, v_lead=10.0),
                                                    np.full(N + 1, 15.0), _stop())
    assert inp.v_ref_mps[0] == pytest.approx(10.0 - min(3.0, 2.0 / 4.0), abs=1e-12)


# ---- edges found by mutation testing --------------------------------------------------------------

def test_the_mpc_enforces_its_deadline_only_in_a_realtime_controller():
    assert AccController(_road(), realtime=True).mpc.enforce_deadline is True
    assert AccController(_road(), realtime=False).mpc.enforce_deadline is False


def test_the_first_solve_starts_from_a_zero_torque():
    inp = AccController(_road(), realtime=False)._inputs(_at(0.0, 100.0, 10.0), np.full(N + 1, 10.0), _stop())
    assert inp.torque_prev_nm == 0.0


def test_a_first_step_without_a_speed_brakes_as_from_standstill():
    """Blind from the first step (speed NaN): the firm stop's torque is the one at 0 m/s."""
    sc = _road()
    ctrl = AccController(sc, realtime=False)
    obs = Observation(t_s=0.0, s_m=100.0, v_mps=math.nan, a_mps2=0.0, radar=None, spat=(), done=False)
    res = ctrl.step(obs, np.full(N + 1, 10.0))
    assert res.source == "braking" and res.success is False
    assert res.torque_nm == pytest.approx(float(ctrl.vehicle.torque_for_accel_nm(-ACC.brake_decel_mps2, 0.0, 0.0)),
                                          rel=1e-9)


def test_a_reference_that_is_not_numbers_is_invalid_and_named():
    ctrl = AccController(_road(), realtime=False)
    res = ctrl.step(_at(0.0, 100.0, 10.0), ["fast"] * (N + 1))
    assert res.status == "invalid_input" and res.source == "braking"
    assert res.message == f"v_ref_mps must be {N + 1} finite speeds >= 0 (got shape ({N + 1},))"
    res = ctrl.step(_at(0.2, 102.0, 10.0), np.full(5, 10.0))
    assert res.message == f"v_ref_mps must be {N + 1} finite speeds >= 0 (got shape (5,))"


def test_a_required_deceleration_of_exactly_the_comfort_limit_keeps_comfort():
    """20 m/s toward a red line: the comfort limit there is 0.9 x 3.5 = 3.15 m/s^2, and
    400 / (2 x 63.492063492063494) is 3.15 to the last bit."""
    ctrl = AccController(SC, realtime=False)
    limit = ACC.comfort_fraction * 3.5
    d = 63.492063492063494
    assert 400.0 / (2.0 * d) == limit
    assert ctrl._comfort_applies(_obs(20.0, t=10.0), _stop("stop", modes=(5,), distance=d)) is True
    ctrl = AccController(SC, realtime=False)
    assert ctrl._comfort_applies(_obs(20.0, t=10.0), _stop("stop", modes=(5,), distance=d - 0.01)) is False
