"""The receding-horizon warm start changes where the QP solver starts, not the answer.

Oracle: the same QP solved from zero by a fresh MPC. Along a closed-loop maneuver (a lead that
brakes, then a red stop) every QP the controller's MPC solved from its shifted previous solution
is solved again by a new ``AccMpc`` from zero, with the same linearisation speeds (and the drag
slope refreshed every solve, so both hold the same matrix). At eps 1e-7 with polishing both land
on the optimum: the applied torque agrees within ``TORQUE_TOL_NM`` (1 N*m of 4,500, 2e-4 of an
m/s^2) and the predicted speeds within ``SPEED_TOL_MPS``. Both backends: OSQP (warm-started from
the shifted previous solution) and DAQP (from the previous working set).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from acc_loop import Lead, Maneuver, fixed_signal, run, scenario_with_signal

from ecoacc.choices import QP_SOLVERS
from ecoacc.control.controller import AccController
from ecoacc.control.mpc import AccMpc, MpcInputs

TORQUE_TOL_NM = 1.0  # [N*m]
SPEED_TOL_MPS = 1e-3  # [m/s]
MANEUVERS = [
    Maneuver("lead brakes", 14.0, 15.0, lead=Lead(25.0, 15.0, lambda t: -3.0 if 4.0 < t < 8.0 else 0.0)),
    Maneuver("red stop", 14.0, 15.0, signal=fixed_signal(120.0, green_until_s=-2.0, red_s=60.0)),
]


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
@pytest.mark.parametrize("maneuver", MANEUVERS, ids=lambda m: m.title)
def test_every_warm_started_solve_equals_a_solve_from_zero(maneuver, qp_solver):
    sc = scenario_with_signal(maneuver.signal, drag_slope_refresh_mps=0.0, qp_solver=qp_solver)
    mpc = AccMpc(sc, eps=1e-7, polish=True, enforce_deadline=False)
    solved = []
    original = mpc.solve

    def recording(inp):
        vbar = inp.v_lin_mps if inp.v_lin_mps is not None else mpc.linearisation_speeds(float(inp.x0[2]))
        res = original(inp)
        solved.append((dataclasses.replace(inp, v_lin_mps=np.array(vbar, dtype=float)), res))
        return res

    mpc.solve = recording
    run(maneuver, controller=AccController(sc, mpc=mpc))
    checked = 0
    for inp, res in solved[1:]:  # the first solve started from zero anyway
        if not res.success:
            continue
        fresh = AccMpc(sc, eps=1e-7, polish=True, enforce_deadline=False).solve(inp)
        assert fresh.success
        assert abs(fresh.torque_nm[0] - res.torque_nm[0]) <= TORQUE_TOL_NM
        np.testing.assert_allclose(fresh.v_mps, res.v_mps, atol=SPEED_TOL_MPS)
        checked += 1
    assert checked >= 60  # 70 steps of 0.2 s, a handful may be fallbacks


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
@pytest.mark.parametrize("maneuver", MANEUVERS, ids=lambda m: m.title)
def test_a_reset_controller_replays_an_episode_as_a_fresh_one(maneuver, qp_solver):
    """``reset()`` starts a new episode: after one whole maneuver and a reset, the same maneuver
    again gives the fresh controller's torques to the bit (same QPs from the same solver state:
    no linearisation, drag slope, OSQP step size or DAQP working set carried over from the first
    episode)."""
    sc = scenario_with_signal(maneuver.signal, qp_solver=qp_solver)
    used = AccController(sc, realtime=False)
    run(maneuver, controller=used)
    used.reset()
    again = run(maneuver, controller=used)
    fresh = run(maneuver, controller=AccController(sc, realtime=False))
    assert again.sources == fresh.sources
    np.testing.assert_array_equal(again.torque_nm, fresh.torque_nm)


@pytest.mark.parametrize("qp_solver", QP_SOLVERS)
def test_a_drag_slope_refreshed_on_a_solve_the_solver_never_saw_reaches_the_next_one(qp_solver):
    """A solve that ends before the solver (a lead inside ``d_min``, found by the step-1 check)
    may still move the drag slope in ``A``: the next solve must hand the new values to the
    solver. Oracle: a fresh MPC solving that next QP (its first solve writes the same slope)."""
    sc = scenario_with_signal(None, qp_solver=qp_solver)
    n = sc.acc.horizon_steps

    def inputs(v0, gap=None):
        lead = None if gap is None else np.full(n + 1, 5.0)
        return MpcInputs(x0=np.array([0.0, 0.0 if gap is None else gap, v0]), torque_prev_nm=0.0,
                         v_ref_mps=np.full(n + 1, 15.0), v_max_mps=20.0, lead_speed_mps=lead,
                         v_lin_mps=np.full(n + 1, v0))

    mpc = AccMpc(sc, eps=1e-7, polish=True, enforce_deadline=False)
    assert mpc.solve(inputs(15.0)).success
    blocked = mpc.solve(inputs(8.0, gap=1.0))  # 8 m/s (a new slope), a lead 1 m ahead: no solver call
    assert blocked.status == "infeasible" and "inside d_min" in blocked.message
    after = mpc.solve(inputs(8.0))
    fresh = AccMpc(sc, eps=1e-7, polish=True, enforce_deadline=False).solve(inputs(8.0))
    assert after.success and fresh.success
    assert abs(after.torque_nm[0] - fresh.torque_nm[0]) <= TORQUE_TOL_NM
    np.testing.assert_allclose(after.v_mps, fresh.v_mps, atol=SPEED_TOL_MPS)
