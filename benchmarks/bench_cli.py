"""Benchmark: whole-process wall time of the commands a user types, from a fresh interpreter.

Run: ``python benchmarks/bench_cli.py [--reps N] [--sumo]``. Prints JSON and writes
``benchmarks/results/cli.json``.

Each command runs ``--reps`` times (default 3) as a new process (``python -m ecoacc ...``, so
imports, numba's cached kernels and the planner's first solve are all counted), after one
untimed run that fills the caches (numba's on-disk kernels, the OS page cache). Reported: the
median and the largest wall time per command, beside the calibration workload of this process.

Targets ([speed]): ``run arcadia --controller acc-only`` <= 1.5 s, ``run arcadia --controller
eco-acc`` <= 2.5 s, ``run arcadia --traffic sumo`` (eco-acc) <= 4 s.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from calibration import calibrate, machine, write_result  # noqa: E402

COMMANDS = {
    "help": ["--help"],
    "run_acc_only": ["run", "arcadia", "--controller", "acc-only"],
    "run_eco_acc": ["run", "arcadia", "--controller", "eco-acc"],
}
SUMO_COMMANDS = {"run_sumo_eco_acc": ["run", "arcadia", "--traffic", "sumo", "--controller", "eco-acc"]}
TARGETS_S = {"run_acc_only": 1.5, "run_eco_acc": 2.5, "run_sumo_eco_acc": 4.0}


def _time(argv: list[str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "ecoacc", *argv], capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"ecoacc {' '.join(argv)} failed ({proc.returncode}): {proc.stderr[-500:]}")
    return wall


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reps", type=int, default=3, help="timed runs per command (default 3)")
    ap.add_argument("--sumo", action="store_true", help="also the SUMO trip (needs the sumo extra)")
    args = ap.parse_args(argv)
    commands = dict(COMMANDS, **(SUMO_COMMANDS if args.sumo else {}))
    cal = calibrate()
    out: dict = {"commands": {}, "targets_s": {k: v for k, v in TARGETS_S.items() if k in commands}}
    for name, cmd in commands.items():
        _time(cmd)  # untimed: caches
        walls = [_time(cmd) for _ in range(args.reps)]
        out["commands"][name] = {"argv": cmd, "median_s": statistics.median(walls), "max_s": max(walls),
                                 "runs_s": walls}
    out["meets"] = {k: out["commands"][k]["median_s"] <= v for k, v in out["targets_s"].items()}
    out["calibration"] = cal
    out["per_calibration"] = {k: v["median_s"] * 1000.0 / cal["calibration_ms"] for k, v in out["commands"].items()}
    out["machine"] = machine()
    write_result("cli.json", out)
    return out


if __name__ == "__main__":
    main()
