"""The DAQP backend of the ACC's QP (``ecoacc.control.qp_daqp``): the same problem as the sparse
QP, solved exactly, with its failure paths.

Oracle: OSQP at eps 1e-8 with polishing on the very QP (``P``, ``q``, ``A``, ``l``, ``u``) the
controller built, along closed-loop maneuvers that make every slack and mode work (a cut-in, a
lead that brakes, a yellow, a red stop, stop and go). DAQP's first torque (the command applied)
agrees within ``TORQUE_TOL_NM`` and its objective within ``OBJ_RTOL``; OSQP at its default eps
1e-3 is much further off on the same QPs (that is why DAQP is the default).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import osqp
import pytest
from acc_loop import Lead, Maneuver, fixed_signal, run, scenario_with_signal

from ecoacc.config.scenario import RoadConfig, load_scenario, scenario_from_mapping, scenario_to_mapping
from ecoacc.control import mpc as mpc_module
from ecoacc.control.controller import AccController
from ecoacc.control.mpc import TL_HARD, TL_NONE, TL_SOFT, AccMpc, MpcInputs
from ecoacc.errors import ConfigError

TORQUE_TOL_NM = 0.1  # [N*m] of a 4,500 N*m range (the oracle's own eps 1e-8 moves it by up to 0.04)
OBJ_RTOL = 1e-6
SC = load_scenario("arcadia").replace(road=RoadConfig(length_m=2000.0, speed_limit_mps=15.0), signals=())
N = SC.acc.horizon_steps
MANEUVERS = [
    Maneuver("cut in", 20.0, 15.0, lead=Lead(12.0, 11.0, appears_s=3.0)),
    Maneuver("lead brakes", 20.0, 15.0, lead=Lead(25.0, 15.0, lambda t: -3.0 if 5.0 < t < 10.0 else 0.0)),
    Maneuver("yellow", 20.0, 15.0, signal=fixed_signal(120.0, green_until_s=5.0)),
    Maneuver("red stop", 25.0, 15.0, signal=fixed_signal(150.0, green_until_s=-2.0, red_s=60.0)),
    Maneuver("stop and go lead", 25.0, 12.0, lead=Lead(20.0, 12.0, lambda t: -2.0 if (t % 20) < 6 else 1.0)),
]


def _daqp(sc, **acc):
    return sc.replace(acc=dataclasses.replace(sc.acc, qp_solver="daqp", **acc))


def _exact(mpc, q, lo, up, Ax):
    """The sparse QP solved by OSQP at eps 1e-8 with polishing: ``(z, objective)``."""
    A = mpc._A.copy()
    A.data = Ax.copy()
    solver = osqp.OSQP()
    solver.setup(mpc._P, q, A, lo, up, eps_abs=1e-8, eps_rel=1e-8, polishing=True, verbose=False,
                 max_iter=200_000)
    res = solver.solve(raise_error=False)
    assert res.info.status_val == osqp.SolverStatus.OSQP_SOLVED
    return res.x, float(res.info.obj_val)


def _solved_qps(maneuver):
    """Drive ``maneuver`` with a DAQP controller; its MPC and every QP it solved, as
    ``(q, l, u, A values, result)``."""
    sc = _daqp(scenario_with_signal(maneuver.signal))
    mpc = AccMpc(sc, enforce_deadline=False)
    seen = []
    original = mpc.solve

    def recording(inp):
        res = original(inp)
        if res.success:
            seen.append((mpc._q.copy(), mpc._l.copy(), mpc._u.copy(), mpc._Ax.copy(), res))
        return res

    mpc.solve = recording
    run(maneuver, controller=AccController(sc, mpc=mpc, realtime=False))
    return mpc, seen


@pytest.mark.parametrize("maneuver", MANEUVERS, ids=lambda m: m.title)
def test_daqp_solves_the_sparse_qp_to_its_exact_optimum_along_a_maneuver(maneuver):
    mpc, seen = _solved_qps(maneuver)
    assert len(seen) >= 60
    err = []
    for q, lo, up, Ax, res in seen[::2]:
        z, cost = _exact(mpc, q, lo, up, Ax)
        err.append(abs(res.torque_nm[0] - z[mpc.layout.v("torque", 0)] * 1000.0))
        assert res.objective == pytest.approx(cost, rel=OBJ_RTOL, abs=1e-6)
        np.testing.assert_allclose(res.v_mps, z[mpc._iv], atol=1e-4)
    assert max(err) <= TORQUE_TOL_NM, f"first torque off by up to {max(err):.3g} N*m"


def test_osqp_at_its_default_tolerance_is_further_from_the_optimum_than_daqp():
    """The cut-in: the same QPs, OSQP at eps 1e-3 as a fresh solver from zero against the exact
    optimum; its worst first torque is off by more than 1 N*m where DAQP's is within 0.1."""
    mpc, seen = _solved_qps(MANEUVERS[0])
    worst_osqp = worst_daqp = 0.0
    for q, lo, up, Ax, res in seen[::3]:
        t_ref = _exact(mpc, q, lo, up, Ax)[0][mpc.layout.v("torque", 0)] * 1000.0
        A = mpc._A.copy()
        A.data = Ax.copy()
        loose = osqp.OSQP()
        loose.setup(mpc._P, q, A, lo, up, eps_abs=1e-3, eps_rel=1e-3, verbose=False)
        x = loose.solve(raise_error=False).x
        worst_osqp = max(worst_osqp, abs(x[mpc.layout.v("torque", 0)] * 1000.0 - t_ref))
        worst_daqp = max(worst_daqp, abs(res.torque_nm[0] - t_ref))
    assert worst_daqp <= TORQUE_TOL_NM < 1.0 < worst_osqp


def _yellow_inputs():
    """A soft yellow line 5 m ahead at 15 m/s: stopping needs 22 m/s^2; from an empty working set
    DAQP needs 354 iterations (92 constraints active at the optimum)."""
    mode = np.full(N + 1, TL_SOFT)
    return MpcInputs(x0=np.array([5.0, 0.0, 15.0]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, 15.0),
                     v_max_mps=15.0, tl_mode=mode, v_lin_mps=np.full(N + 1, 15.0))


def test_the_iteration_cap_fails_a_long_solve_and_the_next_one_starts_afresh():
    capped = AccMpc(_daqp(SC, daqp_iter_limit=50), enforce_deadline=False)
    res = capped.solve(_yellow_inputs())
    assert (res.success, res.status, res.message, res.iterations) == (False, "max_iter",
                                                                      "DAQP: max_iter (exit flag -4)", 50)
    full = AccMpc(_daqp(SC), enforce_deadline=False).solve(_yellow_inputs())
    assert full.success and 50 < full.iterations <= SC.acc.daqp_iter_limit
    easy = MpcInputs(x0=np.array([0.0, 0.0, 10.0]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, 10.0),
                     v_max_mps=15.0)
    assert capped.solve(easy).success  # the failed solve left nothing behind


def test_an_unknown_exit_flag_or_a_non_finite_answer_is_a_solver_failure(monkeypatch):
    mpc = AccMpc(_daqp(SC), enforce_deadline=False)
    easy = MpcInputs(x0=np.array([0.0, 0.0, 10.0]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, 10.0),
                     v_max_mps=15.0)
    assert mpc.solve(easy).success
    info = {"iterations": 7, "lam": np.zeros(mpc._daqp.n_vars + mpc._daqp.n_rows)}

    class Answering:  # DAQP's workspace, its solve replaced by a fixed answer
        def __init__(self, model, answer):
            self._model, self._answer = model, answer

        def __getattr__(self, name):
            return getattr(self._model, name)

        def solve(self):
            return self._answer

    model = mpc._daqp._model
    monkeypatch.setattr(mpc._daqp, "_model", Answering(model, (np.zeros(mpc._daqp.n_vars), 0.0, -12345, info)))
    res = mpc.solve(easy)
    assert (res.success, res.status, res.iterations) == (False, "solver_failed", 7)
    monkeypatch.setattr(mpc._daqp, "_model", Answering(model, (np.full(mpc._daqp.n_vars, np.nan), 0.0, 1, info)))
    assert mpc.solve(easy).status == "solver_failed"
    monkeypatch.setattr(mpc._daqp, "_model", model)
    assert mpc.solve(easy).success


def test_a_freed_bound_of_the_working_set_gives_the_answer_of_a_fresh_solver():
    """A hard red 25 m ahead at 10 m/s (the stop-line rows active), then the light turns green:
    the same state without the rows. The working set held a row whose bound is now infinite; the
    answer is a fresh solver's, not NaN."""
    x0 = np.array([25.0, 0.0, 10.0])
    red = MpcInputs(x0=x0, torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, 15.0), v_max_mps=15.0,
                    tl_mode=np.full(N + 1, TL_HARD), terminal_tl=True, v_lin_mps=np.full(N + 1, 10.0))
    green = dataclasses.replace(red, tl_mode=np.full(N + 1, TL_NONE), terminal_tl=False)
    mpc = AccMpc(_daqp(SC), enforce_deadline=False)
    assert mpc.solve(red).success
    after = mpc.solve(green)
    fresh = AccMpc(_daqp(SC), enforce_deadline=False).solve(green)
    assert after.success and fresh.success
    np.testing.assert_allclose(after.torque_nm, fresh.torque_nm, atol=1e-6)
    assert np.all(np.isfinite(after.v_mps)) and after.d_tl_m[-1] < 0.0  # drives through


def test_the_condensed_problem_keeps_the_torques_and_the_safety_slack():
    mpc = AccMpc(_daqp(SC), enforce_deadline=False)
    assert mpc._daqp.n_vars == N + 1  # N torques and sigma; states and the other slacks condensed out
    assert mpc.n == 3 * (N + 1) + 5 * N + 1  # the sparse QP: states, torques, phi, psi, xi, zeta, sigma


def test_a_backend_is_a_scenario_field_checked_on_load():
    data = scenario_to_mapping(SC)
    data["acc"]["qp_solver"] = "cplex"
    with pytest.raises(ConfigError, match=r"acc\.qp_solver.*'osqp', 'daqp'"):
        scenario_from_mapping(data)
    data["acc"].update(qp_solver="daqp", w_gap=0.0, w_gap_lin=1.0)
    with pytest.raises(ConfigError, match=r"acc\.w_gap"):
        scenario_from_mapping(data)
    data["acc"]["qp_solver"] = "osqp"
    assert scenario_from_mapping(data).acc.qp_solver == "osqp"
    assert mpc_module.AccMpc(scenario_from_mapping(data))._daqp is None


def test_a_red_line_too_close_to_stop_for_is_infeasible_on_both_backends():
    """15 m/s, a hard red 5 m ahead (stopping needs 22 m/s^2): no input keeps the car behind the
    line, and both backends say so (DAQP from its dual: an infeasibility it proves, not a cap)."""
    inp = MpcInputs(x0=np.array([5.0, 0.0, 15.0]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, 15.0),
                    v_max_mps=15.0, tl_mode=np.full(N + 1, TL_HARD), v_lin_mps=np.full(N + 1, 15.0))
    daqp_res = AccMpc(_daqp(SC), enforce_deadline=False).solve(inp)
    assert (daqp_res.success, daqp_res.status) == (False, "infeasible")
    assert daqp_res.iterations < SC.acc.daqp_iter_limit
    osqp_sc = SC.replace(acc=dataclasses.replace(SC.acc, qp_solver="osqp"))
    assert AccMpc(osqp_sc, enforce_deadline=False).solve(inp).status == "infeasible"
