"""The ACC QP's soft rows and its cost, checked on solutions where each slack is non-zero
(``ecoacc.control.mpc``), written from the module docstring, not from the QP's matrices:

- the objective OSQP reports is eq. 17 evaluated at the returned solution, less the terms that
  do not depend on it (``W_v vref_k^2`` and ``W_du T_-1^2``), in a case built for each slack
  (yellow ``phi``, time gap ``psi``, robust safety ``sigma``, comfort ``xi``) to be non-zero;
- ``slack_max_m`` is the largest of ``|phi|`` and ``sigma``;
- a non-zero comfort slack is exactly the deceleration beyond the comfort limit;
- the robust front row keeps ``(d_f,1, v_1)`` in ``C_f`` of the lead's current speed, the lead's
  predicted first-step travel taken out (it may brake instead), and binds behind a close lead.

Each check runs on both QP backends: OSQP at eps 1e-7 with polishing, and DAQP (on the condensed
QP, the slacks as soft rows: its objective and slacks are rebuilt from the torques, so this is
also the check of that rebuild). The objective is compared to 1e-6 relative (evaluated at the
same ``z``; only rounding separates the two sums); rows hold to ``ROW_TOL``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ecoacc.choices import QP_SOLVERS
from ecoacc.config.scenario import RoadConfig, load_scenario
from ecoacc.control.mpc import COMFORT_QUAD_WEIGHT, TL_GO, TL_HARD, TL_SOFT, AccMpc, MpcInputs
from ecoacc.models.comfort import decel_limit_mps2
from ecoacc.units import GRAVITY_MPS2, NM_PER_KNM

SC = load_scenario("arcadia").replace(road=RoadConfig(length_m=2000.0, speed_limit_mps=15.0), signals=())
ACC, VEH = SC.acc, SC.vehicle
N, TS = ACC.horizon_steps, ACC.dt_s
ROW_TOL = 1e-4
KD = 0.5 * VEH.air_density_kgpm3 * VEH.frontal_area_m2 * VEH.drag_coef / VEH.mass_kg
BACKEND = {"qp_solver": QP_SOLVERS[0]}


@pytest.fixture(autouse=True, params=QP_SOLVERS)
def qp_solver(request):
    """Every test of the module on each backend."""
    BACKEND["qp_solver"] = request.param
    return request.param


def _solve(x0, *, sc=SC, v_ref=15.0, lead=None, modes=None, comfort=True, torque_prev_nm=0.0):
    sc = sc.replace(acc=dataclasses.replace(sc.acc, qp_solver=BACKEND["qp_solver"]))
    mpc = AccMpc(sc, eps=1e-7, polish=True, enforce_deadline=False)
    mode = np.zeros(N + 1, dtype=int)
    if modes is not None:
        mode[1:] = modes
    if lead is not None and np.ndim(lead) == 0:
        lead = np.full(N + 1, float(lead))
    inp = MpcInputs(x0=np.array(x0, dtype=float), torque_prev_nm=torque_prev_nm,
                    v_ref_mps=np.full(N + 1, v_ref), v_max_mps=15.0, lead_speed_mps=lead, tl_mode=mode,
                    comfort=comfort, v_lin_mps=np.full(N + 1, float(x0[2])))
    res = mpc.solve(inp)
    assert res.success, res.status
    return mpc, inp, res


def _eq17(acc, inp, res) -> float:
    """The cost of the module docstring at ``res`` (torques in kN*m, as the weights are)."""
    T = res.torque_nm / NM_PER_KNM
    T_prev = np.concatenate([[inp.torque_prev_nm / NM_PER_KNM], T[:-1]])
    phi, psi, sigma = res.stop_line_slack_m, res.time_gap_slack_m, res.safety_slack_m
    xi, zeta = res.comfort_decel_slack_mps2, res.comfort_jerk_slack_mps2
    go = np.asarray(inp.tl_mode)[1:] == TL_GO
    # in an emergency (comfort off) the comfort slacks are weighted by w_comfort_emergency
    w_comfort = acc.w_comfort if inp.comfort else min(acc.w_comfort_emergency, acc.w_comfort)
    return float(
        acc.w_v * np.sum((res.v_mps - inp.v_ref_mps) ** 2) + acc.w_u * np.sum(T**2)
        + acc.w_du * np.sum((T - T_prev) ** 2)
        + acc.w_phi * np.sum(phi**2) + acc.w_phi_lin * np.sum(np.where(go, -phi, phi))
        + acc.w_gap * np.sum(psi**2) + acc.w_gap_lin * np.sum(psi)
        + acc.w_safe * (sigma**2 + sigma)
        + w_comfort * np.sum(xi + zeta) + COMFORT_QUAD_WEIGHT * np.sum(xi**2 + zeta**2))


def _constant(acc, inp) -> float:
    return float(acc.w_v * np.sum(np.asarray(inp.v_ref_mps) ** 2) + acc.w_du * (inp.torque_prev_nm / NM_PER_KNM) ** 2)


ROWS_DROPPED = SC.replace(acc=dataclasses.replace(SC.acc, w_comfort_emergency=0.0))
GAP_SC = SC.replace(acc=dataclasses.replace(SC.acc, w_gap=50.0, w_gap_lin=5.0))
CASES = {
    # a soft yellow 5 m ahead at 15 m/s: crossing it costs phi > 0
    "yellow": (dict(x0=[5.0, 0.0, 15.0], modes=np.full(N, TL_SOFT)), "stop_line_slack_m"),
    # a go line 2 m ahead, the reference at 2 m/s: short of the clear margin, phi < 0 paid
    "go": (dict(x0=[2.0, 0.0, 2.0], v_ref=2.0, modes=np.full(N, TL_GO)), "stop_line_slack_m"),
    # a lead at 10 m/s, 8 m ahead, time gap weighted: psi > 0
    "time gap": (dict(sc=GAP_SC, x0=[0.0, 8.0, 10.0], lead=10.0), "time_gap_slack_m"),
    # 15 m/s, 9 m behind a lead at 10 m/s: outside C_f, sigma > 0
    "robust safety": (dict(x0=[0.0, 9.0, 15.0], lead=10.0, comfort=False), "safety_slack_m"),
    # 15 m/s, a hard red 30 m ahead: more than comfort braking, xi > 0
    "comfort": (dict(x0=[30.0, 0.0, 15.0], modes=np.full(N, TL_HARD), torque_prev_nm=-3000.0),
                "comfort_decel_slack_mps2"),
    # the same red 18 m ahead in an emergency: the comfort slack at w_comfort_emergency, xi > 0
    "emergency comfort": (dict(x0=[18.0, 0.0, 15.0], modes=np.full(N, TL_HARD), comfort=False),
                          "comfort_decel_slack_mps2"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_reported_objective_is_eq17_at_the_solution(case):
    kwargs, slack_name = CASES[case]
    sc = kwargs.get("sc", SC)
    _, inp, res = _solve(**kwargs)
    slack = np.abs(np.atleast_1d(getattr(res, slack_name)))
    assert np.max(slack) > 1e-2, f"{case}: the case does not exercise {slack_name}"
    expected = _eq17(sc.acc, inp, res) - _constant(sc.acc, inp)
    assert res.objective == pytest.approx(expected, rel=1e-6, abs=1e-6)


def test_slack_max_is_the_largest_stop_line_or_safety_slack():
    _, _, res = _solve(**{k: v for k, v in CASES["robust safety"][0].items()})
    assert np.all(np.abs(res.stop_line_slack_m) < 1e-9)  # no signal rows: phi is held at 0
    assert res.safety_slack_m > 1e-2
    assert res.slack_max_m == pytest.approx(res.safety_slack_m, abs=1e-12)
    _, _, res = _solve(**CASES["yellow"][0])
    assert res.slack_max_m == pytest.approx(max(np.max(np.abs(res.stop_line_slack_m)), res.safety_slack_m), abs=1e-12)


def test_a_comfort_slack_is_the_deceleration_beyond_the_comfort_limit():
    """Where xi_k > 0 the row binds: a_k = -f a_dec(vbar) - xi_k, a_k = T_k/(m R) - g C_r - k_d vbar^2."""
    _, _, res = _solve(**CASES["comfort"][0])
    xi = res.comfort_decel_slack_mps2
    a = res.torque_nm / (VEH.mass_kg * VEH.wheel_radius_m) - GRAVITY_MPS2 * VEH.rolling_coef - KD * 15.0**2
    bound = -ACC.comfort_fraction * float(decel_limit_mps2(15.0))
    active = xi > 1e-3
    assert active.any()
    np.testing.assert_allclose(a[active], bound - xi[active], atol=ROW_TOL)
    assert np.all(a >= bound - xi - ROW_TOL)


@pytest.mark.parametrize("lead_accel_mps2", [0.0, -2.0], ids=["steady lead", "braking lead"])
def test_the_robust_front_row_keeps_step_one_in_the_lead_worst_case_set(lead_accel_mps2):
    """Behind a lead at 10 m/s (steady, or braking at 2 m/s^2 in the prediction), the ego at
    12 m/s pulled by a reference of 15, in an emergency with the comfort rows dropped
    (``w_comfort_emergency = 0``, so only the sets limit it): the smallest
    gap with a zero safety slack is found by bisection; 5 cm beyond it, at ``k = 1`` the gap less
    the lead's predicted first-step travel, less the offset of ``C_f`` at the lead's *current*
    speed, is in ``C_TL`` at ``v_1``, and this row binds (the ego brakes just enough)."""
    lead = np.maximum(10.0 + lead_accel_mps2 * TS * np.arange(N + 1), 0.0)

    def solve(gap_m):
        return _solve([0.0, gap_m, 12.0], sc=ROWS_DROPPED, lead=lead, comfort=False)

    lo, hi = 8.0, 40.0  # sigma > 0 at lo (d_min is 3 m), 0 at hi
    assert solve(lo)[2].safety_slack_m > 1e-3 and solve(hi)[2].safety_slack_m < 1e-6
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if solve(mid)[2].safety_slack_m > 1e-6 else (lo, mid)
    mpc, inp, res = solve(hi + 0.05)
    assert res.safety_slack_m == pytest.approx(0.0, abs=ROW_TOL)
    travel0 = 0.5 * TS * (lead[0] + lead[1])
    d = res.d_f_m[1] - travel0 - mpc.front_set.offset_m(lead[0])
    margin = d - (mpc.stop_set.slopes_spm * res.v_mps[1] + mpc.stop_set.intercepts_m)
    assert np.all(margin >= -ROW_TOL)
    assert np.min(margin) == pytest.approx(0.0, abs=1e-3)  # it binds
