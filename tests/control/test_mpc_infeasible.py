"""A lead inside d_min that braking cannot open up: the QP is infeasible, known before OSQP runs.

Oracle: OSQP itself on the same filled QP, at eps 1e-7 (no pre-check involved): for an ego at
15 m/s behind a lead at 11 m/s, over gaps from 0.2 m to 6 m, wherever the pre-check
``gap_short_of_d_min_m`` says "infeasible" (step 1 cannot keep d_min), OSQP finds the problem
primal infeasible too: the pre-check is sound. It is not complete: a little further out the
gap still closes below d_min at later steps, which OSQP detects (gaps within 1 cm of the
pre-check's boundary are skipped, where a tolerance decides). And ``solve`` then returns at once
with status "infeasible", the state the fallback handles.
"""

from __future__ import annotations

import numpy as np
import osqp

from ecoacc.config.scenario import load_scenario
from ecoacc.control.mpc import AccMpc, MpcInputs

SC = load_scenario("arcadia")
N = SC.acc.horizon_steps


def _inputs(gap_m: float) -> MpcInputs:
    return MpcInputs(x0=np.array([0.0, gap_m, 15.0]), torque_prev_nm=0.0, v_ref_mps=np.full(N + 1, 15.0),
                     v_max_mps=20.0, lead_speed_mps=np.full(N + 1, 11.0), comfort=False)


def _osqp_verdict(mpc: AccMpc, inp: MpcInputs) -> bool:
    """Whether OSQP, alone, finds the filled QP primal infeasible."""
    mpc._fill(inp, mpc.linearisation_speeds(float(inp.x0[2])))
    solver = osqp.OSQP()
    A = mpc._A.copy()
    A.data = mpc._Ax.copy()  # the drag slopes as filled
    solver.setup(mpc._P, mpc._q, A, mpc._l, mpc._u,
                 eps_abs=1e-7, eps_rel=1e-7, eps_prim_inf=1e-9, max_iter=200_000, verbose=False)
    return solver.solve(raise_error=False).info.status == "primal infeasible"


def test_the_pre_check_agrees_with_osqp_on_which_gaps_are_infeasible():
    mpc = AccMpc(SC, enforce_deadline=False)
    verdicts = []
    for gap in np.linspace(0.2, 6.0, 30):
        mpc.reset()
        mpc._fill(_inputs(gap), mpc.linearisation_speeds(15.0))
        short = mpc.gap_short_of_d_min_m()
        if abs(short) < 0.01:
            continue
        verdicts.append((short > 0.0, _osqp_verdict(AccMpc(SC, enforce_deadline=False), _inputs(gap))))
    assert all(osqp_says for pre, osqp_says in verdicts if pre)  # sound
    assert {pre for pre, _ in verdicts} == {True, False}  # and both verdicts occur
    assert any(not pre and osqp_says for pre, osqp_says in verdicts)  # not complete: OSQP stays the judge


def test_solve_returns_infeasible_at_once_for_a_lead_inside_d_min():
    mpc = AccMpc(SC, enforce_deadline=False)
    res = mpc.solve(_inputs(0.5))
    assert res.status == "infeasible" and not res.success and res.iterations == 0
    assert "inside d_min" in res.message
    ok = mpc.solve(_inputs(20.0))  # a gap braking can keep: solved as usual
    assert ok.success
