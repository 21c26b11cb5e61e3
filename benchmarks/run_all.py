"""Run the speed benchmarks one after another and write one JSON with all of them.

Run: ``python benchmarks/run_all.py [--quick] [--only NAME ...] [--out FILE]``.

Each benchmark runs in a process of its own (so none inherits another's warm caches), in the
order of ``BENCHMARKS``; its own JSON result is read back and stored under its name, with its
wall time and exit status. A calibration workload (``calibration.py``) is timed here before
and after the series: if the two differ by more than ``DRIFT_WARN`` the host's speed changed
during the run and the file says so (``calibration.drift``). Default output:
``benchmarks/results/all.json``.

``--quick`` passes each benchmark its smoke option where it has one (fewer repetitions); its
numbers are not for quoting. The long ones (the 2,000-run campaign, the corridor benchmark,
the sweep) are not in the series: run them by themselves (benchmarks/README.md).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
sys.path.insert(0, str(HERE))
from calibration import calibrate, machine  # noqa: E402

# name -> (script, extra args, quick args, result file)
BENCHMARKS = {
    "mpc": ("bench_mpc.py", [], [], "mpc.json"),
    "planner": ("bench_planner.py", [], ["--quick"], "planner.json"),
    "loop": ("bench_loop.py", ["--traffic", "builtin", "--seeds", "3"], ["--traffic", "builtin", "--seeds", "1"],
             "loop.json"),
    "cli": ("bench_cli.py", [], ["--reps", "1"], "cli.json"),
}
DRIFT_WARN = 0.15  # [-] relative change of the calibration figure that marks a drifting host


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smoke options (numbers not for quoting)")
    ap.add_argument("--only", nargs="+", choices=sorted(BENCHMARKS), metavar="NAME",
                    help="run only these (" + ", ".join(BENCHMARKS) + ")")
    ap.add_argument("--out", default=str(RESULTS / "all.json"), help="the combined JSON (default results/all.json)")
    args = ap.parse_args(argv)
    names = [n for n in BENCHMARKS if not args.only or n in args.only]
    cal0 = calibrate()
    out: dict = {"quick": args.quick, "benchmarks": {}}
    status = 0
    for name in names:
        script, extra, quick, result = BENCHMARKS[name]
        cmd = [sys.executable, str(HERE / script), *(quick if args.quick else extra)]
        print(f"run_all: {name}: {' '.join(cmd[1:])}", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        entry: dict = {"command": cmd[1:], "wall_s": time.perf_counter() - t0, "returncode": proc.returncode}
        if proc.returncode == 0 and (RESULTS / result).exists():
            entry["result"] = json.loads((RESULTS / result).read_text("utf-8"))
        else:
            entry["stderr_tail"] = proc.stderr[-2000:]
            status = 1
        out["benchmarks"][name] = entry
    cal1 = calibrate()
    drift = cal1["calibration_ms"] / cal0["calibration_ms"] - 1.0
    out["calibration"] = {"before": cal0, "after": cal1, "drift": drift, "drifting": abs(drift) > DRIFT_WARN}
    out["machine"] = machine()
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(f"run_all: wrote {path} ({len(names)} benchmarks, calibration drift {100 * drift:+.1f} %)", file=sys.stderr)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
