"""A fixed workload timed in the benchmark's own process, so that its times can be compared
across hosts and across periods of one noisy host.

``calibrate()`` times a fixed mix, median of ``CALIBRATION_REPS`` repetitions: a 160 x 160 dense
matrix product and Cholesky solve (numpy/BLAS, the kind of work of the QP and the DP tables)
and 20,000 iterations of a Python loop of float arithmetic (the interpreter, the kind of work
of the control loop). A benchmark reports its times beside ``calibration_ms`` and as ratios
``time / calibration_ms`` (``per_calibration``): a ratio that moves between two runs moved
because the code did, not because the host was busy or slower (to the extent that the load hit
both equally; a ratio is no licence to benchmark on a loaded machine).
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from ecoacc.blas_threads import blas_threads_in_use, limit_blas_threads

# the benchmarks measure what the ecoacc command runs: one BLAS thread (ecoacc.blas_threads);
# a user's OPENBLAS_NUM_THREADS is kept and recorded in machine()
limit_blas_threads()

RESULTS = Path(__file__).resolve().parent / "results"

CALIBRATION_REPS = 15  # [-] repetitions; the median is reported
MATRIX_SIZE = 160  # [-] order of the dense product and Cholesky solve
LOOP_ITERATIONS = 20_000  # [-] iterations of the pure-Python part
MS_PER_S = 1000.0  # [ms/s]


def _workload() -> float:
    rng = np.random.default_rng(2019)
    a = rng.standard_normal((MATRIX_SIZE, MATRIX_SIZE))
    spd = a @ a.T + MATRIX_SIZE * np.eye(MATRIX_SIZE)
    x = np.linalg.solve(np.linalg.cholesky(spd), rng.standard_normal(MATRIX_SIZE))
    acc = 0.0
    for i in range(LOOP_ITERATIONS):
        acc += (i % 7) * 0.5 - acc * 1e-4
    return float(x[0]) + acc


def calibrate(reps: int = CALIBRATION_REPS) -> dict:
    """The calibration figure: median wall time of the fixed workload [ms] and its spread."""
    _workload()  # warm-up: BLAS threads, caches
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        _workload()
        times.append((time.perf_counter() - t0) * MS_PER_S)
    times.sort()
    return {
        "calibration_ms": times[len(times) // 2],
        "calibration_min_ms": times[0],
        "calibration_max_ms": times[-1],
        "calibration_workload": f"{MATRIX_SIZE}x{MATRIX_SIZE} numpy product + Cholesky solve, "
                                f"{LOOP_ITERATIONS} Python float iterations; median of {reps}",
    }


def per_calibration(values_ms: dict, calibration_ms: float) -> dict:
    """Each time of ``values_ms`` (``name -> ms``) divided by the calibration figure."""
    return {k: (v / calibration_ms if isinstance(v, int | float) else v) for k, v in values_ms.items()}


def write_result(name: str, out: dict) -> Path:
    """Write ``out`` as ``benchmarks/results/<name>`` (JSON) and print it; returns the path."""
    path = RESULTS / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))
    return path


def machine() -> dict:
    """The host: platform, CPUs (and those usable by this process), Python, numpy and numba."""
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        usable = None
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": _version("numba"),
        "cpu_count": os.cpu_count(),
        "cpus_usable": usable,
        "load_average_1m": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "blas": blas_threads_in_use(),
    }


def _version(package: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(package)
    except Exception:  # noqa: BLE001 - not installed
        return None
