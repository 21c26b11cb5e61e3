"""Every row of the ACC's QP checked on its solution (``ecoacc.control.mpc``), written from the
model of the module docstring, not from the QP's matrices:

- the initial state is the measurement; the dynamics hold with the drag linearised about the
  first solve's speeds ``vbar = v0`` (exact value at ``vbar``, tangent slope):
  ``v_k+1 = v_k + t_s (T_k / (m R) - g (cos C_r + sin theta) - k_d/m (vbar^2 + 2 vbar (v_k - vbar)))``,
  ``d_TL,k+1 = d_TL,k - t_s (v_k + v_k+1) / 2``, ``d_f,k+1 = d_f,k + t_s (vL_k + vL_k+1) / 2 - t_s (v_k + v_k+1) / 2``;
- the speed, torque, ``d_min``, hard-red and terminal-set bounds hold, and in a case built to
  make each one bind, it binds (so a dropped or loosened row shows).

Each check runs on both QP backends: OSQP at eps 1e-7 with polishing, and DAQP (exact, on the
condensed QP with the slacks as soft rows): rows hold to ``ROW_TOL`` (1e-4 in the row's unit, far
below anything the plant notices, far above the solvers' 1e-7).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ecoacc.choices import QP_SOLVERS
from ecoacc.config.scenario import GradeProfile, RoadConfig, SpeedZone, load_scenario
from ecoacc.control.mpc import RED_LINE_MARGIN_M, TL_GO, TL_HARD, TL_SOFT, AccMpc, MpcInputs
from ecoacc.units import GRAVITY_MPS2

SC = load_scenario("arcadia").replace(road=RoadConfig(length_m=2000.0, speed_limit_mps=15.0), signals=())
ACC, VEH = SC.acc, SC.vehicle
N, TS = ACC.horizon_steps, ACC.dt_s
ROW_TOL = 1e-4
BACKEND = {"qp_solver": QP_SOLVERS[0]}


@pytest.fixture(autouse=True, params=QP_SOLVERS)
def qp_solver(request):
    """Every test of the module on each backend (the tests of OSQP's own failure paths pin theirs)."""
    BACKEND["qp_solver"] = request.param
    return request.param


def _on(sc, qp_solver):
    return sc.replace(acc=dataclasses.replace(sc.acc, qp_solver=qp_solver))


def _solve(x0, *, sc=SC, v_ref=15.0, v_max=15.0, lead=None, modes=None, terminal=False, comfort=True, s0=None):
    mpc = AccMpc(_on(sc, BACKEND["qp_solver"]), eps=1e-7, polish=True, enforce_deadline=False)
    mode = np.zeros(N + 1, dtype=int)
    if modes is not None:
        mode[1:] = modes
    inp = MpcInputs(x0=np.array(x0, dtype=float), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, v_ref),
                    v_max_mps=v_max, lead_speed_mps=None if lead is None else np.full(N + 1, lead),
                    tl_mode=mode, terminal_tl=terminal, comfort=comfort, s0_m=s0)
    res = mpc.solve(inp)
    assert res.success, res.status
    return mpc, inp, res


def _check_dynamics(mpc, inp, res, grade_rad=None):
    v, d_tl, d_f, T = res.v_mps, res.d_tl_m, res.d_f_m, res.torque_nm
    x0 = inp.x0
    assert (d_tl[0], d_f[0], v[0]) == pytest.approx(tuple(x0), abs=ROW_TOL)
    vbar = x0[2]
    kd = 0.5 * VEH.air_density_kgpm3 * VEH.frontal_area_m2 * VEH.drag_coef / VEH.mass_kg
    g = np.zeros(N) if grade_rad is None else grade_rad
    resist = GRAVITY_MPS2 * (np.cos(g) * VEH.rolling_coef + np.sin(g))
    a = T / (VEH.mass_kg * VEH.wheel_radius_m) - resist - kd * (vbar**2 + 2.0 * vbar * (v[:-1] - vbar))
    np.testing.assert_allclose(v[1:], v[:-1] + TS * a, atol=ROW_TOL)
    np.testing.assert_allclose(d_tl[1:], d_tl[:-1] - 0.5 * TS * (v[:-1] + v[1:]), atol=ROW_TOL)
    if inp.lead_speed_mps is not None:
        vl = inp.lead_speed_mps
        np.testing.assert_allclose(d_f[1:], d_f[:-1] + 0.5 * TS * (vl[:-1] + vl[1:]) - 0.5 * TS * (v[:-1] + v[1:]),
                                   atol=ROW_TOL)


def _torque_upper(vbar, grade=0.0):
    from ecoacc.models.vehicle import VehicleModel

    veh = VehicleModel(VEH)
    return float(min(veh.torque_max_nm(vbar), veh.torque_for_accel_nm(VEH.accel_max_mps2, vbar, grade)))


def test_free_road_accelerating_to_the_limit():
    """From 8 m/s with a reference of 20: the torque is at its upper bound first, the speed
    reaches the 15 m/s cap and stays on it."""
    mpc, inp, res = _solve([0.0, 0.0, 8.0], v_ref=20.0)
    _check_dynamics(mpc, inp, res)
    assert res.torque_nm[0] == pytest.approx(_torque_upper(8.0), abs=1e-2)
    assert np.all(res.torque_nm <= _torque_upper(8.0) + 1e-2)
    assert np.max(res.v_mps) == pytest.approx(15.0, abs=ROW_TOL) and np.all(res.v_mps <= 15.0 + ROW_TOL)


ROWS_DROPPED = SC.replace(acc=dataclasses.replace(ACC, w_comfort_emergency=0.0))


def test_braking_from_above_the_limit_in_an_emergency_uses_the_brake_limit():
    """At 15 m/s with a hard red 18 m ahead in an emergency (6.4 m/s^2 needed), the comfort
    rows dropped (``w_comfort_emergency = 0``, so nothing but the torque row limits the
    braking): full brake torque, and the line held. At the default emergency weight the rows
    stay, and the same case is checked in ``test_comfort``."""
    mpc, inp, res = _solve([18.0, 0.0, 15.0], sc=ROWS_DROPPED, modes=np.full(N, TL_HARD), terminal=True,
                           comfort=False)
    _check_dynamics(mpc, inp, res)
    assert res.torque_nm[0] == pytest.approx(VEH.wheel_torque_min_nm, abs=1.0)
    assert np.all(res.torque_nm >= VEH.wheel_torque_min_nm - 1.0)
    assert np.min(res.d_tl_m) == pytest.approx(RED_LINE_MARGIN_M, abs=1e-3)


def test_a_hard_red_keeps_the_bumper_the_margin_behind_the_line_and_binds():
    """Red 40 m ahead at 10 m/s with a reference of 15: the car stops RED_LINE_MARGIN_M short."""
    mpc, inp, res = _solve([40.0, 0.0, 10.0], modes=np.full(N, TL_HARD), terminal=True)
    _check_dynamics(mpc, inp, res)
    assert np.all(res.d_tl_m[1:] >= RED_LINE_MARGIN_M - ROW_TOL)
    assert np.min(res.d_tl_m) == pytest.approx(RED_LINE_MARGIN_M, abs=1e-3)  # it binds


def test_the_terminal_stopping_set_holds_where_the_red_starts_at_the_horizon_end():
    """No red rows, only x_N in C_TL, 60 m ahead at 15 m/s: d_TL,N >= alpha_i v_N + beta_i."""
    mpc, inp, res = _solve([60.0, 0.0, 15.0], terminal=True)
    _check_dynamics(mpc, inp, res)
    s = mpc.stop_set
    margin = res.d_tl_m[-1] - (s.slopes_spm * res.v_mps[-1] + s.intercepts_m)
    assert np.all(margin >= -ROW_TOL) and np.min(margin) == pytest.approx(0.0, abs=1e-3)


def test_without_the_terminal_set_the_horizon_ends_past_where_it_would_stop():
    _, _, res = _solve([60.0, 0.0, 15.0])
    assert res.d_tl_m[-1] < 0.0  # the line is not a constraint: the car drives on


def test_a_go_plan_is_past_the_line_by_the_clear_margin():
    """GO rows from step 20 on, 20 m ahead at 12 m/s: past the line by clear_margin_m there
    (soft, but without a reason to stay behind it the slack is 0)."""
    modes = np.zeros(N, dtype=int)
    modes[19:] = TL_GO
    mpc, inp, res = _solve([20.0, 0.0, 12.0], modes=modes)
    _check_dynamics(mpc, inp, res)
    assert np.all(res.d_tl_m[20:] <= -ACC.clear_margin_m + ROW_TOL)


def test_a_soft_yellow_row_allows_crossing_at_a_price():
    """SOFT rows 5 m ahead at 15 m/s (stopping would need 22 m/s^2): it crosses, slack > 0."""
    mpc, inp, res = _solve([5.0, 0.0, 15.0], modes=np.full(N, TL_SOFT))
    _check_dynamics(mpc, inp, res)
    assert res.d_tl_m[-1] < 0.0 and res.slack_max_m > 0.0


def test_behind_a_lead_the_gap_never_falls_below_d_min_and_ends_in_the_front_set():
    """A lead at 10 m/s 12 m ahead, the ego at 12 m/s pulled by a reference of 15 (the
    controller shapes it; here it is not): the gap goes down to d_min and no further, and x_N is
    in C_f(v_L)."""
    mpc, inp, res = _solve([0.0, 12.0, 12.0], lead=10.0)
    _check_dynamics(mpc, inp, res)
    assert np.all(res.d_f_m[1:] >= ACC.d_min_m - ROW_TOL)
    assert np.min(res.d_f_m[1:]) == pytest.approx(ACC.d_min_m, abs=0.5)
    fs = mpc.front_set
    terminal = res.d_f_m[-1] - fs.offset_m(10.0) - (mpc.stop_set.slopes_spm * res.v_mps[-1]
                                                      + mpc.stop_set.intercepts_m)
    assert np.all(terminal >= -ROW_TOL)  # x_N in C_f(v_L)


def test_the_d_min_row_binds_behind_a_slow_lead():
    """A lead at 4 m/s 4 m ahead, the ego at 6 m/s, comfort off: the gap is driven down to d_min
    and held there (the time gap is soft, d_min is not)."""
    mpc, inp, res = _solve([0.0, 4.0, 6.0], lead=4.0, v_ref=15.0, comfort=False)
    _check_dynamics(mpc, inp, res)
    assert np.all(res.d_f_m[1:] >= ACC.d_min_m - ROW_TOL)
    assert np.min(res.d_f_m[1:]) == pytest.approx(ACC.d_min_m, abs=0.05)


def test_on_a_grade_the_dynamics_carry_the_grade_along_the_path():
    sc = SC.replace(road=RoadConfig(length_m=2000.0, speed_limit_mps=15.0,
                                    grade=GradeProfile(positions_m=(0.0, 2000.0), grade_percent=(5.0, 5.0))))
    mpc, inp, res = _solve([0.0, 0.0, 10.0], sc=sc, v_ref=10.0, s0=100.0)
    _check_dynamics(mpc, inp, res, grade_rad=np.full(N, math.atan(0.05)))
    assert res.torque_nm[1] > 250.0  # up 5 %: m g sin(theta) R = 0.32 kN m more than on the flat


def test_a_lower_zone_ahead_caps_the_speed_where_the_path_enters_it():
    """A 10 m/s zone from 130 m, the ego at 100 m at 10 m/s (reference 15): each step's bound
    is the limit at its predicted position (the linearisation speeds rolled out)."""
    sc = SC.replace(road=RoadConfig(length_m=2000.0, speed_limit_mps=15.0,
                                    speed_zones=(SpeedZone(start_m=130.0, end_m=400.0, limit_mps=10.0),)))
    mpc, inp, res = _solve([0.0, 0.0, 10.0], sc=sc, s0=100.0)
    _check_dynamics(mpc, inp, res)
    s_pred = 100.0 + 10.0 * TS * np.arange(1, N + 1)  # vbar = 10 m/s rolled out
    cap = np.where(s_pred >= 130.0, 10.0, 15.0)
    assert np.all(res.v_mps[1:] <= cap + ROW_TOL)
    assert np.max(res.v_mps[1:][s_pred < 130.0]) > 10.2  # faster before the zone


# ---- edges found by mutation testing --------------------------------------------------------------

def _patch_backend(monkeypatch, mpc, solve):
    """Replace the backend's solve call: OSQP's own, or the DAQP wrapper's."""
    if mpc.qp_solver == "osqp":
        monkeypatch.setattr(mpc._solver, "solve", lambda **kw: solve())
    else:
        monkeypatch.setattr(mpc._daqp, "solve", lambda *a, **kw: solve())


def test_a_solver_that_raises_is_a_failed_result_and_the_next_solve_works(monkeypatch, qp_solver):
    mpc = AccMpc(_on(SC, qp_solver), enforce_deadline=False)
    inp = MpcInputs(x0=np.array([0.0, 0.0, 10.0]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, 10.0),
                    v_max_mps=15.0, lead_speed_mps=None, tl_mode=np.zeros(N + 1, dtype=int))

    def boom():
        raise RuntimeError("solver down")

    _patch_backend(monkeypatch, mpc, boom)
    res = mpc.solve(inp)
    assert (res.success, res.status, res.message) == (False, "solver_failed",
                                                      f"{qp_solver.upper()} raised RuntimeError('solver down')")
    assert res.solve_time_s >= 0.0 and res.torque_nm.size == 0
    monkeypatch.undo()
    assert mpc.solve(inp).success


def test_without_a_stop_line_mode_the_qp_has_no_signal_rows():
    """MpcInputs' tl_mode defaults to None: the same plan as an all-TL_NONE mode."""
    base = dict(x0=np.array([50.0, 0.0, 10.0]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, 15.0), v_max_mps=15.0,
                lead_speed_mps=None)
    a = AccMpc(_on(SC, BACKEND["qp_solver"]), eps=1e-7, polish=True, enforce_deadline=False).solve(MpcInputs(**base))
    b = AccMpc(_on(SC, BACKEND["qp_solver"]), eps=1e-7, polish=True, enforce_deadline=False).solve(
        MpcInputs(**base, tl_mode=np.zeros(N + 1, dtype=int)))
    assert a.success and b.success
    np.testing.assert_allclose(a.torque_nm, b.torque_nm, atol=1e-6)
    assert a.d_tl_m[-1] < 0.0  # the line 50 m ahead is driven through: no row holds it


def _comfort_accel(res, vbar):
    """The acceleration the comfort-deceleration row constrains: T / (m R) - roll - drag(vbar)."""
    kd = 0.5 * VEH.air_density_kgpm3 * VEH.frontal_area_m2 * VEH.drag_coef / VEH.mass_kg
    return res.torque_nm / (VEH.mass_kg * VEH.wheel_radius_m) - GRAVITY_MPS2 * VEH.rolling_coef - kd * vbar**2


def test_the_comfort_deceleration_row_binds_when_the_reference_asks_for_more():
    """At 15 m/s with a reference of 0: the ACC brakes as hard as comfort allows, 0.9 x the
    ISO limit at 15 m/s, once the jerk ramp has reached it."""
    from ecoacc.models.comfort import decel_limit_mps2

    mpc, inp, res = _solve([0.0, 0.0, 15.0], v_ref=0.0)
    _check_dynamics(mpc, inp, res)
    bound = -ACC.comfort_fraction * float(decel_limit_mps2(15.0))
    a = _comfort_accel(res, 15.0)
    assert np.all(a >= bound - ROW_TOL)
    assert np.min(a) == pytest.approx(bound, abs=1e-3)  # it binds
    _, _, free = _solve([0.0, 0.0, 15.0], v_ref=0.0, comfort=False)
    assert np.min(_comfort_accel(free, 15.0)) < bound - 0.5  # without the row it brakes harder


def test_the_comfort_rows_apply_from_exactly_the_minimum_speed():
    """Pulling 1.5 kN m at 1 m/s (COMFORT_MIN_SPEED_MPS) when the reference drops to 0: the
    comfort jerk row keeps the first torque within 0.9 j(1 m/s) t_s m R of the previous one;
    just below the minimum the rows are off and the torque drops at once."""
    from ecoacc.control.mpc import COMFORT_MIN_SPEED_MPS
    from ecoacc.models.comfort import jerk_limit_mps3

    assert COMFORT_MIN_SPEED_MPS == 1.0

    def first_torque(v0):
        mpc = AccMpc(_on(SC, BACKEND["qp_solver"]), eps=1e-7, polish=True, enforce_deadline=False)
        inp = MpcInputs(x0=np.array([0.0, 0.0, v0]), torque_prev_nm=1500.0, v_ref_mps=np.zeros(N + 1),
                        v_max_mps=15.0, lead_speed_mps=None, tl_mode=np.zeros(N + 1, dtype=int), comfort=True)
        res = mpc.solve(inp)
        assert res.success
        return res.torque_nm[0]

    step = ACC.comfort_fraction * float(jerk_limit_mps3(1.0)) * TS * VEH.mass_kg * VEH.wheel_radius_m
    assert first_torque(1.0) == pytest.approx(1500.0 - step, abs=1.0)  # the row binds
    assert first_torque(0.99) < 1500.0 - step - 100.0


def _plain_inputs(v0=10.0):
    return MpcInputs(x0=np.array([0.0, 0.0, v0]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, v0),
                     v_max_mps=15.0, lead_speed_mps=None, tl_mode=np.zeros(N + 1, dtype=int))


def test_the_solver_time_limit_is_the_deadline_unless_it_is_off():  # OSQP's setting (DAQP: the wall clock only)
    from ecoacc.control.mpc import NO_TIME_LIMIT_S

    assert AccMpc(SC).enforce_deadline is True  # the default: a realtime solver
    assert AccMpc(SC)._settings["time_limit"] == pytest.approx(ACC.max_solve_ms / 1000.0, rel=1e-12)
    assert AccMpc(SC, enforce_deadline=False)._settings["time_limit"] == NO_TIME_LIMIT_S


def test_a_solved_result_says_so_with_its_objective(qp_solver):
    res = AccMpc(_on(SC, qp_solver), enforce_deadline=False).solve(_plain_inputs())
    assert (res.success, res.status, res.message) == (True, "solved", f"{qp_solver.upper()}: solved")
    assert math.isfinite(res.objective) and res.iterations >= 1


def test_a_solve_slower_than_the_deadline_is_late_and_failed(monkeypatch, qp_solver):
    """The wall clock (mocked: 1 s per reading) exceeds max_solve_ms although the solver solved."""
    import ecoacc.control.mpc as mpc_mod
    import ecoacc.control.qp_daqp as daqp_mod

    mpc = AccMpc(_on(SC, qp_solver), enforce_deadline=True)
    clock = iter(float(k) for k in range(1000))
    monkeypatch.setattr(mpc_mod.time, "perf_counter", lambda: next(clock))
    monkeypatch.setattr(daqp_mod.time, "perf_counter", lambda: next(clock))
    res = mpc.solve(_plain_inputs())
    assert (res.success, res.status, res.message) == (False, "late", f"{qp_solver.upper()}: solved")
    assert res.solve_time_s >= 1.0 and isinstance(res.iterations, int) and res.iterations >= 1
    monkeypatch.undo()
    assert AccMpc(_on(SC, qp_solver), enforce_deadline=False).solve(_plain_inputs()).status == "solved"


def test_an_unknown_solver_status_is_a_solver_failure(monkeypatch):
    from types import SimpleNamespace

    mpc = AccMpc(_on(SC, "osqp"), enforce_deadline=False)  # DAQP's exit flags: tests/control/test_qp_daqp.py
    info = SimpleNamespace(status_val=-12345, status="unheard of", run_time=0.001, iter=7, obj_val=0.0)
    monkeypatch.setattr(mpc._solver, "solve", lambda **kw: SimpleNamespace(info=info, x=None))
    res = mpc.solve(_plain_inputs())
    assert (res.success, res.status, res.message, res.iterations) == (False, "solver_failed", "OSQP: unheard of", 7)


def test_a_faster_lead_inside_d_min_is_given_the_gap_back_at_its_own_pace():
    """A vehicle changes in 1.4 m ahead (``d_min`` 3 m) at 13 m/s, the ego at 5.34 m/s: holding
    its speed the ego has the gap back at 1.4 + 0.2 * 7.66 = 2.93 m after one step and above
    ``d_min`` after two. The gap's bound follows that (``front_gap_floor_m``), so the MPC does not
    brake to be at ``d_min`` a step sooner: the first torque is the speed-holding one (under
    100 N*m of braking, against 2.2 kN*m with ``d_min`` from step 1), and every ``d_f,k`` keeps
    the bound. A lead inside ``d_min`` that does not pull away keeps ``d_min`` from step 1."""
    mpc, inp, res = _solve([500.0, 1.4, 5.34], v_ref=5.32, lead=13.0)
    _check_dynamics(mpc, inp, res)
    held = 1.4 + TS * (13.0 - 5.34) * np.arange(1, N + 1)
    floor = np.minimum(ACC.d_min_m, held)
    assert mpc.front_gap_floor_m(np.array([500.0, 1.4, 5.34]), np.full(N + 1, 13.0)) == pytest.approx(floor)
    assert res.torque_nm[0] > -100.0
    assert res.d_f_m[1] == pytest.approx(2.93, abs=0.02) and res.d_f_m[1] < ACC.d_min_m
    assert np.all(res.d_f_m[1:] >= floor - ROW_TOL)
    # at the ego's speed or closing, 2.95 m ahead: d_min from step 1 (that it binds behind a slow
    # lead: test_the_d_min_row_binds_behind_a_slow_lead)
    for vl in (5.34, 5.2):
        assert mpc.front_gap_floor_m(np.array([500.0, 2.95, 5.34]), np.full(N + 1, vl)) == pytest.approx(
            np.full(N, ACC.d_min_m))
