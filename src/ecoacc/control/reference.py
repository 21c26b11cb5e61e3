"""Nonlinear reference of the ACC MPC: the same problem as :class:`AccMpc` with the exact drag.

CasADi + IPOPT (optional dependency, imported lazily; ``pip install 'ecoacc[reference]'``).
The road (grade and speed limits along the path) is taken as the QP takes it
(:meth:`AccMpc.path_bounds`). Differences from the QP, on purpose and nothing else: the dynamics
use the exact quadratic drag
``k_d v^2 / m`` instead of its linearisation, and the tractive bound is the exact
``T_k <= min(T_max, P R_w / v_k, T(a_max, v_k))`` instead of its value at the linearisation
speed, and the comfort limits are taken at ``v_k`` (the QP: at the linearisation speed).
Variables, cost, slacks, stop-line modes and terminal sets are those of
:mod:`ecoacc.control.mpc`, so the two optima must agree up to the linearisation error.
Used by the verification tests only (it is far too slow for the loop).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ecoacc.control.mpc import COMFORT_MIN_SPEED_MPS, COMFORT_QUAD_WEIGHT, TL_GO, TL_HARD, TL_SOFT, AccMpc, MpcInputs
from ecoacc.errors import EcoAccError
from ecoacc.models.comfort import (
    ISO_DECEL_LOW_MPS2,
    ISO_DECEL_MPS2,
    ISO_HIGH_SPEED_MPS,
    ISO_JERK_LOW_MPS3,
    ISO_JERK_MPS3,
    ISO_LOW_SPEED_MPS,
)
from ecoacc.units import NM_PER_KNM


@dataclass(frozen=True)
class ReferenceResult:
    success: bool
    status: str
    torque_nm: np.ndarray  # (N,)
    v_mps: np.ndarray  # (N+1,)
    d_tl_m: np.ndarray
    d_f_m: np.ndarray


def _casadi():
    try:
        import casadi  # noqa: PLC0415
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise EcoAccError("the nonlinear reference needs CasADi: pip install 'ecoacc[reference]'") from exc
    return casadi


def _iso(ca, v, low: float, high: float):
    """:mod:`ecoacc.models.comfort`'s speed blend of an ISO 15622 limit, as a CasADi expression."""
    w = ca.fmin(ca.fmax((v - ISO_LOW_SPEED_MPS) / (ISO_HIGH_SPEED_MPS - ISO_LOW_SPEED_MPS), 0.0), 1.0)
    return low + w * (high - low)


def solve_reference(mpc: AccMpc, inp: MpcInputs, *, tol: float = 1e-9) -> ReferenceResult:
    """Solve the problem of ``mpc`` for ``inp`` with IPOPT and the exact drag."""
    ca = _casadi()
    acc, veh, N, ts = mpc.acc, mpc.vehicle.config, mpc.N, mpc.ts
    opti = ca.Opti()
    X = opti.variable(3, N + 1)
    T = opti.variable(N)  # kN*m
    phi = opti.variable(N)
    psi = opti.variable(N)
    sig = opti.variable()
    xi = opti.variable(N)  # comfort slacks: deceleration, negative jerk [m/s^2]
    zeta = opti.variable(N)
    dtl, df, v = X[0, :], X[1, :], X[2, :]
    beta, kd = mpc.beta, mpc.kd_per_m
    # the road along the path as the QP takes it (grade and limits at the linearisation path)
    vbar = inp.v_lin_mps if inp.v_lin_mps is not None else np.full(N + 1, float(inp.x0[2]))
    path = mpc.path_bounds(inp, np.asarray(vbar, dtype=float))
    lead = None if inp.lead_speed_mps is None else np.maximum(np.asarray(inp.lead_speed_mps, float), 0.0)
    mode = np.zeros(N + 1, int) if inp.tl_mode is None else np.asarray(inp.tl_mode)
    opti.subject_to(X[:, 0] == np.asarray(inp.x0, float))
    t_prev = inp.torque_prev_nm / NM_PER_KNM
    frac = acc.comfort_fraction
    comfort = inp.comfort and acc.w_comfort > 0.0 and float(inp.x0[2]) >= COMFORT_MIN_SPEED_MPS  # as the QP
    for k in range(N):
        roll = float(path.resist_mps2[k])
        a = beta * T[k] - roll - kd * v[k] ** 2
        vn = v[k] + ts * a
        travel = ts * v[k] + 0.5 * ts * ts * a
        opti.subject_to(v[k + 1] == vn)
        opti.subject_to(dtl[k + 1] == dtl[k] - travel)
        lead_travel = 0.0 if lead is None else 0.5 * ts * (lead[k] + lead[k + 1])
        opti.subject_to(df[k + 1] == df[k] + lead_travel - travel)
        # tractive bound, exact: torque limit, power limit T v <= P R, comfort acceleration
        opti.subject_to(T[k] >= veh.wheel_torque_min_nm / NM_PER_KNM)
        opti.subject_to(T[k] <= veh.wheel_torque_max_nm / NM_PER_KNM)
        opti.subject_to(T[k] * v[k] <= veh.power_max_w * veh.wheel_radius_m / NM_PER_KNM)
        t_comfort = (veh.mass_kg * (veh.accel_max_mps2 + roll) + mpc.vehicle.drag_k * v[k] ** 2) * veh.wheel_radius_m
        opti.subject_to(T[k] <= t_comfort / NM_PER_KNM)
        # comfort (soft), with the ISO 15622 limits at the exact speed v_k
        opti.subject_to(xi[k] >= 0)
        opti.subject_to(zeta[k] >= 0)
        if comfort:
            t_before = t_prev if k == 0 else T[k - 1]
            j_lim = frac * _iso(ca, v[k], ISO_JERK_LOW_MPS3, ISO_JERK_MPS3) * ts
            opti.subject_to(a + xi[k] >= -frac * _iso(ca, v[k], ISO_DECEL_LOW_MPS2, ISO_DECEL_MPS2))
            opti.subject_to(beta * (T[k] - t_before) + zeta[k] >= -j_lim)
    for k in range(1, N + 1):
        opti.subject_to(opti.bounded(acc.v_min_mps, v[k], float(path.v_upper_mps[k - 1])))
        md = mode[k]
        p = phi[k - 1]
        if md == TL_HARD:
            opti.subject_to(dtl[k] >= 0)
            opti.subject_to(p == 0)
        elif md == TL_SOFT:
            opti.subject_to(dtl[k] + p >= 0)
            opti.subject_to(p >= 0)
        elif md == TL_GO:
            opti.subject_to(dtl[k] + p <= -acc.clear_margin_m)
            opti.subject_to(p <= 0)
        else:
            opti.subject_to(p == 0)
        opti.subject_to(psi[k - 1] >= 0)
        if lead is not None:
            opti.subject_to(df[k] >= acc.d_min_m)
            opti.subject_to(df[k] - acc.time_gap_s * v[k] + psi[k - 1] >= acc.d_min_m + acc.stop_margin_m)
    opti.subject_to(sig >= 0)
    alpha, b = mpc.stop_set.slopes_spm, mpc.stop_set.intercepts_m
    if lead is not None:
        travel0 = 0.5 * ts * (lead[0] + lead[1])
        off0, offN = mpc.front_set.offset_m(lead[0]), mpc.front_set.offset_m(lead[N])
        for i in range(len(alpha)):
            opti.subject_to(df[1] - alpha[i] * v[1] + sig >= b[i] + off0 + travel0)
            opti.subject_to(df[N] - alpha[i] * v[N] >= b[i] + offN)
    if inp.terminal_tl:
        for i in range(len(alpha)):
            opti.subject_to(dtl[N] - alpha[i] * v[N] >= b[i])
    vref = np.asarray(inp.v_ref_mps, float)
    t_prev = inp.torque_prev_nm / NM_PER_KNM
    dT = ca.vertcat(T[0] - t_prev, T[1:] - T[:-1])
    go = mode[1:] == TL_GO
    phi_lin = np.where(go, -acc.w_phi_lin, acc.w_phi_lin)
    J = (
        acc.w_v * ca.sumsqr(v.T - vref) + acc.w_u * ca.sumsqr(T) + acc.w_du * ca.sumsqr(dT)
        + acc.w_phi * ca.sumsqr(phi) + ca.dot(phi_lin, phi)
        + acc.w_gap * ca.sumsqr(psi) + acc.w_gap_lin * ca.sum1(psi)
        + acc.w_safe * (sig**2 + sig)
        + acc.w_comfort * (ca.sum1(xi) + ca.sum1(zeta)) + COMFORT_QUAD_WEIGHT * (ca.sumsqr(xi) + ca.sumsqr(zeta))
    )
    opti.minimize(J)
    v0 = float(inp.x0[2])
    opti.set_initial(v, np.full(N + 1, v0))
    opti.set_initial(dtl, float(inp.x0[0]) - v0 * ts * np.arange(N + 1))
    opti.set_initial(df, float(inp.x0[1]))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "tol": tol, "sb": "yes", "max_iter": 3000})
    try:
        sol = opti.solve()
        ok, status = True, "solved"
    except RuntimeError as exc:
        sol, ok, status = opti.debug, False, str(exc)
    return ReferenceResult(
        success=ok, status=status, torque_nm=np.asarray(sol.value(T)).ravel() * NM_PER_KNM,
        v_mps=np.asarray(sol.value(v)).ravel(), d_tl_m=np.asarray(sol.value(dtl)).ravel(),
        d_f_m=np.asarray(sol.value(df)).ravel(),
    )
