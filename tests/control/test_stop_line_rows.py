"""The MPC's stop-line rows (eq. 17): a hard red row is a constraint, not a price.

Oracle: the prediction itself. From 15 m/s with a reference that wants to drive on, a hard red
keeps every predicted position ``RED_LINE_MARGIN_M`` behind the line (at the sampled instants),
to OSQP's primal tolerance, even 30 m before it where stopping needs 3.75 m/s^2; and that
tolerance is smaller than the margin, so no predicted position is past the line itself. A soft
row (a yellow the car may run) is only a penalty, and the same solve lets the prediction end
past the line. The difference is the whole point of the hard rows: a campaign once crossed a
red by 2 cm when they were not enforced to the margin.

OSQP stops when every row is met within ``eps_abs + eps_rel * max(|Az|, |z|)`` (its
termination criterion, infinity norms): with eps 1e-3 and ``d_TL`` up to 100 m that is 0.1 m
here, which the 0.3 m margin absorbs (the margin exists for that and for the linearised drag).
"""

from __future__ import annotations

import numpy as np
import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.control.mpc import RED_LINE_MARGIN_M, TL_HARD, TL_SOFT, AccMpc, MpcInputs


def _primal_tol_m(mpc: AccMpc, res) -> float:
    """OSQP's primal termination bound for this solution: eps_abs + eps_rel max(|Az|, |z|)."""
    eps_abs, eps_rel = mpc._settings["eps_abs"], mpc._settings["eps_rel"]
    z = np.concatenate([np.column_stack([res.d_tl_m, res.d_f_m, res.v_mps]).ravel(), res.torque_nm / 1000.0])
    return eps_abs + eps_rel * float(np.max(np.abs(z)))


def _solve(distance_m: float, mode: int):
    sc = load_scenario("arcadia")
    mpc = AccMpc(sc, enforce_deadline=False)
    n = sc.acc.horizon_steps
    md = np.full(n + 1, mode)
    md[0] = 0
    res = mpc.solve(MpcInputs(x0=np.array([distance_m, 0.0, 15.0]), torque_prev_nm=0.0,
                              v_ref_mps=np.full(n + 1, 15.0), v_max_mps=20.0, tl_mode=md))
    return res, _primal_tol_m(mpc, res)


@pytest.mark.parametrize("distance_m", [30.0, 60.0, 100.0])
def test_a_hard_red_row_keeps_every_predicted_step_behind_the_margin(distance_m):
    r, tol = _solve(distance_m, TL_HARD)
    assert r.success
    assert tol < RED_LINE_MARGIN_M  # the margin absorbs the solver's tolerance: never past the line
    assert float(np.min(r.d_tl_m[1:])) >= RED_LINE_MARGIN_M - tol


def test_a_soft_row_is_a_price_the_same_solve_pays():
    """The contrast that makes the test above discriminate: 30 m before the line the soft row
    lets the prediction pass the margin."""
    r, tol = _solve(30.0, TL_SOFT)
    assert r.success and float(np.min(r.d_tl_m[1:])) < RED_LINE_MARGIN_M - tol
