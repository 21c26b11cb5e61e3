"""One BLAS thread in the processes ecoacc runs: faster, steadier and the same on every machine.

The controller's linear algebra is small (the ACC's condensed QP: 123 x 41 matrices; the planner
is numba and uses no BLAS), too small for threads to pay. OpenBLAS, which numpy's and scipy's
wheels ship, still splits such a product over every core and then keeps its worker threads
spinning for a while after each call. Measured on a 2-core machine (``ecoacc campaign --runs
60 --seed 2019``):

- with its default threads: 65.5 s of wall time and 124 s of CPU; with one thread 48.9 s and
  91 s (1.34x the throughput: two workers' spinning threads took each other's cores);
- the ACC's closed-loop solve (``benchmarks/bench_mpc.py``), max 4.9-7.4 ms with the default
  threads and 2.0-2.7 ms with one, median 0.37-0.66 ms either way;
- the calibration workload of ``benchmarks/calibration.py`` (numpy products of the same kind)
  reads twice as slow with the default threads on this host;
- the results differ in the last bits (a minimum gap of 4.013104288555496 m against
  4.0131042885553825 m): a threaded product sums in another order, and how many threads
  OpenBLAS uses depends on the machine's core count. One thread makes a run's numbers the same
  on every machine.

:func:`limit_blas_threads` sets one thread for the libraries loaded so far (through
``threadpoolctl``) and, through the environment, for those loaded later and for child
processes. The ``ecoacc`` command calls it first, and so do the workers of sweeps and campaigns
(local pool and Dask), the SIL nodes and the test suite; importing ecoacc as a library changes
nothing (call it yourself for the same numbers as the command). A user who sets
``OPENBLAS_NUM_THREADS`` (or ``MKL_NUM_THREADS``) keeps their setting.
"""

from __future__ import annotations

import os

#: The environment variables that size the BLAS thread pools (OpenBLAS, MKL; OpenMP builds).
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
BLAS_THREADS = 1  # [-] threads per BLAS library in ecoacc's processes

_limited_in_pid: int | None = None


def user_blas_threads() -> str | None:
    """The BLAS thread setting the user made in the environment (before ecoacc set one), if any."""
    if os.environ.get("ECOACC_BLAS_THREADS_SET") == "1":
        return None
    for name in BLAS_THREAD_VARIABLES:
        if os.environ.get(name):
            return f"{name}={os.environ[name]}"
    return None


def limit_blas_threads() -> bool:
    """One BLAS thread in this process and its children, unless the user chose otherwise.

    Returns True when the limit is in force (set now or earlier in this process), False when the
    user's own ``OPENBLAS_NUM_THREADS`` / ``MKL_NUM_THREADS`` is kept. Cheap after the first call
    in a process.
    """
    global _limited_in_pid
    if _limited_in_pid == os.getpid():
        return True
    if user_blas_threads() is not None:
        return False
    for name in BLAS_THREAD_VARIABLES:
        os.environ[name] = str(BLAS_THREADS)  # libraries loaded from now on, and child processes
    os.environ["ECOACC_BLAS_THREADS_SET"] = "1"  # ours, not the user's: children limit themselves too
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=BLAS_THREADS, user_api="blas")  # those loaded already
    _limited_in_pid = os.getpid()
    return True


def blas_threads_in_use() -> list[dict]:
    """``threadpoolctl``'s view of the BLAS libraries loaded in this process (API, threads, file)."""
    from threadpoolctl import threadpool_info

    return [{"api": i.get("internal_api"), "num_threads": i.get("num_threads"),
             "library": os.path.basename(i.get("filepath", ""))}
            for i in threadpool_info() if i.get("user_api") == "blas"]
