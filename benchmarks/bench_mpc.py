"""Benchmark: the ACC MPC's solve time, closed loop, and its QP on every solver backend.

Run: ``python benchmarks/bench_mpc.py``. Prints JSON and writes ``benchmarks/results/mpc.json``.

1. ``closed_loop``: for each backend (``acc.qp_solver``: ``daqp``, the default, and ``osqp``),
   wall clock of ``AccMpc.solve`` (vector updates + the solver) over the closed-loop solves of
   the ACC maneuvers of ``tests/control/acc_loop.py`` (free road, red stop, red to green,
   yellow, following, lead braking, stop and go, cut-in), repeated to at least ``MIN_SOLVES``;
   iterations; every status other than ``solved``, each with its maneuver and state
   (``not_solved_detail``), and what the controller commanded on those steps (its fallback's
   source, first round of the maneuvers). The figures of the default backend are ``closed_loop``
   itself; ``closed_loop_by_backend`` holds both.
2. ``backends``: the QPs of the default backend's solves are recorded (``q``, ``l``, ``u`` and
   the matrix values of each) and replayed, in this process, on each backend, timing only the
   solver calls (update, warm start, solve; for DAQP the condensing and the rebuilt solution too):

   - ``daqp``: :class:`ecoacc.control.qp_daqp.DaqpQp` as ``AccMpc`` uses it;

   - ``osqp_shifted``: OSQP warm-started from the previous solution shifted one step (primal
     and dual), as ``AccMpc`` does;
   - ``osqp_previous``: OSQP warm-started from the previous solution unshifted (OSQP's own
     warm start);
   - ``piqp``: PIQP's sparse interior-point solver (equality, inequality and box rows split from
     ``l <= Az <= u``; no warm start: an interior-point method has none), if ``piqp`` is
     installed (``pip install piqp``).

   Each with median / p99 / max, iterations, statuses, its ratio to ``osqp_shifted``, and the
   differences (median, p99, max) of the first torque (the command applied) from ``osqp_shifted`` on the
   QPs both solved.
3. ``calibration``: a fixed numpy + Python workload timed in the same process
   (``benchmarks/calibration.py``), before and after, and the times divided by it.

Targets ([speed]): closed loop p99 <= 1 ms, max <= 2 ms, no status a fallback had to catch
except where the state admits no solution.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import sys
import time
from pathlib import Path

import numpy as np
import osqp

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "control"))
sys.path.insert(0, str(HERE))
from acc_loop import Lead, Maneuver, fixed_signal, run  # noqa: E402
from calibration import calibrate, machine, write_result  # noqa: E402

from ecoacc.control import mpc as mpc_module  # noqa: E402

TARGETS_MS = {"p99": 1.0, "max": 2.0}
MIN_SOLVES = 3000  # [-] closed-loop solves (the maneuvers are repeated until reached)
MS_PER_S = 1000.0
MANEUVERS = [
    Maneuver("free road from 5 m/s", 40.0, 5.0),
    Maneuver("red stop", 40.0, 15.0, signal=fixed_signal(200.0, green_until_s=-2.0, red_s=60.0)),
    Maneuver("red to green", 40.0, 15.0, signal=fixed_signal(150.0, green_until_s=-26.0, red_s=30.0)),
    Maneuver("yellow", 30.0, 15.0, signal=fixed_signal(120.0, green_until_s=5.0)),
    Maneuver("follow", 60.0, 15.0, lead=Lead(40.0, 10.0)),
    Maneuver("lead brakes", 40.0, 15.0, lead=Lead(25.0, 15.0, lambda t: -3.0 if 5.0 < t < 10.0 else 0.0)),
    Maneuver("stop and go lead", 60.0, 12.0, lead=Lead(20.0, 12.0, lambda t: -2.0 if (t % 20) < 6 else 1.0)),
    Maneuver("cut in", 30.0, 15.0, lead=Lead(12.0, 11.0, appears_s=3.0)),
]


def _stats(ms: np.ndarray) -> dict:
    return {"median_ms": float(np.median(ms)), "p90_ms": float(np.percentile(ms, 90)),
            "p99_ms": float(np.percentile(ms, 99)), "max_ms": float(ms.max())}


def record(qp_solver: str | None = None) -> tuple[dict, list[dict], dict]:
    """Run the maneuvers (on ``qp_solver``, default the scenario's); return the closed-loop
    figures, the QP stream and the problem data."""
    rec: list[dict] = []
    problem: dict = {}
    orig_fill, orig_solve, orig_init = mpc_module.AccMpc._fill, mpc_module.AccMpc.solve, mpc_module.AccMpc.__init__
    maneuver = {"title": ""}
    fallbacks: list[dict] = []

    def fill(self, inp, vbar):
        orig_fill(self, inp, vbar)
        problem.setdefault("mpc", self)
        rec.append({"q": self._q.copy(), "l": self._l.copy(), "u": self._u.copy(), "Ax": self._Ax.copy(),
                    "refresh": self._refresh_A, "instance": id(self), "maneuver": maneuver["title"],
                    "x0": np.asarray(inp.x0, dtype=float).copy()})

    def solve(self, inp):
        res = orig_solve(self, inp)
        rec[-1].update(time_s=res.solve_time_s, iterations=res.iterations, status=res.status)
        return res

    def init(self, scenario, **kw):
        if qp_solver is not None:
            scenario = scenario.replace(acc=dataclasses.replace(scenario.acc, qp_solver=qp_solver))
        orig_init(self, scenario, **kw)

    mpc_module.AccMpc._fill, mpc_module.AccMpc.solve, mpc_module.AccMpc.__init__ = fill, solve, init
    try:
        rounds = 0
        while len(rec) < MIN_SOLVES:
            for m in MANEUVERS:
                maneuver["title"] = m.title
                trace = run(m)
                if rounds == 0:  # what the controller did on the steps the MPC did not solve
                    fallbacks.extend({"maneuver": m.title, "t_s": float(t), "status": st, "source": src,
                                      "gap_m": float(g)}
                                     for t, st, src, g in zip(trace.t_s, trace.statuses, trace.sources, trace.gap_m,
                                                              strict=True) if st != "solved")
            rounds += 1
    finally:
        mpc_module.AccMpc._fill, mpc_module.AccMpc.solve, mpc_module.AccMpc.__init__ = orig_fill, orig_solve, orig_init
    ms = np.array([r["time_s"] for r in rec]) * MS_PER_S
    iters = np.array([r["iterations"] for r in rec])
    statuses = [r["status"] for r in rec]
    d_min = problem["mpc"].acc.d_min_m
    detail = [{"maneuver": r["maneuver"], "status": r["status"], "iterations": r["iterations"],
               "gap_m": float(r["x0"][1]), "speed_mps": float(r["x0"][2]), "d_min_m": d_min,
               "time_ms": r["time_s"] * MS_PER_S} for r in rec if r["status"] != "solved"]
    closed = {
        "qp_solver": problem["mpc"].qp_solver, "solves": len(rec), "rounds": rounds, **_stats(ms),
        "mean_iterations": float(iters.mean()), "p99_iterations": float(np.percentile(iters, 99)),
        "max_iterations": int(iters.max()),
        "not_solved": {s: statuses.count(s) for s in sorted(set(statuses)) if s != "solved"},
        "not_solved_detail": detail,
        "solved_max_ms": float(ms[[s == "solved" for s in statuses]].max()),
        "fallback_steps_first_round": fallbacks,
    }
    return closed, rec, problem


def _replay_osqp(mpc, rec: list[dict], shifted: bool) -> dict:
    """OSQP on the recorded stream, one solver per controller instance (as in the loop)."""
    settings = dict(mpc._settings, time_limit=mpc_module.NO_TIME_LIMIT_S)
    iz, iy = mpc.layout.shift_indices()
    out = {"time_s": [], "iterations": [], "status": [], "torque0": []}
    solver, instance, prev = None, None, None
    for r in rec:
        if r["instance"] != instance:
            A = mpc._A.copy()
            A.data = r["Ax"].copy()
            solver = osqp.OSQP()
            solver.setup(mpc._P, r["q"], A, r["l"], r["u"], **settings)
            instance, prev = r["instance"], None
            t0 = time.perf_counter()
        else:
            t0 = time.perf_counter()
            if r["refresh"]:
                solver.update(q=r["q"], l=r["l"], u=r["u"], Ax=r["Ax"])
            else:
                solver.update(q=r["q"], l=r["l"], u=r["u"])
            if prev is None:
                solver.warm_start(x=np.zeros(mpc.n), y=np.zeros(mpc.m))
            elif shifted:
                solver.warm_start(x=prev[0][iz], y=prev[1][iy])
        res = solver.solve(raise_error=False)
        out["time_s"].append(time.perf_counter() - t0)
        status = mpc_module._osqp_status().get(res.info.status_val, "solver_failed")
        out["iterations"].append(res.info.iter)
        out["status"].append(status)
        ok = status == "solved"
        prev = (res.x, res.y) if ok else None
        out["torque0"].append(float(res.x[mpc.layout.v("torque", 0)]) if ok else np.nan)
    return out


def _replay_daqp(mpc, rec: list[dict]) -> dict:
    """DAQP on the recorded stream, one workspace per controller instance (as in the loop)."""
    from ecoacc.control.qp_daqp import DaqpQp

    out = {"time_s": [], "iterations": [], "status": [], "torque0": []}
    qp, instance = None, None
    for r in rec:
        if r["instance"] != instance:
            qp, instance = DaqpQp(mpc), r["instance"]
        t0 = time.perf_counter()
        sol = qp.solve(r["q"], r["l"], r["u"], r["Ax"], r["refresh"])
        out["time_s"].append(time.perf_counter() - t0)
        out["iterations"].append(sol.iterations)
        out["status"].append(sol.status)
        out["torque0"].append(float(sol.z[mpc.layout.v("torque", 0)]) if sol.status == "solved" else np.nan)
        if sol.status != "solved":
            qp.forget()
    return out


@contextlib.contextmanager
def _quiet_fds():
    """Silence the C++ warnings PIQP prints on stdout / stderr (rows with two infinite bounds)."""
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "wb") as null:
        sys.stdout.flush()
        os.dup2(null.fileno(), 1)
        os.dup2(null.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


def _replay_piqp(mpc, rec: list[dict]) -> dict | None:
    try:
        import piqp
    except ImportError:
        return None
    L, A = mpc.layout, mpc._A.tocsc()
    m, n = A.shape
    eq = np.zeros(m, dtype=bool)
    eq[L.rows("dynamics")] = True
    eq[L.rows("initial")] = True
    Ar = A.tocsr()
    counts = np.diff(Ar.indptr)
    single = np.array([counts[i] == 1 and Ar.data[Ar.indptr[i]] == 1.0 for i in range(m)])
    box = single & ~eq
    ineq = ~eq & ~box
    box_col = Ar.indices[Ar.indptr[np.flatnonzero(box)]]
    ids = A.copy()
    ids.data = np.arange(1, A.nnz + 1, dtype=float)

    def sub(rows):
        s = ids[np.flatnonzero(rows), :].tocsc()
        s.sort_indices()
        return s, s.data.astype(int) - 1

    a_eq, i_eq = sub(eq)
    g, i_g = sub(ineq)
    out = {"time_s": [], "iterations": [], "status": [], "torque0": []}
    status_of = {piqp.PIQP_SOLVED: "solved", piqp.PIQP_MAX_ITER_REACHED: "max_iter",
                 piqp.PIQP_PRIMAL_INFEASIBLE: "infeasible", piqp.PIQP_DUAL_INFEASIBLE: "solver_failed"}
    instance = None
    solver = None
    with _quiet_fds():
        for r in rec:
            xl = np.full(n, -np.inf)
            xu = np.full(n, np.inf)
            xl[box_col], xu[box_col] = r["l"][box], r["u"][box]
            a_eq.data, g.data = r["Ax"][i_eq], r["Ax"][i_g]
            b, hl, hu = r["l"][eq], r["l"][ineq], r["u"][ineq]
            if r["instance"] != instance:
                solver = piqp.SparseSolver()
                solver.settings.eps_abs = mpc._settings["eps_abs"]
                solver.settings.eps_rel = mpc._settings["eps_rel"]
                solver.settings.max_iter = 100
                solver.setup(mpc._P, r["q"], a_eq, b, g, hl, hu, xl, xu)
                instance = r["instance"]
                t0 = time.perf_counter()
            else:
                t0 = time.perf_counter()
                # G again each time: PIQP zeroes the rows whose bounds were both infinite
                solver.update(c=r["q"], A=a_eq, b=b, G=g, h_l=hl, h_u=hu, x_l=xl, x_u=xu)
            st = solver.solve()
            out["time_s"].append(time.perf_counter() - t0)
            status = status_of.get(st, "solver_failed")
            out["status"].append(status)
            out["iterations"].append(int(solver.result.info.iter))
            out["torque0"].append(float(solver.result.x[L.v("torque", 0)]) if status == "solved" else np.nan)
    return out


def _summary(run_: dict, ref: dict | None) -> dict:
    ms = np.asarray(run_["time_s"]) * MS_PER_S
    it = np.asarray(run_["iterations"])
    st = run_["status"]
    out = {**_stats(ms), "p99_iterations": float(np.percentile(it, 99)), "max_iterations": int(it.max()),
           "not_solved": {s: st.count(s) for s in sorted(set(st)) if s != "solved"}}
    if ref is not None:
        ref_ms = np.asarray(ref["time_s"]) * MS_PER_S
        out["ratio_to_osqp_shifted"] = {k: float(np.percentile(ms, q) / np.percentile(ref_ms, q))
                                        for k, q in (("median", 50), ("p99", 99), ("max", 100))}
        a, b = np.asarray(run_["torque0"]), np.asarray(ref["torque0"])
        both = np.isfinite(a) & np.isfinite(b)
        diff = np.abs(a[both] - b[both]) * 1000.0  # [kN*m] -> [N*m]
        out["torque0_diff_nm"] = ({"median": float(np.median(diff)), "p99": float(np.percentile(diff, 99)),
                                   "max": float(diff.max())} if both.any() else None)
    return out


def main() -> dict:
    logging.disable(logging.WARNING)
    cal0 = calibrate()
    t0 = time.perf_counter()
    closed, rec, problem = record()
    by_backend = {closed["qp_solver"]: closed}
    for other in ("daqp", "osqp"):
        if other not in by_backend:
            by_backend[other] = record(other)[0]
    mpc = problem["mpc"]
    runs = {"osqp_shifted": _replay_osqp(mpc, rec, shifted=True),
            "osqp_previous": _replay_osqp(mpc, rec, shifted=False),
            "daqp": _replay_daqp(mpc, rec)}
    piqp_run = _replay_piqp(mpc, rec)
    if piqp_run is not None:
        runs["piqp"] = piqp_run
    ref = runs["osqp_shifted"]
    backends = {name: _summary(r, None if name == "osqp_shifted" else ref) for name, r in runs.items()}
    if piqp_run is None:
        backends["piqp"] = "not installed (pip install piqp)"
    cal1 = calibrate()
    cal_ms = 0.5 * (cal0["calibration_ms"] + cal1["calibration_ms"])
    out = {
        "closed_loop": closed,
        "closed_loop_by_backend": {k: {f: v[f] for f in ("median_ms", "p99_ms", "max_ms", "p99_iterations",
                                                         "max_iterations", "not_solved", "solved_max_ms")}
                                   for k, v in by_backend.items()},
        "backends": backends,
        "targets_ms": TARGETS_MS,
        "meets": {"p99": closed["p99_ms"] <= TARGETS_MS["p99"], "max": closed["max_ms"] <= TARGETS_MS["max"],
                  "max_of_solved": closed["solved_max_ms"] <= TARGETS_MS["max"]},
        "calibration": {"before": cal0, "after": cal1, "calibration_ms": cal_ms,
                        "closed_loop_per_calibration": {k: closed[k] / cal_ms
                                                        for k in ("median_ms", "p99_ms", "max_ms")}},
        "wall_s": time.perf_counter() - t0,
        "machine": machine(),
        "maneuvers": [m.title for m in MANEUVERS],
    }
    write_result("mpc.json", out)
    return out


if __name__ == "__main__":
    main()
