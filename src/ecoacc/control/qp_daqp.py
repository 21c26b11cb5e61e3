"""The ACC's QP (eq. 17) on DAQP, a dual active-set solver: condensed, its slacks as soft rows.

:class:`~ecoacc.control.mpc.AccMpc` builds one sparse QP ``min 1/2 z'Pz + q'z, l <= Az <= u``
over the states, the torques and the slacks (its module docstring). OSQP solves it as it is, to
its tolerance (``acc.solver_eps``, 1e-3 by default: the first torque off by up to 1.2 kN*m from
the exact optimum after a fallback, 50 N*m while following, ``benchmarks/bench_mpc.py``). This
backend (``acc.qp_solver = "daqp"``) solves the *same* problem exactly, with a number of
iterations an active-set method bounds by the constraints that change, on a much smaller one:

1. **Condensing.** The states are eliminated through the dynamics and the initial rows (equality
   rows ``E_x x + E_w w = b`` with ``E_x`` square and invertible: lower block-triangular with a
   unit diagonal), ``x = S w + c``, ``S = -E_x^-1 E_w``, ``c = E_x^-1 b``. The cost and the
   other rows are rewritten in the remaining variables ``w``. ``S`` depends on the drag slope in
   ``A`` only, so it is recomputed when AccMpc refreshes that slope; ``c`` every solve.
2. **Slacks as soft rows.** A slack ``s`` that relaxes one row (``row + s >= lo`` with
   ``s >= 0``, or ``row + s <= up`` with ``s <= 0``) at the cost ``P_ss/2 s^2 + |q_s| |s|`` is a
   DAQP soft constraint of that row, whose violation ``s`` costs ``s^2 / (2 rho) + w |s|``: the
   same problem with ``rho = 1 / P_ss``, ``w = |q_s|`` (checked against the sparse QP in
   ``tests/control/test_qp_daqp.py``). A slack bound to 0 in a solve (a hard red's ``phi``)
   makes the row hard: each such row is declared twice, a hard and a soft copy, and a solve
   gives the unused copy infinite bounds. A slack of zero cost (``w_gap = w_gap_lin = 0``, the
   default) frees its row. The robust lead-safety slack ``sigma`` relaxes ``S`` rows at once and
   stays a variable.

What is left: the ``N`` torques and ``sigma`` (41 variables at the default horizon) under about
300 rows, where the sparse QP had 324 variables and 588 rows. Row bounds on one kept variable
(the torque limits, ``sigma >= 0``) are DAQP's simple bounds.

Warm start: DAQP keeps its working set (the active constraints) from one solve to the next, and
only the new data are loaded (``Model.update``); after a failed solve (``forget``) it starts
from the empty set, and :meth:`DaqpQp.reset` gives a fresh workspace, so a reset controller
answers as a fresh one does.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from scipy.linalg import solve_triangular

if TYPE_CHECKING:  # pragma: no cover
    from ecoacc.control.mpc import AccMpc

SENSE_SOFT = 8  # DAQP constraint flag: soft
MODE_CACHE_SIZE = 256  # [-] stop-line mode patterns remembered (each a few kB)
# (slack block, the row block it relaxes, the row block that bounds it)
SOFT_SLACKS = (("phi", "stop_line", "phi_bounds"), ("psi", "time_gap", "psi_bounds"),
               ("xi", "comfort_decel", "xi_bounds"), ("zeta", "comfort_jerk", "zeta_bounds"))
EQUALITY_ROWS = ("dynamics", "initial")
ELIMINATED = "x"
STATUS = {1: "solved", 2: "solved", 4: "inaccurate", -1: "infeasible", -2: "solver_failed",
          -3: "solver_failed", -4: "max_iter", -5: "solver_failed", -6: "solver_failed", -7: "late"}


@dataclass(frozen=True)
class DaqpSolution:
    """One solve: the status, the sparse QP's full variable vector (states and slacks rebuilt),
    its objective ``1/2 z'Pz + q'z``, DAQP's iterations and the wall clock of its solve call."""

    status: str
    exitflag: int
    z: np.ndarray | None
    objective: float
    iterations: int
    solver_time_s: float


class DaqpQp:
    """The condensed soft-row form of an :class:`~ecoacc.control.mpc.AccMpc`'s QP on a DAQP
    workspace (see the module docstring)."""

    def __init__(self, mpc: AccMpc) -> None:
        import daqp  # the optional backend: imported where it is used

        self._daqp = daqp
        L = mpc.layout
        n, m = mpc.n, mpc.m
        self.n_sparse = n
        P = mpc._P.toarray()
        self._P = P + P.T - np.diag(np.diag(P))  # full symmetric
        Acsr = mpc._A.tocsr()
        self._ix = np.arange(L.var(ELIMINATED).start, L.var(ELIMINATED).stop)
        # the initial rows first: then row i of E_x gives state i, a unit lower-triangular E_x
        eq = np.concatenate([np.arange(L.rows(b).start, L.rows(b).stop) for b in EQUALITY_ROWS[::-1]])
        self._eq = eq
        if len(eq) != len(self._ix):
            raise ValueError(f"condensing needs as many equality rows ({len(eq)}) as states ({len(self._ix)})")
        # slacks: column, relaxed row, bound row, each checked to be a pure slack of its row
        slack_cols, relaxed_rows, bound_rows = [], [], []
        for var, row_block, bound_block in SOFT_SLACKS:
            cols = np.arange(L.var(var).start, L.var(var).stop)
            rows = np.arange(L.rows(row_block).start, L.rows(row_block).stop)
            brows = np.arange(L.rows(bound_block).start, L.rows(bound_block).stop)
            for c, r, b in zip(cols, rows, brows, strict=True):
                col = mpc._A[:, c]
                if sorted(col.indices.tolist()) != sorted([int(r), int(b)]) or not np.all(col.data == 1.0):
                    raise ValueError(f"slack {var} (variable {c}) is not a unit slack of row {r} alone")
                if np.count_nonzero(self._P[c]) > (1 if self._P[c, c] else 0):
                    raise ValueError(f"slack {var} (variable {c}) has a cross term in the cost")
            slack_cols.append(cols)
            relaxed_rows.append(rows)
            bound_rows.append(brows)
        self._slack_cols = np.concatenate(slack_cols)
        self._relaxed = np.concatenate(relaxed_rows)
        self._slack_bound_rows = np.concatenate(bound_rows)
        self._iw = np.setdiff1d(np.setdiff1d(np.arange(n), self._ix), self._slack_cols)  # kept variables
        used = np.zeros(m, dtype=bool)
        used[eq] = used[self._relaxed] = used[self._slack_bound_rows] = True
        # simple bounds: a row with one entry, 1.0, on a kept variable (and no other row bounds it)
        pos_w = np.full(n, -1)
        pos_w[self._iw] = np.arange(len(self._iw))
        self._bound_row = np.full(len(self._iw), -1)
        general = []
        for r in np.flatnonzero(~used):
            lo, hi = Acsr.indptr[r], Acsr.indptr[r + 1]
            cols = Acsr.indices[lo:hi]
            if hi - lo == 1 and Acsr.data[lo] == 1.0 and pos_w[cols[0]] >= 0 and self._bound_row[pos_w[cols[0]]] < 0:
                self._bound_row[pos_w[cols[0]]] = r
            else:
                general.append(r)
        self._general = np.asarray(general, dtype=int)
        # DAQP rows: the hard general rows, then the relaxed rows as hard copies, then as soft copies
        self._rows = np.concatenate([self._general, self._relaxed, self._relaxed])
        n_hard = len(self._general) + len(self._relaxed)
        self._sense = np.zeros(len(self._iw) + len(self._rows), dtype=np.int32)
        self._sense[len(self._iw) + n_hard:] = SENSE_SOFT
        self._n_soft = len(self._relaxed)
        pxx = self._P[np.ix_(self._ix, self._ix)]
        pxw = self._P[np.ix_(self._ix, self._iw)]
        diagonal = not np.any(pxx - np.diag(np.diag(pxx)))
        self._Pxx_diag = np.diag(pxx).copy() if diagonal else None  # the states' cost: the speeds' squares
        self._Pxx = pxx
        self._Pxw = pxw if np.any(pxw) else None
        # the submatrices of A condensing reads, each with the positions of its entries in A.data
        ids = mpc._A.copy()
        ids.data = np.arange(1, ids.nnz + 1, dtype=float)
        self._Ex_at = _dense_positions(ids, self._eq, self._ix)
        self._Ew_at = _dense_positions(ids, self._eq, self._iw)
        self._Rw_at = _dense_positions(ids, self._rows, self._iw)
        self._Rx = ids[self._rows][:, self._ix].tocsr()
        self._Rx.sort_indices()
        self._Rx_pos = self._Rx.data.astype(int) - 1
        self._Rx_at = _dense_positions(ids, self._rows, self._ix)
        ne, nw = len(eq), len(self._iw)
        self._Ex, self._Ew = np.zeros((ne, ne)), np.zeros((ne, nw))
        self._Rw, self._Rx_dense = np.zeros((len(self._rows), nw)), np.zeros((len(self._rows), ne))
        ex = np.zeros((len(eq), len(eq)))
        ex[self._Ex_at[0], self._Ex_at[1]] = mpc._A.data[self._Ex_at[2]]
        if np.any(np.triu(ex, 1)) or not np.all(np.diag(ex) == 1.0):
            raise ValueError("the equality rows do not give the states in order (E_x is not unit lower-triangular)")
        self._Pww = self._P[np.ix_(self._iw, self._iw)]
        self._p_slack = np.diag(self._P)[self._slack_cols]
        self.iter_limit = int(mpc.acc.daqp_iter_limit)
        # one gather gives DAQP's bounds: the simple bounds' rows (none: the last, infinite entry), then its rows
        self._gather = np.concatenate([np.where(self._bound_row >= 0, self._bound_row, m), self._rows])
        self._lo_ext = np.full(m + 1, -np.inf)
        self._up_ext = np.full(m + 1, np.inf)
        self._mode_cache: dict[bytes, tuple] = {}
        self._model = None
        self._weights: tuple | None = None
        self._lam: np.ndarray | None = None  # the last solution's multipliers (> 0: upper bound active)
        self._trust_set = False  # DAQP's own working set is the last solution's

    @property
    def n_vars(self) -> int:
        return len(self._iw)

    @property
    def n_rows(self) -> int:
        return len(self._rows)

    def reset(self) -> None:
        """A fresh workspace (no working set, the matrix loaded again on the next solve)."""
        self._model = None
        self._weights = None
        self._lam = None
        self._trust_set = False

    def forget(self) -> None:
        """The next solve starts from the working set of the last solution found, not from
        DAQP's own (that of a failed solve)."""
        self._trust_set = False

    def _seed(self, blower: np.ndarray, bupper: np.ndarray) -> np.ndarray:
        """A working set for DAQP: the last solution's active constraints, less those whose active
        bound is now infinite (DAQP flags: 1 active, 2 at the lower bound). (Shifted one prediction
        step, as OSQP's warm start is, it took 1.95 iterations a solve on the ACC maneuvers of
        ``benchmarks/bench_mpc.py`` against 1.51 unshifted, and longer.)"""
        sense = self._sense.copy()
        if self._lam is None:
            return sense
        lam = self._lam
        upper = (lam > 0.0) & (bupper < np.inf)
        lower = (lam < 0.0) & (blower > -np.inf)
        sense[upper] |= 1
        sense[lower] |= 3
        return sense

    def _condense(self, Ax: np.ndarray) -> None:
        """``S``, the condensed Hessian ``H`` and rows ``G`` for the matrix values ``Ax``."""
        for buf, at in ((self._Ex, self._Ex_at), (self._Ew, self._Ew_at), (self._Rw, self._Rw_at),
                        (self._Rx_dense, self._Rx_at)):
            buf[at[0], at[1]] = Ax[at[2]]  # the other entries are structural zeros
        # (a triangular solve, not an inverse: a 123 x 123 BLAS call wakes OpenBLAS's threads, ~5 ms)
        S = solve_triangular(self._Ex, self._Ew, lower=True, unit_diagonal=True, check_finite=False)
        S *= -1.0
        self._S = S
        PxS = self._Pxx_diag[:, None] * S if self._Pxx_diag is not None else self._Pxx @ S
        H = self._Pww + S.T @ PxS
        if self._Pxw is not None:
            cross = self._Pxw.T @ S
            H += cross + cross.T
            PxS = PxS + self._Pxw
        self._H = 0.5 * (H + H.T)
        self._Rx.data = Ax[self._Rx_pos]
        self._G = np.ascontiguousarray(self._Rx @ S + self._Rw)
        self._St = np.ascontiguousarray(S.T)
        self._F = np.ascontiguousarray(PxS.T)  # f = q_w + S'q_x + F c

    def _modes(self, q: np.ndarray, lo: np.ndarray, up: np.ndarray):
        """What the slacks' bounds of a solve make of each relaxed row (cached by those bounds):
        the DAQP bounds to free, the soft weights and the masks the solution is rebuilt with."""
        s_lo, s_up, q_s = lo[self._slack_bound_rows], up[self._slack_bound_rows], q[self._slack_cols]
        key = s_lo.tobytes() + s_up.tobytes() + q_s.tobytes()
        hit = self._mode_cache.get(key)
        if hit is not None:
            return hit
        fixed = (s_lo == 0.0) & (s_up == 0.0)
        relax_lo = (s_lo == 0.0) & (s_up == np.inf)
        relax_up = (s_lo == -np.inf) & (s_up == 0.0)
        if not np.all(fixed | relax_lo | relax_up):
            bad = int(np.flatnonzero(~(fixed | relax_lo | relax_up))[0])
            raise ValueError(f"slack bound [{s_lo[bad]}, {s_up[bad]}] is neither 0 nor one-sided")
        w = np.where(relax_up, -q_s, q_s)
        if np.any(w[~fixed] < 0.0):
            raise ValueError("a slack with a negative linear cost is not an exact penalty")
        free = ~fixed & (self._p_slack == 0.0) & (w == 0.0)  # a slack of no cost: its bound never binds
        hard0 = self.n_vars + len(self._general)  # DAQP index of the first hard copy
        soft0 = hard0 + self._n_soft
        k = np.arange(self._n_soft)
        # the relaxed side moves from the hard copy to the soft one; the soft copy keeps only that side
        lower_free = np.concatenate([hard0 + k[relax_lo], soft0 + k[~relax_lo | free]])
        upper_free = np.concatenate([hard0 + k[relax_up], soft0 + k[~relax_up | free]])
        p = np.where(self._p_slack > 0.0, self._p_slack, 1.0)
        hit = (lower_free, upper_free, (1.0 / p, w), (relax_lo, relax_up))
        if len(self._mode_cache) > MODE_CACHE_SIZE:
            self._mode_cache.clear()
        self._mode_cache[key] = hit
        return hit

    def _bounds(self, q: np.ndarray, lo: np.ndarray, up: np.ndarray, c: np.ndarray):
        """DAQP's bounds (simple bounds, then its rows) for the sparse QP's ``q``, ``l``, ``u``."""
        shift = self._Rx_dense @ c
        m = len(lo)
        self._lo_ext[:m] = lo
        self._up_ext[:m] = up
        blower = self._lo_ext[self._gather]
        bupper = self._up_ext[self._gather]
        nv = self.n_vars
        blower[nv:] -= shift
        bupper[nv:] -= shift
        lower_free, upper_free, weights, masks = self._modes(q, lo, up)
        blower[lower_free] = -np.inf
        bupper[upper_free] = np.inf
        k0 = len(self._general)
        return blower, bupper, weights, (*masks, shift[k0:k0 + self._n_soft])

    def solve(self, q: np.ndarray, lo: np.ndarray, up: np.ndarray, Ax: np.ndarray, refresh: bool) -> DaqpSolution:
        """Solve the sparse QP ``(P, q, A(Ax), l, u)`` of the AccMpc; ``refresh``: ``Ax`` changed
        since the last solve."""
        new = self._model is None
        if new or refresh:
            self._condense(Ax)
        c = solve_triangular(self._Ex, lo[self._eq], lower=True, unit_diagonal=True, check_finite=False)
        f = self._iw_cost(q, c)
        blower, bupper, weights, modes = self._bounds(q, lo, up, c)
        t0 = time.perf_counter()
        reseeded = False
        if new:
            self._model = self._daqp.Model()
            self._model.settings = {"iter_limit": self.iter_limit}
            flag, _ = self._model.setup(self._H, f, self._G, bupper, blower, self._sense.copy())
            if flag < 0:
                self._model = None
                return DaqpSolution("solver_failed", int(flag), None, float("nan"), 0, time.perf_counter() - t0)
        else:
            kw = {"H": self._H, "A": self._G} if refresh else {}
            lam = self._lam
            stale = lam is not None and (np.any((lam > 0.0) & (bupper == np.inf))
                                         or np.any((lam < 0.0) & (blower == -np.inf)))
            reseeded = stale or not self._trust_set
            if reseeded:
                kw["sense"] = self._seed(blower, bupper)
            self._model.update(f=f, bupper=bupper, blower=blower, **kw)
        # (each mode pattern's weights are one cached object; they are set again with a new matrix
        # or working set as a precaution, DAQP normalising its rows: about 8 us)
        if weights is not self._weights or refresh or reseeded:
            n_hard = self.n_vars + len(self._general) + self._n_soft  # simple bounds first, then the rows
            rho = np.full(self.n_vars + self.n_rows, 1.0)
            ww = np.zeros(self.n_vars + self.n_rows)
            rho[n_hard:], ww[n_hard:] = weights
            self._model.soft_weights(rho_l=rho, rho_u=rho, w_l=ww, w_u=ww)
            self._weights = weights
        x, _, flag, info = self._model.solve()
        wall = time.perf_counter() - t0
        status = STATUS.get(int(flag), "solver_failed")
        iters = int(info["iterations"])
        if status == "solved" and not np.all(np.isfinite(x)):
            status = "solver_failed"
        self._trust_set = status == "solved"
        if status == "solved":
            self._lam = np.asarray(info["lam"], dtype=float)
        else:
            return DaqpSolution(status, int(flag), None, float("nan"), iters, wall)
        w = np.asarray(x, dtype=float)
        z = self._full(w, c, lo, up, modes)
        s_ = z[self._slack_cols]
        Pc = self._Pxx_diag * c if self._Pxx_diag is not None else self._Pxx @ c
        const = 0.5 * c @ Pc + q[self._ix] @ c  # the states' cost at w = 0
        obj = float(0.5 * w @ self._H @ w + f @ w + const + s_ @ (0.5 * self._p_slack * s_ + q[self._slack_cols]))
        return DaqpSolution(status, int(flag), z, obj, iters, wall)

    def _iw_cost(self, q: np.ndarray, c: np.ndarray) -> np.ndarray:
        return q[self._iw] + self._St @ q[self._ix] + self._F @ c

    def _full(self, w: np.ndarray, c: np.ndarray, lo: np.ndarray, up: np.ndarray, modes) -> np.ndarray:
        """The sparse QP's ``z``: states ``S w + c``, the kept variables, each slack the violation of its row."""
        relax_lo, relax_up, shift = modes
        z = np.zeros(self.n_sparse)
        z[self._ix] = self._S @ w + c
        z[self._iw] = w
        k0 = len(self._general)
        value = self._G[k0:k0 + self._n_soft] @ w + shift
        r_lo, r_up = lo[self._relaxed], up[self._relaxed]
        s = np.zeros(self._n_soft)
        s[relax_lo] = np.maximum(r_lo[relax_lo] - value[relax_lo], 0.0)
        s[relax_up] = np.minimum(r_up[relax_up] - value[relax_up], 0.0)
        s[~np.isfinite(s)] = 0.0
        z[self._slack_cols] = s
        return z


def _dense_positions(ids: sp.csc_matrix, rows: np.ndarray, cols: np.ndarray):
    """Where the entries of ``A[rows][:, cols]`` sit: (row, column, position in ``A.data``)."""
    sub = ids[rows][:, cols].tocoo()
    return sub.row, sub.col, sub.data.astype(int) - 1


