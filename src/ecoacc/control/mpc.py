"""ACC model predictive controller (paper eq. 13-19) as one sparse QP, solved by DAQP or OSQP.

States ``x = (d_TL, d_f, v)`` (distance to the stop line, gap to the lead, speed), input the
wheel torque ``T_w`` in kN*m, sampling time ``t_s``, horizon ``N = N_p``. Dynamics (eq. 13-14)
with the acceleration held over a step (see :mod:`ecoacc.control.invariant_sets` for why) and
the drag linearised about a speed trajectory ``vbar`` (the previous solution, shifted):

    a_k      = T_k / (m R_w) - g C_r - (k_d / m) (vbar_k^2 + 2 vA_k (v_k - vbar_k)),  k_d = rho A C_d / 2
    v_k+1    = v_k + t_s a_k
    d_TL,k+1 = d_TL,k - t_s (v_k + v_k+1) / 2
    d_f,k+1  = d_f,k + t_s (vL_k + vL_k+1) / 2 - t_s (v_k + v_k+1) / 2

(``vA = vbar`` is the tangent; to spare OSQP a refactorisation, the slope speeds ``vA`` in ``A``
are only refreshed when ``|vbar - vA|`` exceeds ``AccConfig.drag_slope_refresh_mps``: the drag
value stays exact at ``vbar``, only its small slope ``2 k_d vA / m`` lags.)

Cost (eq. 17 plus a time-gap term): ``sum W_v (v_k - vref_k)^2 + W_u T_k^2 + W_du (T_k - T_k-1)^2``
(``T_-1`` = the torque applied last) ``+ W_phi phi_k^2 + w_phi_lin phi_k`` (yellow slack; its linear term
flips sign with ``phi`` in GO mode)
``+ w_gap psi_k^2 + w_gap_lin psi_k`` (time-gap slack) ``+ w_safe (sigma^2 + sigma)``
``+ sum w_comfort (xi_k + zeta_k) + (xi_k^2 + zeta_k^2)`` (comfort slacks, below).

Constraints, for ``k = 1..N`` unless said (the *mode* of the stop line at step ``k`` comes from
the SPaT logic in :mod:`ecoacc.control.signal_logic`):

- ``v_min <= v_k <= v_max``; ``T_min <= T_k <= min(T_max(vbar_k), T(a_max, vbar_k))`` for
  ``k = 0..N-1`` (the power limit at the linearisation speed and the comfort acceleration);
- with a lead: ``d_f,k >= d_min`` (eq. 18; behind a lead that cut in closer and pulls away, the
  gap the ego would have holding its speed, up to ``d_min``: :meth:`AccMpc.front_gap_floor_m`)
  and the soft time gap
  ``d_f,k + psi_k >= d_min + stop_margin + t_gap v_k``;
- stop-line mode HARD (predicted red): ``d_TL,k >= 0``; SOFT (yellow, eq. 19):
  ``d_TL,k + phi_k >= 0``, ``phi_k >= 0``; GO: ``d_TL,k + phi_k <= -clear_margin``, ``phi_k <= 0``
  (be past the line; one row serves all three modes, the bounds of ``phi_k`` say which);
- comfort (soft, ``k = 0..N-1``): the acceleration ``a_k >= -f a_dec^ISO(vbar_k) - xi_k`` and
  its decrease per step ``a_k - a_k-1 >= -f j^ISO(vbar_k) t_s - zeta_k`` (``a_-1``: the torque
  applied last; drag taken at ``vbar``), with ``f = comfort_fraction`` and the ISO 15622 limits
  of :mod:`ecoacc.models.comfort`; ``xi, zeta >= 0``. An exact penalty: the MPC brakes harder or
  builds braking up faster than comfort allows only when the hard constraints (``d_min``, a red
  line, the terminal sets) demand it. In an emergency (``MpcInputs.comfort`` false: the
  controller found that comfort braking cannot keep ``d_min`` or stop at a red line) their
  weight falls to ``acc.w_comfort_emergency``, below the robust-safety slack's ``w_safe``, so
  that safety gets the full brake authority while the reference alone does not (0: dropped);
- robust lead safety at ``k = 1``: ``(d_f,1, v_1)`` in ``C_f`` of the lead's *current* speed,
  with the lead's worst case over the first step (slack ``sigma``, an exact penalty: zero
  whenever the current state is in ``C_f``, which the set's invariance then keeps true);
- terminal (eq. 17): ``x_N in C_TL`` when the light is predicted red at step ``N``;
  ``x_N in C_f(vL_N)`` with a lead (both when both apply: they share the stopping bound, so the
  intersection is again invariant).

The problem is declared once (:class:`~ecoacc.control.qp_layout.QpLayout`: every block of
variables and of constraint rows by name, in :meth:`AccMpc._declare_layout`), then built once
and solved many times: the sparsity of ``P`` and ``A`` is fixed in the constructor; a solve
updates ``q``, ``l``, ``u`` and the drag-dependent values of ``A`` only, and is warm started.
Adding a constraint is one row block in the declaration, its entries in
:meth:`AccMpc._constraint_matrix` and its bounds in :meth:`AccMpc._fill`.

Warm start: each solve starts from the previous solution *shifted by one step* (primal and dual:
step ``k`` of the new problem is step ``k + 1`` of the last one, the last step repeated), which
is where a receding-horizon solution lies; after a reset (or on the first solve) from zero.
Against the unshifted previous solution this cut the 99th percentile of OSQP iterations over
the ACC maneuvers of ``benchmarks/bench_mpc.py`` from 242 to about 40. (A start from the
current speed held cut a first solve from 125-275 to 45-155 iterations, but moved the closed
loop's accepted solutions within OSQP's tolerance enough to triple the comfort-jerk excess of a
library cut-in, ``r157_cut_in`` case 29; not used.) A lead inside ``d_min`` that braking cannot
hold off at step 1 makes the QP infeasible by eq. 18 alone: that is checked before OSQP runs
(:meth:`AccMpc.gap_short_of_d_min_m`), instead of OSQP's 200-550 iterations to detect it. The
iteration cap ``AccConfig.solver_max_iter`` and, in real time, the deadline ``max_solve_ms`` end a
solve that runs long; either makes the step a fallback step.

Backends (``AccConfig.qp_solver``): ``daqp`` (the default) solves this QP exactly with a dual
active-set method after condensing out the states and turning the slacks into soft rows
(:mod:`ecoacc.control.qp_daqp`; iteration cap ``daqp_iter_limit``, warm-started from the last
working set); ``osqp`` solves the sparse QP itself to ``solver_eps`` (the warm start above). On
the ACC maneuvers of ``benchmarks/bench_mpc.py`` DAQP's first torque is within 0.1 N*m of the
exact optimum where OSQP's is off by up to 1.2 kN*m (the first solve after a cut-in's fallback).

Size: the QP is declared, built, filled and solved here as one unit (its rows, their bounds and
the solution's reading must be read together); each backend's own part is small.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ecoacc.config.scenario import Scenario
from ecoacc.control.invariant_sets import FrontVehicleSet, StoppingSet, build_sets
from ecoacc.control.qp_daqp import DaqpQp
from ecoacc.control.qp_layout import QpLayout, SparseTriplets
from ecoacc.models.comfort import decel_limit_mps2, jerk_limit_mps3
from ecoacc.models.vehicle import VehicleModel
from ecoacc.units import GRAVITY_MPS2, NM_PER_KNM

TL_NONE, TL_SOFT, TL_HARD, TL_GO = 0, 1, 2, 3  # stop-line mode per prediction step
OPENING_TOL_M = 1e-6  # [m] a gap that grows less than this over the first step does not pull away
COMFORT_QUAD_WEIGHT = 1.0  # [1/(m/s^2)^2] quadratic part of the comfort slack penalty
COMFORT_MIN_SPEED_MPS = 1.0  # [m/s] below this (creeping to a stop) the comfort rows are off: the
# braking needed is far below the limits, and with them OSQP took > 1,000 iterations there
BRAKE_REACH_FRACTION = 0.9  # [-] share of the brake limit the speed rows' reachable bound counts on
RED_LINE_MARGIN_M = 0.3  # [m] hard-red constraint d_TL >= this (capped by the current d_TL)
NO_TIME_LIMIT_S = 1e10  # [s] OSQP 1.x default: no time limit
INF = np.inf


def _osqp():
    """The ``osqp`` module, imported on first use (the default backend is DAQP)."""
    import osqp

    return osqp


@functools.lru_cache(maxsize=1)
def _osqp_status() -> dict:
    """OSQP's status values as this module's statuses."""
    S = _osqp().SolverStatus
    return {
        S.OSQP_SOLVED: "solved",
        S.OSQP_SOLVED_INACCURATE: "inaccurate",
        S.OSQP_PRIMAL_INFEASIBLE: "infeasible",
        S.OSQP_PRIMAL_INFEASIBLE_INACCURATE: "infeasible",
        S.OSQP_DUAL_INFEASIBLE: "solver_failed",
        S.OSQP_DUAL_INFEASIBLE_INACCURATE: "solver_failed",
        S.OSQP_MAX_ITER_REACHED: "max_iter",
        S.OSQP_TIME_LIMIT_REACHED: "late",
    }


@dataclass(frozen=True, kw_only=True)
class MpcInputs:
    """Everything one solve of eq. 17 depends on.

    Parameters
    ----------
    x0 : ndarray, shape (3,)
        ``(d_TL [m], d_f [m], v [m/s])`` now (``d_TL``/``d_f`` are ignored when unused).
    torque_prev_nm : float
        Torque applied during the last step (for the first ``Delta T`` term) [N*m].
    v_ref_mps : ndarray, shape (N+1,)
        Reference speed at each prediction step [m/s].
    v_max_mps : float
        Speed cap [m/s] (the limit at the ego's position; with ``s0_m``, each step is also capped
        by the limit at its predicted position).
    lead_speed_mps : ndarray, shape (N+1,) or None
        Predicted lead speed at each step; ``None``: no lead, no front constraints.
    tl_mode : ndarray of int, shape (N+1,)
        Stop-line mode per step (``TL_NONE``, ``TL_SOFT``, ``TL_HARD``, ``TL_GO``); entry 0 unused.
    terminal_tl : bool
        Impose ``x_N in C_TL``.
    v_lin_mps : ndarray, shape (N+1,) or None
        Drag linearisation speeds; ``None``: the previous solution shifted (or ``v0``).
    comfort : bool
        Impose the comfort constraints (the controller clears it in an emergency, see
        :meth:`ecoacc.control.controller.AccController.emergency_decel_mps2`).
    s0_m : float or None
        The ego's position [m]: then the road's grade and speed limits are taken along the
        predicted path (the linearisation speeds rolled out from it); ``None``: a flat road and
        the constant cap ``v_max_mps``.
    """

    x0: np.ndarray
    torque_prev_nm: float
    v_ref_mps: np.ndarray
    v_max_mps: float
    lead_speed_mps: np.ndarray | None = None
    tl_mode: np.ndarray | None = None
    terminal_tl: bool = False
    v_lin_mps: np.ndarray | None = None
    comfort: bool = True
    s0_m: float | None = None


@dataclass(frozen=True)
class PathBounds:
    """What the road imposes along the predicted path of one solve."""

    resist_mps2: np.ndarray  # (N,) rolling + grade deceleration g (cos(theta) C_r + sin(theta)) of step k
    grade_rad: np.ndarray  # (N,) grade at the start of step k
    v_upper_mps: np.ndarray  # (N,) speed bound of steps 1..N


@dataclass(frozen=True, kw_only=True)
class MpcResult:
    """Outcome of one solve (scipy ``OptimizeResult`` style)."""

    success: bool
    status: str
    message: str
    solve_time_s: float  # wall clock of the whole solve call, set-up of the vectors included
    solver_time_s: float = 0.0  # OSQP's own run time
    iterations: int = 0
    torque_nm: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N,)
    v_mps: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N+1,)
    d_tl_m: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N+1,)
    d_f_m: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N+1,)
    slack_max_m: float = 0.0  # largest yellow / go / safety slack
    objective: float = float("nan")  # OSQP's 1/2 z'Pz + q'z (eq. 17 less its terms constant in z)
    # the slacks of the soft rows (what each soft constraint gave up), steps k = 1..N unless said
    # phi (N,): > 0 past a soft line, < 0 short of a go line
    stop_line_slack_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    time_gap_slack_m: np.ndarray = field(default_factory=lambda: np.zeros(0))  # psi (N,)
    safety_slack_m: float = 0.0  # sigma: distance short of C_f at k = 1
    comfort_decel_slack_mps2: np.ndarray = field(default_factory=lambda: np.zeros(0))  # xi (N,), k = 0..N-1
    comfort_jerk_slack_mps2: np.ndarray = field(default_factory=lambda: np.zeros(0))  # zeta (N,), k = 0..N-1


class AccMpc:
    """The QP of eq. 17, built once from a scenario.

    Parameters
    ----------
    scenario : Scenario
        Vehicle and ``[acc]`` settings; the speed bound of the sets is the largest speed limit.
    eps : float, optional
        OSQP tolerance (default ``scenario.acc.solver_eps``).
    polish : bool
        OSQP solution polishing (used by the verification tests).
    """

    def __init__(self, scenario: Scenario, *, eps: float | None = None, polish: bool = False,
                 enforce_deadline: bool = True) -> None:
        acc, veh = scenario.acc, scenario.vehicle
        # a wall-clock deadline only makes sense against the wall clock: the deterministic
        # closed loop turns it off so that its outcome never depends on the host's speed
        self.enforce_deadline = enforce_deadline
        self.scenario = scenario
        self.acc = acc
        self.vehicle = VehicleModel(veh)
        self.N = acc.horizon_steps
        self.ts = acc.dt_s
        limits = [scenario.road.speed_limit_mps, *(z.limit_mps for z in scenario.road.speed_zones)]
        self.v_set_max_mps = max(limits)
        self.stop_set: StoppingSet
        self.front_set: FrontVehicleSet
        self.grade_range_rad = scenario.road.grade_range_rad()
        self.stop_set, self.front_set = build_sets(veh, acc, self.v_set_max_mps, self.grade_range_rad)
        self._flat = scenario.road.grade is None
        m_r = veh.mass_kg * veh.wheel_radius_m
        # deceleration the brakes leave on the steepest downhill (the speed rows' reachable bound)
        self.brake_reach_mps2 = BRAKE_REACH_FRACTION * (-veh.wheel_torque_min_nm / m_r + GRAVITY_MPS2 * (
            np.cos(self.grade_range_rad[0]) * veh.rolling_coef + np.sin(self.grade_range_rad[0])))
        m, R = veh.mass_kg, veh.wheel_radius_m
        self.beta = NM_PER_KNM / (m * R)  # [m/s^2 per kN*m] acceleration per unit of wheel torque
        self.roll_mps2 = GRAVITY_MPS2 * veh.rolling_coef  # [m/s^2] rolling-resistance deceleration
        self.kd_per_m = self.vehicle.drag_k / m  # [1/m] drag deceleration per (m/s)^2
        self._tmin_knm = veh.wheel_torque_min_nm / NM_PER_KNM
        self.layout = self._declare_layout(self.N, acc.set_segments)
        L = self.layout
        self.n, self.m = L.n_vars, L.n_rows
        self._iv = np.array([self._v(k) for k in range(self.N + 1)])
        self._A, tagged = self._constraint_matrix()
        self._Ax = self._A.data.copy()
        self._Ax0 = self._A.data.copy()  # A as set up (reset)
        self._pos_travel = tagged["travel"].reshape(self.N, 2)  # the two travel rows of each step k
        self._pos_speed = tagged["speed"]
        self._P = self._cost_matrix()
        self._q, self._l, self._u = self._constant_vectors()
        self._vectors0 = (self._q.copy(), self._l.copy(), self._u.copy())  # as set up (reset)
        self._vA = np.zeros(self.N)  # speeds whose drag slope is in A
        self._refresh_A = False  # A's values changed since the solver last got them
        self._settings = dict(
            eps_abs=eps if eps is not None else acc.solver_eps,
            eps_rel=eps if eps is not None else acc.solver_eps,
            max_iter=acc.solver_max_iter,
            polishing=polish,
            warm_starting=True,
            verbose=False,
            time_limit=acc.max_solve_ms / 1000.0 if enforce_deadline else NO_TIME_LIMIT_S,
            check_termination=5,
        )
        self.qp_solver = acc.qp_solver
        if self.qp_solver not in ("osqp", "daqp"):
            raise ValueError(f"acc.qp_solver: got {self.qp_solver!r}; allowed: 'osqp', 'daqp'")
        self._daqp = DaqpQp(self) if self.qp_solver == "daqp" else None
        self._solver = self._new_solver() if self._daqp is None else None
        self._v_prev: np.ndarray | None = None
        self._z_prev: np.ndarray | None = None  # primal and dual of the last solution
        self._y_prev: np.ndarray | None = None
        self._shift_z, self._shift_y = L.shift_indices()

    # -- the QP, declared once ---------------------------------------------------------------------
    @staticmethod
    def _declare_layout(N: int, S: int) -> QpLayout:
        """Variables and constraint rows of eq. 17 (see the module docstring), in their order."""
        L = QpLayout()
        L.add_variables("x", 3 * (N + 1), per_step=3)  # (d_TL, d_f, v) at k = 0..N, interleaved
        L.add_variables("torque", N, per_step=1)  # T_k [kN*m], k = 0..N-1
        L.add_variables("phi", N, per_step=1)  # stop-line slack of step k = 1..N
        L.add_variables("psi", N, per_step=1)  # time-gap slack of step k = 1..N
        L.add_variables("sigma", 1)  # robust lead-safety slack
        L.add_variables("xi", N, per_step=1)  # comfort slack of the deceleration [m/s^2]
        L.add_variables("zeta", N, per_step=1)  # comfort slack of the negative jerk [m/s^2]
        L.add_rows("dynamics", 3 * N, per_step=3)  # (d_TL, d_f, v)_{k+1} from step k
        L.add_rows("initial", 3)  # x_0 = the measurement
        L.add_rows("speed", N, per_step=1)  # v_min <= v_k <= v_max, k = 1..N
        L.add_rows("torque", N, per_step=1)  # T_min <= T_k <= T_max(vbar_k)
        L.add_rows("front_gap", N, per_step=1)  # d_f,k >= d_min (eq. 18), k = 1..N
        L.add_rows("stop_line", N, per_step=1)  # d_TL,k + phi_k: >= 0 (stop) or <= -clear (go)
        L.add_rows("phi_bounds", N, per_step=1)  # phi_k's sign says soft / hard / go
        L.add_rows("psi_bounds", N, per_step=1)
        L.add_rows("sigma_bound", 1)
        L.add_rows("xi_bounds", N, per_step=1)
        L.add_rows("zeta_bounds", N, per_step=1)
        L.add_rows("comfort_decel", N, per_step=1)  # beta T_k + xi_k >= -a_comfort(vbar_k) + roll + drag(vbar_k)
        L.add_rows("comfort_jerk", N, per_step=1)  # beta (T_k - T_k-1) + zeta_k >= -j_comfort(vbar_k) t_s
        L.add_rows("time_gap", N, per_step=1)  # d_f,k - t_gap v_k + psi_k >= d_min + stop_margin
        L.add_rows("robust_front", S)  # (d_f,1, v_1) in C_f of the lead's current speed (+ sigma)
        L.add_rows("terminal_front", S)  # x_N in C_f(vL_N)
        L.add_rows("terminal_stop", S)  # x_N in C_TL
        return L

    def _v(self, k: int) -> int:
        return self.layout.v("x", 3 * k + 2)

    def _dtl(self, k: int) -> int:
        return self.layout.v("x", 3 * k)

    def _df(self, k: int) -> int:
        return self.layout.v("x", 3 * k + 1)

    def _constraint_matrix(self):
        """``A``, with the drag-dependent entries tagged ``travel`` and ``speed``."""
        L, N, ts, acc = self.layout, self.N, self.ts, self.acc
        beta = self.beta
        A = SparseTriplets(L)
        half_b = 0.5 * ts * ts * beta
        for k in range(N):
            t = L.v("torque", k)
            r = L.r("dynamics", 3 * k)
            # d_TL,k+1 - d_TL,k + c_k v_k + (ts^2/2) beta T_k = -(ts^2/2) delta_k
            A.add(r, self._dtl(k + 1), 1.0)
            A.add(r, self._dtl(k), -1.0)
            A.add(r, self._v(k), ts, "travel")
            A.add(r, t, half_b)
            A.add(r + 1, self._df(k + 1), 1.0)
            A.add(r + 1, self._df(k), -1.0)
            A.add(r + 1, self._v(k), ts, "travel")
            A.add(r + 1, t, half_b)
            A.add(r + 2, self._v(k + 1), 1.0)
            A.add(r + 2, self._v(k), -1.0, "speed")
            A.add(r + 2, t, -ts * beta)
        for j in range(3):
            A.add(L.r("initial", j), L.v("x", j), 1.0)
        for k in range(1, N + 1):
            A.add(L.r("speed", k - 1), self._v(k), 1.0)
        for k in range(N):
            A.add(L.r("torque", k), L.v("torque", k), 1.0)
        for k in range(1, N + 1):
            A.add(L.r("front_gap", k - 1), self._df(k), 1.0)
        for k in range(1, N + 1):
            A.add(L.r("stop_line", k - 1), self._dtl(k), 1.0)
            A.add(L.r("stop_line", k - 1), L.v("phi", k - 1), 1.0)
        for block, var in (("phi_bounds", "phi"), ("psi_bounds", "psi"), ("sigma_bound", "sigma"),
                           ("xi_bounds", "xi"), ("zeta_bounds", "zeta")):
            rows, cols = L.rows(block), L.var(var)
            for r, c in zip(range(rows.start, rows.stop), range(cols.start, cols.stop), strict=True):
                A.add(r, c, 1.0)
        for k in range(N):
            A.add(L.r("comfort_decel", k), L.v("torque", k), beta)
            A.add(L.r("comfort_decel", k), L.v("xi", k), 1.0)
        for k in range(N):
            A.add(L.r("comfort_jerk", k), L.v("torque", k), beta)
            if k:
                A.add(L.r("comfort_jerk", k), L.v("torque", k - 1), -beta)
            A.add(L.r("comfort_jerk", k), L.v("zeta", k), 1.0)
        for k in range(1, N + 1):
            A.add(L.r("time_gap", k - 1), self._df(k), 1.0)
            A.add(L.r("time_gap", k - 1), self._v(k), -acc.time_gap_s)
            A.add(L.r("time_gap", k - 1), L.v("psi", k - 1), 1.0)
        alpha = self.stop_set.slopes_spm
        self._beta_set = self.stop_set.intercepts_m
        for i in range(acc.set_segments):  # d_f,1 - alpha v_1 + sigma >= beta + offset
            A.add(L.r("robust_front", i), self._df(1), 1.0)
            A.add(L.r("robust_front", i), self._v(1), -alpha[i])
            A.add(L.r("robust_front", i), L.v("sigma"), 1.0)
        for i in range(acc.set_segments):
            A.add(L.r("terminal_front", i), self._df(N), 1.0)
            A.add(L.r("terminal_front", i), self._v(N), -alpha[i])
        for i in range(acc.set_segments):
            A.add(L.r("terminal_stop", i), self._dtl(N), 1.0)
            A.add(L.r("terminal_stop", i), self._v(N), -alpha[i])
        return A.csc()

    def _cost_matrix(self) -> sp.csc_matrix:
        """``P`` (upper triangle) of the cost of eq. 17 (see the module docstring)."""
        L, N, acc = self.layout, self.N, self.acc
        P = sp.lil_matrix((L.n_vars, L.n_vars))
        for k in range(N + 1):
            P[self._v(k), self._v(k)] = 2.0 * acc.w_v
        for k in range(N):
            t = L.v("torque", k)
            P[t, t] = 2.0 * acc.w_u + 2.0 * acc.w_du * (2.0 if k < N - 1 else 1.0)
            if k < N - 1:
                P[t, t + 1] = -2.0 * acc.w_du
        for k in range(N):
            P[L.v("phi", k), L.v("phi", k)] = 2.0 * acc.w_phi
            P[L.v("psi", k), L.v("psi", k)] = 2.0 * acc.w_gap
        P[L.v("sigma"), L.v("sigma")] = 2.0 * acc.w_safe
        for var in ("xi", "zeta"):  # the comfort penalty is linear (exact); a unit quadratic keeps P definite
            for k in range(N):
                P[L.v(var, k), L.v(var, k)] = 2.0 * COMFORT_QUAD_WEIGHT
        return sp.triu(P.tocsc(), format="csc")

    def _constant_vectors(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q``, ``l``, ``u`` before the first solve (the parts no solve changes included)."""
        L, acc = self.layout, self.acc
        q = np.zeros(L.n_vars)
        q[L.var("psi")] = acc.w_gap_lin
        q[L.var("sigma")] = acc.w_safe
        q[L.var("xi")] = acc.w_comfort
        q[L.var("zeta")] = acc.w_comfort
        lo = np.full(L.n_rows, -INF)
        up = np.full(L.n_rows, INF)
        for block in ("phi_bounds", "psi_bounds", "sigma_bound", "xi_bounds", "zeta_bounds"):
            lo[L.rows(block)] = 0.0  # every slack >= 0 (phi: unless a mode frees it)
        up[L.rows("phi_bounds")] = 0.0  # phi = 0 unless a mode frees it
        return q, lo, up

    # ------------------------------------------------------------------------------------
    def reset(self) -> None:
        """As set up: a new episode. The previous solution (linearisation trajectory and warm
        start) forgotten, the drag slope of ``A`` and the solver's own state (OSQP adapts its
        step size ``rho`` from solve to solve) as new, so that a reset controller answers as a
        fresh one does, to the bit."""
        self.forget()
        self._Ax = self._Ax0.copy()
        self._q, self._l, self._u = (x.copy() for x in self._vectors0)  # OSQP scales by them
        self._vA = np.zeros(self.N)
        self._refresh_A = False
        if self._daqp is not None:
            self._daqp.reset()
        else:
            self._solver = self._new_solver()

    def _new_solver(self):
        """OSQP set up on the QP as built: its own copies of the data (its updates write the
        matrix it was given in place, and its scaling depends on the data it is set up with)."""
        A = self._A.copy()
        A.data[:] = self._Ax0
        solver = _osqp().OSQP()
        solver.setup(self._P.copy(), self._q.copy(), A, self._l.copy(), self._u.copy(), **self._settings)
        return solver

    def forget(self) -> None:
        """Forget the previous solution (after a failed solve: the next one starts cold)."""
        self._v_prev = None
        self._z_prev = None
        self._y_prev = None
        if self._daqp is not None:
            self._daqp.forget()

    def front_gap_floor_m(self, x0: np.ndarray, lead_mps: np.ndarray) -> np.ndarray:
        """The lower bound of ``d_f,k``, ``k = 1..N`` (eq. 18) [m]: ``d_min``; but behind a lead
        inside ``d_min`` that pulls away (a cut-in faster than the ego: the gap at the ego's
        current speed grows over the first step), the gap the ego would have holding its
        speed, up to ``d_min``. The lead gives the gap back at its own pace, and the MPC is not
        made to brake hard to be at ``d_min`` a step sooner (a vehicle changing in 1.3 m ahead at
        13 m/s of an ego at 5.3 m/s drew 5.3 m/s^2 of braking); the robust set ``C_f`` at step 1
        and the terminal set keep the safety. A lead inside ``d_min`` that does not pull away
        keeps ``d_min``: braking regains it as fast as it can, or the step is infeasible."""
        d_min, ts, N = self.acc.d_min_m, self.ts, self.N
        d0, v0 = float(x0[1]), float(x0[2])
        floor = np.full(N, d_min)
        if d0 >= d_min:
            return floor
        held = d0 + np.cumsum(0.5 * ts * (lead_mps[:-1] + lead_mps[1:])) - ts * v0 * np.arange(1, N + 1)
        if not held[0] > d0 + OPENING_TOL_M:
            return floor
        return np.minimum(floor, np.maximum.accumulate(held))

    def gap_short_of_d_min_m(self) -> float:
        """How far the largest gap to the lead the QP allows at step 1 (its dynamics row with
        the strongest braking torque) falls short of the gap's lower bound there (``d_min``, or
        :meth:`front_gap_floor_m`) [m]; > 0: the QP as filled has no feasible point (eq. 18 at
        k = 1), a lead cut in closer than braking can keep. Within OSQP's absolute tolerance it
        counts as met."""
        L = self.layout
        r = L.r("dynamics", 1)  # d_f,1 - d_f,0 + c_0 v_0 + (ts^2/2) beta T_0 = rhs
        c0 = self._Ax[self._pos_travel[0, 1]]
        half_b = 0.5 * self.ts * self.ts * self.beta
        x0 = self._l[L.rows("initial")]
        best = self._l[r] + x0[1] - c0 * x0[2] - half_b * self._l[L.r("torque", 0)]
        return float(self._l[L.r("front_gap", 0)] - best - self._settings["eps_abs"])

    def linearisation_speeds(self, v0_mps: float) -> np.ndarray:
        """``vbar``: the previous solution shifted by one step, starting at ``v0`` (or constant ``v0``)."""
        if self._v_prev is None:
            return np.full(self.N + 1, v0_mps)
        vbar = np.empty(self.N + 1)
        vbar[:-1] = self._v_prev[1:]
        vbar[-1] = self._v_prev[-1]
        vbar[0] = v0_mps
        return vbar

    def torque_upper_nm(self, vbar_mps: np.ndarray, grade_rad=0.0) -> np.ndarray:
        """Per-step upper torque bound at the linearisation speeds (and grades) [N*m]."""
        veh = self.vehicle
        a_max = veh.config.accel_max_mps2
        return np.minimum(veh.torque_max_nm(vbar_mps), veh.torque_for_accel_nm(a_max, vbar_mps, grade_rad))

    def path_bounds(self, inp: MpcInputs, vbar: np.ndarray) -> PathBounds:
        """Grade and speed bounds along the predicted path: positions from the linearisation
        speeds ``vbar`` rolled out from ``inp.s0_m`` (the held-acceleration model's travel).

        The speed bound of step ``k`` is the limit at its predicted position, but never below
        what the brakes can reach from the current speed, ``v0 - b k t_s`` (``b``: 90 % of the
        brake limit on the steepest downhill), so that entering a lower zone too fast forces the
        hardest admissible braking instead of an infeasible problem.
        """
        N, ts, veh = self.N, self.ts, self.vehicle.config
        road = self.scenario.road
        cap = np.full(N, float(inp.v_max_mps))
        if inp.s0_m is None:
            return PathBounds(np.full(N, self.roll_mps2), np.zeros(N), cap)
        s = float(inp.s0_m) + np.concatenate([[0.0], np.cumsum(0.5 * ts * (vbar[:-1] + vbar[1:]))])
        length = road.length_m
        clip = np.clip(s, 0.0, length)
        if self._flat:
            grade = np.zeros(N)
            resist = np.full(N, self.roll_mps2)
        else:
            grade = np.array([road.grade_rad_at(x) for x in clip[:N]])
            resist = GRAVITY_MPS2 * (np.cos(grade) * veh.rolling_coef + np.sin(grade))
        if road.speed_zones:
            limits = np.array([road.speed_limit_at(x) for x in clip[1:]])
            reach = float(np.asarray(inp.x0, dtype=float)[2]) - self.brake_reach_mps2 * ts * np.arange(1, N + 1)
            cap = np.minimum(cap, np.maximum(limits, reach))
        return PathBounds(resist, grade, cap)

    def _fill(self, inp: MpcInputs, vbar: np.ndarray) -> None:
        acc, N, ts, L = self.acc, self.N, self.ts, self.layout
        lo, up, q = self._l, self._u, self._q
        x0 = np.asarray(inp.x0, dtype=float)
        # drag k v^2 / m ~ k (vbar^2 + 2 vA (v - vbar)) / m: exact value at vbar, slope taken at vA,
        # the speeds last written into A (refreshed, with a refactorisation, when vbar drifts).
        vb = vbar[:N]
        refresh = bool(np.max(np.abs(vb - self._vA)) > acc.drag_slope_refresh_mps)
        # the solver gets the new values at its next solve, even if this one ends before it (a lead
        # inside d_min, found without the solver): the vectors below assume them from now on
        self._refresh_A = self._refresh_A or refresh
        if refresh:
            self._vA = vb.copy()
            gamma = 2.0 * self.kd_per_m * vb
            self._Ax[self._pos_travel[:, 0]] = ts - 0.5 * ts * ts * gamma
            self._Ax[self._pos_travel[:, 1]] = ts - 0.5 * ts * ts * gamma
            self._Ax[self._pos_speed] = -(1.0 - ts * gamma)
        path = self.path_bounds(inp, vbar)
        delta = -path.resist_mps2 - self.kd_per_m * (vb * vb - 2.0 * self._vA * vb)
        dyn = np.empty(3 * N)
        dyn[0::3] = -0.5 * ts * ts * delta
        lead = inp.lead_speed_mps
        if lead is not None:
            lead = np.maximum(np.asarray(lead, dtype=float), 0.0)
            dyn[1::3] = -0.5 * ts * ts * delta + 0.5 * ts * (lead[:-1] + lead[1:])
        else:
            dyn[1::3] = -0.5 * ts * ts * delta
        dyn[2::3] = ts * delta
        rows = L.rows
        lo[rows("dynamics")] = dyn
        up[rows("dynamics")] = dyn
        lo[rows("initial")] = x0
        up[rows("initial")] = x0
        lo[rows("speed")] = acc.v_min_mps
        up[rows("speed")] = path.v_upper_mps
        lo[rows("torque")] = self._tmin_knm
        up[rows("torque")] = np.maximum(self.torque_upper_nm(vb, path.grade_rad), 0.0) / NM_PER_KNM
        if lead is not None:
            lo[rows("front_gap")] = self.front_gap_floor_m(x0, lead)
            lo[rows("time_gap")] = acc.d_min_m + acc.stop_margin_m
            travel0 = 0.5 * ts * (lead[0] + lead[1])
            lo[rows("robust_front")] = self._beta_set + self.front_set.offset_m(lead[0]) + travel0
            lo[rows("terminal_front")] = self._beta_set + self.front_set.offset_m(lead[N])
        else:
            for block in ("front_gap", "time_gap", "robust_front", "terminal_front"):
                lo[rows(block)] = -INF
        mode = np.zeros(N + 1, dtype=int) if inp.tl_mode is None else np.asarray(inp.tl_mode)
        md = mode[1:]
        stop, go, soft = md == TL_HARD, md == TL_GO, md == TL_SOFT
        # a hard red keeps the bumper RED_LINE_MARGIN_M behind the line at the sampled instants:
        # OSQP's tolerance and the linearised drag otherwise let the plant creep a few cm over
        # the line just before the green (measured: 2 cm, 11 ms early, in closed loop)
        margin = min(RED_LINE_MARGIN_M, max(float(x0[0]), 0.0))
        lo[rows("stop_line")] = np.where(stop, margin, np.where(soft, 0.0, -INF))
        up[rows("stop_line")] = np.where(go, -acc.clear_margin_m, INF)
        lo[rows("phi_bounds")] = np.where(go, -INF, 0.0)  # go: phi <= 0 relaxes "d_TL <= -clear"
        up[rows("phi_bounds")] = np.where(soft, INF, 0.0)  # soft: phi >= 0 relaxes "d_TL >= 0"
        q[L.var("phi")] = np.where(go, -acc.w_phi_lin, acc.w_phi_lin)
        lo[rows("terminal_stop")] = self._beta_set if inp.terminal_tl else -INF
        w_comfort = acc.w_comfort if inp.comfort else min(acc.w_comfort_emergency, acc.w_comfort)
        if w_comfort > 0.0 and x0[2] >= COMFORT_MIN_SPEED_MPS:
            # an emergency keeps the rows at a weight below the safety slacks' (module docstring)
            frac = acc.comfort_fraction
            lo[rows("comfort_decel")] = -frac * decel_limit_mps2(vb) + path.resist_mps2 + self.kd_per_m * vb * vb
            lo[rows("comfort_jerk")] = -frac * jerk_limit_mps3(vb) * ts
            lo[L.r("comfort_jerk", 0)] += self.beta * inp.torque_prev_nm / NM_PER_KNM
            q[L.var("xi")] = w_comfort
            q[L.var("zeta")] = w_comfort
        else:
            lo[rows("comfort_decel")] = -INF
            lo[rows("comfort_jerk")] = -INF
        q[self._iv] = -2.0 * acc.w_v * np.asarray(inp.v_ref_mps, dtype=float)
        q[L.v("torque", 0)] = -2.0 * acc.w_du * inp.torque_prev_nm / NM_PER_KNM

    def solve(self, inp: MpcInputs) -> MpcResult:
        """Solve eq. 17 for ``inp``; never raises for solver trouble (see ``status``)."""
        t0 = time.perf_counter()
        x0 = np.asarray(inp.x0, dtype=float)
        vbar = inp.v_lin_mps if inp.v_lin_mps is not None else self.linearisation_speeds(float(x0[2]))
        try:
            self._fill(inp, np.asarray(vbar, dtype=float))
            short = self.gap_short_of_d_min_m() if inp.lead_speed_mps is not None else 0.0
            if short > 0.0:  # no input keeps d_min at step 1: infeasible, known without OSQP
                self.forget()
                return MpcResult(success=False, status="infeasible",
                                 message=f"the lead is {short:.2f} m inside d_min at step 1 even at full braking",
                                 solve_time_s=time.perf_counter() - t0)
            if self._daqp is not None:
                return self._solve_daqp(t0)
            if self._refresh_A:
                self._solver.update(q=self._q, l=self._l, u=self._u, Ax=self._Ax)
                self._refresh_A = False
            else:
                self._solver.update(q=self._q, l=self._l, u=self._u)
            if self._z_prev is not None:
                self._solver.warm_start(x=self._z_prev[self._shift_z], y=self._y_prev[self._shift_y])
            else:
                self._solver.warm_start(x=np.zeros(self.n), y=np.zeros(self.m))
            res = self._solver.solve(raise_error=False)
        except Exception as exc:  # noqa: BLE001 - the solver must never take the loop down
            self.forget()
            return MpcResult(success=False, status="solver_failed", message=f"{self.qp_solver.upper()} raised {exc!r}",
                             solve_time_s=time.perf_counter() - t0)
        info = res.info
        status = _osqp_status().get(info.status_val, "solver_failed")
        wall = time.perf_counter() - t0
        if status == "solved" and self.enforce_deadline and wall * 1000.0 > self.acc.max_solve_ms:
            status = "late"
        if status != "solved":
            self.forget()
            return MpcResult(success=False, status=status, message=f"OSQP: {info.status}",
                             solve_time_s=wall, solver_time_s=info.run_time, iterations=info.iter)
        return self._result(res.x, res.y, wall, info.run_time, info.iter, float(info.obj_val), "OSQP: solved")

    def _solve_daqp(self, t0: float) -> MpcResult:
        sol = self._daqp.solve(self._q, self._l, self._u, self._Ax, self._refresh_A)
        self._refresh_A = False
        wall = time.perf_counter() - t0
        status = sol.status
        if status == "solved" and self.enforce_deadline and wall * 1000.0 > self.acc.max_solve_ms:
            status = "late"
        if status != "solved":
            self.forget()
            flag = "" if sol.status == "solved" else f" (exit flag {sol.exitflag})"
            return MpcResult(success=False, status=status, message=f"DAQP: {sol.status}{flag}",
                             solve_time_s=wall, solver_time_s=sol.solver_time_s, iterations=sol.iterations)
        return self._result(sol.z, None, wall, sol.solver_time_s, sol.iterations, sol.objective, "DAQP: solved")

    def _result(self, z: np.ndarray, y: np.ndarray | None, wall: float, solver_s: float, iters: int, obj: float,
                message: str) -> MpcResult:
        """The result of a solved QP from its variables ``z`` (``y``: OSQP's duals, its warm start)."""
        self._z_prev, self._y_prev = z, y
        N, L = self.N, self.layout
        xs = z[L.var("x")].reshape(N + 1, 3)
        v = xs[:, 2].copy()
        self._v_prev = v
        slack = float(max(np.max(np.abs(z[L.var("phi")])), z[L.v("sigma")], 0.0))
        return MpcResult(
            success=True, status="solved", message=message, solve_time_s=wall,
            solver_time_s=solver_s, iterations=iters,
            torque_nm=z[L.var("torque")] * NM_PER_KNM, v_mps=v, d_tl_m=xs[:, 0].copy(),
            d_f_m=xs[:, 1].copy(), slack_max_m=slack, objective=obj,
            stop_line_slack_m=z[L.var("phi")].copy(), time_gap_slack_m=z[L.var("psi")].copy(),
            safety_slack_m=float(z[L.v("sigma")]), comfort_decel_slack_mps2=z[L.var("xi")].copy(),
            comfort_jerk_slack_mps2=z[L.var("zeta")].copy(),
        )
