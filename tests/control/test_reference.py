"""The OSQP solution of eq. 17 against a CasADi + IPOPT solution with the exact quadratic drag.

Tolerance. The two problems differ only in the drag (linearised about the previous solution's
speeds in the QP, exact in the NLP) and in where the tractive bound is evaluated. After two
re-linearisations about the QP's own solution the drag error is ``k_d (v - vbar)^2 / m``, of
order 1e-7 m/s^2, so the optima differ by the solvers' tolerances only (OSQP eps 1e-7 with
polishing, IPOPT tol 1e-9): we accept 2 N*m on the first torque (3e-3 m/s^2 of acceleration, far
below what the plant or a driver notices) and 0.01 m/s on the predicted speeds. The one-shot QP
as used in the loop (linearised about a constant-speed guess) is held to 20 N*m and 0.05 m/s.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("casadi")

from ecoacc.config.scenario import load_scenario  # noqa: E402
from ecoacc.control.controller import AccController  # noqa: E402
from ecoacc.control.mpc import AccMpc  # noqa: E402
from ecoacc.control.reference import solve_reference  # noqa: E402
from ecoacc.models.observation import Observation, RadarTrack, SpatMessage  # noqa: E402
from ecoacc.models.signals import Phase  # noqa: E402

TORQUE_TOL_NM = 2.0
SPEED_TOL_MPS = 0.01
ONE_SHOT_TORQUE_TOL_NM = 20.0
ONE_SHOT_SPEED_TOL_MPS = 0.05


def _obs(v, radar=None, spat=()):
    return Observation(t_s=0.0, s_m=0.0, v_mps=v, a_mps2=0.0, radar=radar, spat=spat, done=False)


CASES = {
    "free road": _obs(10.0),
    "lead close": _obs(14.0, radar=RadarTrack(gap_m=12.0, rel_speed_mps=-4.0)),
    "red ahead": _obs(15.0, spat=(SpatMessage(signal_index=0, position_m=80.0, phase=Phase.RED,
                                              time_to_change_s=20.0, timestamp_s=0.0),)),
    "yellow": _obs(12.0, spat=(SpatMessage(signal_index=0, position_m=45.0, phase=Phase.YELLOW,
                                           time_to_change_s=3.0, timestamp_s=0.0),)),
    "red and lead": _obs(13.0, radar=RadarTrack(gap_m=25.0, rel_speed_mps=-3.0),
                         spat=(SpatMessage(signal_index=0, position_m=70.0, phase=Phase.RED,
                                           time_to_change_s=4.0, timestamp_s=0.0),)),
}


@pytest.fixture(scope="module")
def setup():
    sc = load_scenario("arcadia")
    # 1e-7 accuracy against the exact penalties of the comfort slacks (w_comfort 3e3) takes OSQP
    # more than the loop's 4,000 iterations
    sc = sc.replace(acc=dataclasses.replace(sc.acc, max_solve_ms=10_000.0, solver_max_iter=50_000))
    return sc


@pytest.mark.parametrize("name", list(CASES))
def test_osqp_agrees_with_ipopt(setup, name):
    sc = setup
    obs = CASES[name]
    ctrl = AccController(sc, mpc=AccMpc(sc, eps=1e-7, polish=True))
    v_ref = np.full(sc.acc.horizon_steps + 1, 15.0)
    inp = ctrl._inputs(obs, v_ref, ctrl.signal_logic.plan(obs))
    ref = solve_reference(ctrl.mpc, inp)
    assert ref.success, ref.status
    one_shot = ctrl.mpc.solve(inp)
    assert one_shot.success, one_shot.status
    assert abs(one_shot.torque_nm[0] - ref.torque_nm[0]) <= ONE_SHOT_TORQUE_TOL_NM
    assert np.max(np.abs(one_shot.v_mps - ref.v_mps)) <= ONE_SHOT_SPEED_TOL_MPS
    res = one_shot
    for _ in range(2):  # re-linearise about the QP's own solution
        res = ctrl.mpc.solve(dataclasses.replace(inp, v_lin_mps=res.v_mps))
        assert res.success, res.status
    dT = abs(res.torque_nm[0] - ref.torque_nm[0])
    dv = np.max(np.abs(res.v_mps - ref.v_mps))
    assert dT <= TORQUE_TOL_NM, f"{name}: first torque differs by {dT:.3f} N*m"
    assert dv <= SPEED_TOL_MPS, f"{name}: predicted speed differs by {dv:.4f} m/s"
