"""Benchmark: eco-driving DP planner speed and memory on arcadia (paper §II-A).

Run: ``python benchmarks/bench_planner.py [--quick]``. Prints JSON and writes
``benchmarks/results/planner.json``. ``--quick`` repeats everything fewer times (a smoke run:
it does not meet the repetition counts below and says so in the output, ``"quick": true``).

Measured, on arcadia:

- full-route solve at the default grid: ``planner.solve()`` from the start with every stage
  recomputed (``planner._valid_from`` reset before each solve), median / p90 / max over
  ``FULL_SOLVES`` solves after a warm-up. Two clocks: the planner's ``solve_time_s``
  (backward pass) and the wall time of the whole ``solve()`` call (with the re-simulation and
  the constraint check of the plan). The constructor (tables) is timed apart.
- memory: Python-side peak of constructor + solve with ``tracemalloc`` (numpy reports its
  buffers to it), the process peak RSS (``ru_maxrss``) before and after, and the value
  function size ``grid_info["value_function_mb"]``. Measured first, on a fresh process after
  a JIT warm-up on a coarse grid, so the RSS delta is that of the default planner alone.
- scaling: one axis at a time around the default grid, ds in {5, 10, 20} m,
  dv in {0.1, 0.2, 0.5} m/s, dt in {0.1, 0.25, 0.5} s.
- mid-route re-solve: solve from the start, take the planned state about 400 m in, reveal a
  green onset 3 s later than nominal for the next signal's upcoming cycle (a
  ``SignalForecast`` with ``known_onsets_s``) and re-solve from that state on the same planner;
  only the re-solve is timed, after a fresh full solve each repetition.

- cold: constructor + first solve of a new planner, on a corridor new to the process and on a
  known one (the stage tables are remembered per corridor).
- corridors: the first ``--corridors`` (12) corridors of ``bench_corridors.py``: constructor +
  first solve of a new planner on each (median and sum) and its full solve (least of 3, median).

Targets ([speed], benchmarks/README.md): median full solve <= 50 ms, re-solve <= 3 ms, constructor
+ first solve <= 150 ms, memory <= 150 MB.
Times are wall clock (``time.perf_counter``) on whatever machine runs it; shared CPUs make
the tail noisy.
"""

from __future__ import annotations

import argparse
import gc
import math
import resource
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

from ecoacc.config.scenario import Scenario, load_scenario
from ecoacc.models.signals import SignalForecast
from ecoacc.planning import grid as grid_module
from ecoacc.planning.dp import EcoPlanner, PlannerState, PlanResult

sys.path.insert(0, str(Path(__file__).resolve().parent))
from calibration import calibrate, machine, write_result  # noqa: E402

SCENARIO = "arcadia"
TARGETS = {"full_solve_median_ms": 50.0, "resolve_median_ms": 3.0, "memory_mb": 150.0, "cold_together_ms": 150.0}
FULL_SOLVES = 20  # [-] timed full solves (>= 15)
RESOLVES = 20  # [-] timed mid-route re-solves (>= 15)
SCALING_SOLVES = 5  # [-] timed solves per scaling point
CONSTRUCTIONS = 3  # [-] timed constructor calls
QUICK_REPS = 3  # [-] repetitions of everything with --quick
CORRIDORS = 12  # [-] benchmark corridors timed (--corridors)
CORRIDOR_SOLVES = 3  # [-] full solves per corridor, the least kept
CORRIDOR_SEED = 7  # [-] bench_corridors.py's default seed
RESOLVE_AT_M = 400.0  # [m] where the mid-route state is taken from the plan
ONSET_DELAY_S = 3.0  # [s] revealed green onset minus the nominal one
WARMUP_GRID = {"ds_m": 20.0, "dv_mps": 0.5, "dt_s": 0.5}  # coarse: compiles, allocates little
SCALING = {"ds_m": (5.0, 10.0, 20.0), "dv_mps": (0.1, 0.2, 0.5), "dt_s": (0.1, 0.25, 0.5)}
MS_PER_S = 1000.0  # [ms/s]
BYTES_PER_MB = 1e6  # [B/MB]


def _maxrss_mb() -> float:
    """Peak resident set size of this process so far [MB] (ru_maxrss: KiB on Linux, B on macOS)."""
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / BYTES_PER_MB if sys.platform == "darwin" else rss * 1024 / BYTES_PER_MB


def _stats_ms(times_s: list[float]) -> dict[str, float]:
    ms = np.asarray(times_s) * MS_PER_S
    return {
        "n": int(len(ms)),
        "median_ms": float(np.median(ms)),
        "p90_ms": float(np.percentile(ms, 90)),
        "max_ms": float(ms.max()),
        "min_ms": float(ms.min()),
    }


def _full_solve(planner: EcoPlanner) -> tuple[PlanResult, float]:
    """A solve from the start with every stage recomputed; returns the result and its wall time."""
    planner._valid_from = 10**9  # invalidate every stored stage
    if planner._fastest is not None:  # the time budget's fastest pass too
        planner._fastest._valid_from = 10**9
    t0 = time.perf_counter()
    res = planner.solve()
    return res, time.perf_counter() - t0


def measure_memory(sc: Scenario) -> dict:
    """Peak memory of building the default planner and solving once (after a JIT warm-up)."""
    EcoPlanner(sc.with_eco(**WARMUP_GRID)).solve()  # compile / load the kernels
    gc.collect()
    rss_before = _maxrss_mb()
    tracemalloc.start()
    planner = EcoPlanner(sc)
    res = planner.solve()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_after = _maxrss_mb()
    return {
        "tracemalloc_peak_mb": peak / BYTES_PER_MB,
        "rss_peak_before_mb": rss_before,
        "rss_peak_after_mb": rss_after,
        "rss_peak_delta_mb": rss_after - rss_before,
        "value_function_mb": float(res.grid_info["value_function_mb"]),
        "grid": res.grid_info,
        "meets_target": bool(peak / BYTES_PER_MB <= TARGETS["memory_mb"]),
        "meets_target_rss_delta": bool(rss_after - rss_before <= TARGETS["memory_mb"]),
    }


def measure_full(sc: Scenario, n_solves: int, n_ctor: int) -> dict:
    ctor = []
    for _ in range(n_ctor):
        t0 = time.perf_counter()
        planner = EcoPlanner(sc)
        ctor.append(time.perf_counter() - t0)
    res, _ = _full_solve(planner)  # warm-up
    if not res.feasible:
        raise RuntimeError(f"the benchmark plan should be feasible: {res.message}")
    internal, wall = [], []
    for _ in range(n_solves):
        res, t = _full_solve(planner)
        internal.append(res.solve_time_s)
        wall.append(t)
    med = float(np.median(internal)) * MS_PER_S
    return {
        "solve_time_s": _stats_ms(internal),
        "solve_call_wall": _stats_ms(wall),
        "constructor": _stats_ms(ctor),
        "computed_stages": res.computed_stages,
        "reused_stages": res.reused_stages,
        "travel_time_s": res.travel_time_s,
        "wheel_energy_kwh": res.wheel_energy_kwh,
        "feasible": res.feasible,
        "meets_target": bool(med <= TARGETS["full_solve_median_ms"]),
    }


def measure_cold(sc: Scenario, n_reps: int) -> dict:
    """Constructor + first solve of a new planner (kernels loaded): on a corridor no planner of
    this process has seen (the stage tables' memo cleared first) and on one it has (the next
    trip of a campaign, the next seed of a comparison)."""
    out = {}
    for name, clear in (("new_corridor", True), ("known_corridor", False)):
        ctor, first = [], []
        for _ in range(n_reps):
            if clear:
                grid_module._GEOMETRY_MEMO.clear()
            gc.collect()
            t0 = time.perf_counter()
            planner = EcoPlanner(sc)
            t1 = time.perf_counter()
            planner.solve()
            t2 = time.perf_counter()
            ctor.append(t1 - t0)
            first.append(t2 - t1)
            del planner
        total = [a + b for a, b in zip(ctor, first, strict=True)]
        out[name] = {"constructor": _stats_ms(ctor), "first_solve": _stats_ms(first), "together": _stats_ms(total)}
    out["meets_target"] = bool(out["known_corridor"]["together"]["median_ms"] <= TARGETS["cold_together_ms"])
    return out


def measure_corridors(sc: Scenario, count: int, n_solves: int) -> dict:
    """The first ``count`` corridors of ``bench_corridors.py`` (its seed): constructor + first
    solve of a new planner on each, and its full solve (every stage of both passes recomputed),
    the least of ``n_solves``."""
    from ecoacc.experiments.corridors import corridor_set

    first, full, rows = [], [], []
    for c in corridor_set(sc, count, CORRIDOR_SEED):
        c = c.with_eco(trade_off=sc.eco.trade_off)
        gc.collect()
        t0 = time.perf_counter()
        planner = EcoPlanner(c)
        res = planner.solve()
        first.append(time.perf_counter() - t0)
        best = min(_full_solve(planner)[1] for _ in range(n_solves))
        full.append(best)
        rows.append({"corridor": c.name, "length_m": c.road.length_m, "signals": len(c.signals),
                     "first_ms": first[-1] * MS_PER_S, "full_solve_ms": best * MS_PER_S, "feasible": res.feasible})
    return {"count": count, "seed": CORRIDOR_SEED, "first_solve": _stats_ms(first),
            "first_solve_total_s": float(sum(first)), "full_solve": _stats_ms(full), "rows": rows}


def measure_scaling(sc: Scenario, n_solves: int) -> dict:
    table: dict[str, list[dict]] = {}
    for axis, values in SCALING.items():
        rows = []
        for value in values:
            planner = EcoPlanner(sc.with_eco(**{axis: value}))
            res, _ = _full_solve(planner)  # warm-up
            internal, wall = [], []
            for _ in range(n_solves):
                res, t = _full_solve(planner)
                internal.append(res.solve_time_s)
                wall.append(t)
            rows.append(
                {
                    axis: value,
                    "median_ms": float(np.median(internal)) * MS_PER_S,
                    "max_ms": float(np.max(internal)) * MS_PER_S,
                    "wall_median_ms": float(np.median(wall)) * MS_PER_S,
                    "n": n_solves,
                    "n_stages": res.grid_info["n_stages"],
                    "n_speeds": res.grid_info["n_speeds"],
                    "n_times": res.grid_info["n_times"],
                    "value_function_mb": res.grid_info["value_function_mb"],
                    "feasible": res.feasible,
                    "travel_time_s": res.travel_time_s,
                    "wheel_energy_kwh": res.wheel_energy_kwh,
                }
            )
            del planner, res
            gc.collect()
        table[axis] = rows
    return table


def _resolve_inputs(
    sc: Scenario, first: PlanResult
) -> tuple[PlannerState, list[SignalForecast], dict]:
    tr = first.trajectory
    i = int(np.searchsorted(tr.s_m, RESOLVE_AT_M))
    state = PlannerState(float(tr.s_m[i]), float(tr.v_mps[i]), float(tr.t_s[i]))
    nxt = next(k for k, s in enumerate(sc.signals) if s.position_m > state.s_m)
    sig = sc.signals[nxt]
    n = math.floor((state.t_s - sig.offset_s) / sig.cycle_s) + 1  # upcoming cycle
    onset = sig.offset_s + n * sig.cycle_s + ONSET_DELAY_S
    fcs = [SignalForecast(s) for s in sc.signals]
    fcs[nxt] = SignalForecast(sig, known_onsets_s=((n, onset),))
    info = {
        "state": {"s_m": state.s_m, "v_mps": state.v_mps, "t_s": state.t_s},
        "signal_index": nxt,
        "cycle_index": n,
        "known_onset_s": onset,
    }
    return state, fcs, info


def measure_resolve(sc: Scenario, n_reps: int) -> dict:
    planner = EcoPlanner(sc)
    first, _ = _full_solve(planner)
    state, fcs, info = _resolve_inputs(sc, first)
    planner.solve(state, fcs)  # warm-up
    internal, wall, reused, computed = [], [], set(), set()
    for _ in range(n_reps):
        _full_solve(planner)
        t0 = time.perf_counter()
        res = planner.solve(state, fcs)
        wall.append(time.perf_counter() - t0)
        internal.append(res.solve_time_s)
        reused.add(res.reused_stages)
        computed.add(res.computed_stages)
    # a fresh planner with the same time budget's deadline (one of its own would set the deadline
    # from this state) must find the same plan
    fresh_planner = EcoPlanner(sc)
    fresh_planner._budget_deadline_s = planner._budget_deadline_s
    fresh = fresh_planner.solve(state, fcs)
    med = float(np.median(internal)) * MS_PER_S
    return {
        **info,
        "solve_time_s": _stats_ms(internal),
        "solve_call_wall": _stats_ms(wall),
        "reused_stages": sorted(reused),
        "computed_stages": sorted(computed),
        "feasible": res.feasible,
        "same_plan_as_fresh_planner": bool(
            np.allclose(res.trajectory.v_mps, fresh.trajectory.v_mps, atol=1e-9)
            and np.allclose(res.trajectory.t_s, fresh.trajectory.t_s, atol=1e-6)
        ),
        "meets_target": bool(med <= TARGETS["resolve_median_ms"]),
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help=f"{QUICK_REPS} repetitions of everything")
    ap.add_argument("--trade-off", default="time-budget", choices=("time-budget", "lambda"),
                    help="eco.trade_off (default time-budget: a fastest pass and the energy pass per solve)")
    ap.add_argument("--corridors", type=int, default=CORRIDORS,
                    help=f"time the first N corridors of bench_corridors.py too (default {CORRIDORS}; 0: none)")
    args = ap.parse_args(argv)
    reps = QUICK_REPS if args.quick else None
    sc = load_scenario(SCENARIO).with_eco(trade_off=args.trade_off)
    cal0 = calibrate()
    t0 = time.perf_counter()
    out: dict = {"scenario": SCENARIO, "trade_off": args.trade_off, "quick": bool(args.quick), "targets": TARGETS}
    out["memory"] = measure_memory(sc)  # first: the RSS peak is process-wide
    out["full_solve"] = measure_full(sc, reps or FULL_SOLVES, reps or CONSTRUCTIONS)
    out["resolve"] = measure_resolve(sc, reps or RESOLVES)
    out["cold"] = measure_cold(sc, reps or CONSTRUCTIONS)
    out["scaling"] = measure_scaling(sc, reps or SCALING_SOLVES)
    if args.corridors > 0:
        out["corridors"] = measure_corridors(sc, args.corridors, reps or CORRIDOR_SOLVES)
    out["meets"] = {
        "full_solve": out["full_solve"]["meets_target"],
        "resolve": out["resolve"]["meets_target"],
        "memory": out["memory"]["meets_target"],
        "cold": out["cold"]["meets_target"],
    }
    out["machine"] = machine()
    out["calibration"] = {"before": cal0, "after": calibrate()}
    out["wall_s"] = time.perf_counter() - t0
    write_result("planner.json" if args.trade_off == "time-budget" else "planner_lambda.json", out)
    return out


if __name__ == "__main__":
    main()
