"""Closed-loop benchmark: wall time of a full arcadia trip per controller, and MPC solve times.

Run: ``python benchmarks/bench_loop.py [--traffic none|builtin] [--seeds N]``. Prints JSON and
writes ``benchmarks/results/loop.json``. Targets ([closed-loop]): a full 400 s arcadia trip in
<= 3 s of wall time on one core; MPC median <= 0.5 ms, p99 <= 2 ms, max <= 5 ms over >= 2000
closed-loop solves.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from ecoacc.config.scenario import load_scenario
from ecoacc.experiments.runs import run_one

RESULTS = Path(__file__).resolve().parent / "results"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--traffic", default="builtin", choices=("none", "builtin"))
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    sc = load_scenario("arcadia")
    run_one(sc, controller="eco-acc", traffic="none", seed=0)  # JIT warm-up (cached kernels load)
    out = {"machine": {"platform": platform.platform(), "python": platform.python_version(),
                       "cpus": os.cpu_count()}, "traffic": args.traffic, "controllers": {}}
    for ctrl in ("eco-acc", "acc-only", "eco-offline"):
        walls, plan = [], []
        for seed in range(args.seeds):
            t0 = time.perf_counter()
            res = run_one(sc, controller=ctrl, traffic=args.traffic, seed=seed)
            walls.append(time.perf_counter() - t0)
            s = res.summary.to_dict()
            plan.append(s["planner_solve_ms"]["median"])
            out["controllers"].setdefault(ctrl, {"runs": []})["runs"].append(
                {"seed": seed, "wall_s": walls[-1], "sim_time_s": s["travel_time_s"], "steps": s["steps"],
                 "mpc_solve_ms": s["mpc_solve_ms"], "planner_solve_ms": s["planner_solve_ms"],
                 "planner_solves": s["planner_solves"]})
        runs = out["controllers"][ctrl]["runs"]
        out["controllers"][ctrl]["wall_s"] = {"median": float(np.median(walls)), "max": float(np.max(walls))}
        out["controllers"][ctrl]["mpc_solve_ms_worst"] = {
            "median_of_medians": float(np.median([r["mpc_solve_ms"]["median"] for r in runs])),
            "p99_max": float(np.max([r["mpc_solve_ms"]["p99"] for r in runs])),
            "max": float(np.max([r["mpc_solve_ms"]["max"] for r in runs])),
            "solves": int(sum(r["steps"] for r in runs)),
        }
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "loop.json").write_text(json.dumps(out, indent=2))
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
