"""Comfort vs emergency in the ACC: the required-deceleration rule and the MPC's comfort rows.

Facts checked: the three required decelerations of ``AccController.emergency_decel_mps2``
against their closed forms; with the comfort rows the MPC's first step keeps the ISO 15622
jerk and deceleration limits (x ``comfort_fraction``) where only hard braking would reach the
time gap; in an emergency (comfort off) the same problem brakes harder.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.control.controller import AccController
from ecoacc.control.mpc import RED_LINE_MARGIN_M, TL_HARD, AccMpc, MpcInputs
from ecoacc.control.signal_logic import DECISION_STOP, StopLinePlan
from ecoacc.models.comfort import decel_limit_mps2, jerk_limit_mps3
from ecoacc.models.observation import Observation, RadarTrack

SC = load_scenario("arcadia")
ACC = SC.acc
N = ACC.horizon_steps
TOL = 1e-9  # closed forms, exact arithmetic
A_TOL_MPS2 = 0.05  # [m/s^2] OSQP tolerance on a planned acceleration


def _obs(v: float, gap: float | None = None, v_lead: float | None = None, t: float = 0.0) -> Observation:
    radar = None if gap is None else RadarTrack(gap_m=gap, rel_speed_mps=v_lead - v)
    return Observation(t_s=t, s_m=0.0, v_mps=v, a_mps2=0.0, radar=radar, spat=(), done=False)


def _no_stop() -> StopLinePlan:
    return StopLinePlan(signal_index=None, distance_m=0.0, decision="none", tl_mode=np.zeros(N + 1, dtype=int),
                        terminal_tl=False, red_start_s=float("inf"), red_end_s=0.0)


def test_required_deceleration_behind_a_lead_at_constant_speed():
    ctrl = AccController(SC)
    need = ctrl.emergency_decel_mps2(_obs(15.0, gap=7.0, v_lead=13.0), _no_stop())
    assert need == pytest.approx(2.0**2 / (2.0 * (7.0 - ACC.d_min_m)), abs=TOL)  # 0.5 m/s^2


def test_required_deceleration_behind_a_braking_lead():
    ctrl = AccController(SC)
    need = ctrl.emergency_decel_mps2(_obs(15.0, gap=20.0, v_lead=13.0), _no_stop(), lead_decel_mps2=4.0)
    room = 20.0 - ACC.d_min_m
    assert need == pytest.approx(15.0**2 / (2.0 * (room + 13.0**2 / (2.0 * 4.0))), abs=TOL)


def test_required_deceleration_at_a_red_line():
    ctrl = AccController(SC)
    mode = np.full(N + 1, TL_HARD)
    stop = StopLinePlan(signal_index=0, distance_m=40.0, decision=DECISION_STOP, tl_mode=mode, terminal_tl=True,
                        red_start_s=0.0, red_end_s=30.0)
    assert ctrl.emergency_decel_mps2(_obs(15.0), stop) == pytest.approx(15.0**2 / (2.0 * 40.0), abs=1e-6)


def test_lead_deceleration_is_estimated_from_the_radar_track():
    """A lead slowing 1 m/s every 0.2 s is decelerating at 5 m/s^2 (after 0.6 s of track)."""
    ctrl = AccController(SC)
    est = []
    for k in range(5):
        t, vl = 0.2 * k, 15.0 - 1.0 * k
        gap = 30.0 - 0.1 * k * k  # ego at 15 m/s: the gap closes by 0.2 (k - 0.5) m in step k
        est.append(ctrl._track_lead(_obs(15.0, gap=gap, v_lead=vl, t=t)))
        ctrl._v_last_mps = 15.0
    assert est[:2] == [0.0, 0.0]  # less than half the window of history
    assert est[-1] == pytest.approx(5.0, abs=1e-9)


def _cut_in_inputs(comfort: bool) -> MpcInputs:
    # 7 m behind a lead 2 m/s slower at 15 m/s, coasting: far inside the time gap, outside C_f
    v, vl = 15.0, 13.0
    return MpcInputs(x0=np.array([0.0, 7.0, v]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, vl),
                     v_max_mps=15.0, lead_speed_mps=np.full(N + 1, vl), tl_mode=np.zeros(N + 1, dtype=int),
                     comfort=comfort)


def _first_accel(mpc: AccMpc, res) -> float:
    return (res.v_mps[1] - res.v_mps[0]) / mpc.ts


def test_comfort_rows_bound_the_first_step_and_an_emergency_lifts_them():
    sc = SC.replace(acc=dataclasses.replace(ACC, max_solve_ms=10_000.0))
    mpc = AccMpc(sc, enforce_deadline=False)
    res = mpc.solve(_cut_in_inputs(True))
    assert res.success, res.status
    a0 = _first_accel(mpc, res)
    jerk_step = ACC.comfort_fraction * float(jerk_limit_mps3(15.0)) * mpc.ts  # from a = 0 (coasting torque 0)
    assert a0 >= -max(jerk_step, 0.0) - mpc.roll_mps2 - mpc.kd_per_m * 15.0**2 - A_TOL_MPS2
    assert np.min(np.diff(res.v_mps) / mpc.ts) >= -ACC.comfort_fraction * float(decel_limit_mps2(0.0)) - A_TOL_MPS2
    mpc.reset()
    hard = mpc.solve(_cut_in_inputs(False))
    assert hard.success, hard.status
    assert _first_accel(mpc, hard) < a0 - 1.0  # without the comfort rows the robust-set slack brakes harder


def _reference_drop_inputs(comfort: bool) -> MpcInputs:
    # a free road at 20 m/s, coasting, whose reference drops to 16 m/s at once (the controller's
    # emergency flag set, e.g. from a noisy lead-deceleration estimate, with nothing to brake for)
    return MpcInputs(x0=np.array([0.0, 0.0, 20.0]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, 16.0),
                     v_max_mps=22.0, lead_speed_mps=None, tl_mode=np.zeros(N + 1, dtype=int), comfort=comfort)


def test_an_emergency_without_a_safety_need_brakes_less_for_the_reference_than_with_the_rows_dropped():
    """In an emergency the comfort rows stay, at ``acc.w_comfort_emergency`` (10, a tenth of the
    safety slack's weight): a reference drop alone (no lead, no red) is tracked within the 1 s
    jerk limit (x comfort_fraction) from coasting without the emergency; with it, the first
    step brakes at least 1 m/s^2 less than with the rows dropped (weight 0: measured -1.7
    against -3.2 m/s^2), which brakes well beyond the limit. The cut-in above shows that a
    safety need still overrides the rows (-7.0 m/s^2 at either weight)."""
    first = {}
    for w in (ACC.w_comfort_emergency, 0.0):
        sc = SC.replace(acc=dataclasses.replace(ACC, max_solve_ms=10_000.0, w_comfort_emergency=w))
        mpc = AccMpc(sc, enforce_deadline=False)
        calm = mpc.solve(_reference_drop_inputs(True))
        mpc.reset()
        res = mpc.solve(_reference_drop_inputs(False))
        assert calm.success and res.success, (calm.status, res.status)
        first[w] = _first_accel(mpc, res)
        floor = -ACC.comfort_fraction * float(jerk_limit_mps3(20.0)) * mpc.ts - mpc.roll_mps2 - mpc.kd_per_m * 400.0
        assert _first_accel(mpc, calm) >= floor - A_TOL_MPS2
    assert first[0.0] < floor - 1.0
    assert first[ACC.w_comfort_emergency] >= first[0.0] + 1.0, first


def test_an_emergency_stop_for_a_red_still_brakes_at_about_the_brake_limit_and_holds_the_line():
    """A hard red 18 m ahead at 15 m/s needs 6.4 m/s^2, far beyond comfort. At the default
    emergency weight the comfort rows stay, so the first step gives up a little braking to the
    jerk row (measured: 4,434 of 4,500 N m), but no more than 5 % of the brake limit, every
    torque stays within it and the red line's hard row holds (the bumper stops at least the
    red-line margin short)."""
    sc = SC.replace(acc=dataclasses.replace(ACC, max_solve_ms=10_000.0))
    mpc = AccMpc(sc, enforce_deadline=False)
    t_min = sc.vehicle.wheel_torque_min_nm
    inp = MpcInputs(x0=np.array([18.0, 0.0, 15.0]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, 15.0),
                    v_max_mps=15.0, lead_speed_mps=None, tl_mode=np.r_[0, np.full(N, TL_HARD)], terminal_tl=True,
                    comfort=False)
    res = mpc.solve(inp)
    assert res.success, res.status
    assert res.torque_nm[0] <= 0.95 * t_min
    assert np.all(res.torque_nm >= t_min - 1.0)
    assert np.min(res.d_tl_m) >= RED_LINE_MARGIN_M - 1e-3
    assert res.comfort_decel_slack_mps2.max() > 0.5  # the rows are there and exceeded
