"""Running many independent jobs: a local pool of spawned processes, or a Dask cluster.

Sweeps (:mod:`ecoacc.experiments.sweep`) and reliability campaigns
(:mod:`ecoacc.reliability.campaign`) hand this module a list of :class:`Job` objects and a
shared ``context`` (the sweep's scenario; nothing for a campaign, whose jobs carry their own
scenario), and get one record per job back through ``on_done``, in completion order, in the
submitting process (which writes it).

- :func:`run_local`: a :class:`concurrent.futures.ProcessPoolExecutor` in the ``spawn`` context
  (safe with numba, threads and libsumo), at most ``workers`` jobs in flight. Processes are
  recycled after every job when any job ``needs_own_process`` (libsumo holds one simulation
  per process). A job whose worker process dies is run again, in a fresh pool, up to
  :data:`MAX_ATTEMPTS` times; then its :meth:`Job.error_record` is reported.
- :func:`run_dask`: the same on a Dask cluster (``scheduler``: a ``tcp://`` address, a
  :class:`distributed.Client` or a cluster object; ``pip install 'ecoacc[cluster]'``), the
  context scattered once, :data:`MAX_ATTEMPTS` tries per job.

A job's :meth:`Job.run` must never raise for a failing run (it records the failure); it runs in a
worker process, so a job must pickle (a frozen dataclass of plain values does).
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol, runtime_checkable

from ecoacc.blas_threads import limit_blas_threads
from ecoacc.errors import ConfigError
from ecoacc.progress import capture_warnings

MAX_ATTEMPTS = 3  # a job whose worker process dies this often is reported as an error

Record = dict[str, Any]
OnDone = Callable[[Record], None]


@runtime_checkable
class Job(Protocol):
    """One unit of work of a sweep or a campaign."""

    @property
    def key(self) -> str:
        """Unique, file-name-safe id (the record's file is ``<key>.json``)."""
        ...

    @property
    def needs_own_process(self) -> bool:
        """The job holds a resource of which a process has one (a libsumo simulation)."""
        ...

    def run(self, context: Any) -> Record:
        """Do the work and return the record; never raises for a failing run."""
        ...

    def error_record(self, message: str) -> Record:
        """The record of a job that could not be run (its worker died every time)."""
        ...


WORKER_STOP_TIMEOUT_S = 5.0  # [s] an interrupted pool's workers get this long to end before SIGKILL


WARNINGS_KEY = "warnings"  # a record's warnings logged while its job ran (ecoacc.progress)


def _execute(job: Job, context: Any) -> Record:
    """Worker entry point (top level, so that it pickles). The warnings the job logs are not
    printed by the worker: they come back in the record (:data:`WARNINGS_KEY`) for the parent
    to collect (:func:`ecoacc.progress.forward_warnings`). Its BLAS runs on one thread
    (:mod:`ecoacc.blas_threads`), in a local pool's process and on a Dask worker alike."""
    limit_blas_threads()
    with capture_warnings() as caught:
        rec = job.run(context)
    if caught and isinstance(rec, dict):
        rec = {**rec, WARNINGS_KEY: caught}
    return rec


def run_local(jobs: Sequence[Job], context: Any, *, workers: int, on_done: OnDone) -> None:
    """Run ``jobs`` on spawned worker processes, at most ``workers`` at a time (module doc)."""
    if workers < 1:
        raise ConfigError("workers", workers, "an integer >= 1")
    recycle = any(job.needs_own_process for job in jobs)
    ctx = multiprocessing.get_context("spawn")
    queue = [(job, 0) for job in jobs]
    queue.reverse()  # pop() from the end keeps the given order
    while queue:
        before = set(multiprocessing.active_children())
        pool = cf.ProcessPoolExecutor(
            max_workers=workers, mp_context=ctx, max_tasks_per_child=1 if recycle else None
        )
        inflight: dict[cf.Future, tuple[Job, int]] = {}
        broken = False
        try:
            while queue or inflight:
                while queue and len(inflight) < workers and not broken:
                    job, n = queue.pop()
                    inflight[pool.submit(_execute, job, context)] = (job, n)
                if not inflight:
                    break
                finished, _ = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
                for fut in finished:
                    job, n = inflight.pop(fut)
                    try:
                        on_done(fut.result())
                    except cf.process.BrokenProcessPool as exc:
                        broken = True
                        if n + 1 >= MAX_ATTEMPTS:
                            on_done(job.error_record(f"worker process died ({exc})"))
                        else:
                            queue.append((job, n + 1))
                if broken and not inflight:
                    break  # a fresh pool for what is left
        except BaseException:  # interrupted (Ctrl-C, SIGTERM via the CLI): the workers end with us
            _stop_workers(pool, before)
            raise
        pool.shutdown(wait=True, cancel_futures=True)


def _stop_workers(pool: cf.ProcessPoolExecutor, before: set) -> None:
    """Cancel what is queued and terminate this pool's worker processes (those started after
    ``before``), so that no worker outlives an interrupted parent."""
    pool.shutdown(wait=False, cancel_futures=True)
    mine = [p for p in multiprocessing.active_children() if p not in before]
    for p in mine:
        p.terminate()
    for p in mine:
        p.join(timeout=WORKER_STOP_TIMEOUT_S)
        if p.is_alive():
            p.kill()


def dask_client(scheduler: Any) -> tuple[Any, bool]:
    """``(client, owned)`` for a scheduler address, client or cluster (owned: close it after)."""
    try:
        import distributed
    except ImportError:
        raise ConfigError(
            "scheduler",
            str(scheduler),
            "a Dask scheduler needs dask.distributed: pip install 'ecoacc[cluster]'",
        ) from None
    if isinstance(scheduler, distributed.Client):
        return scheduler, False
    if isinstance(scheduler, str):
        try:
            return distributed.Client(scheduler), True
        except (ValueError, OSError) as exc:  # a malformed address, or no scheduler there (a timeout is an OSError)
            raise ConfigError("scheduler", scheduler,
                              f"the address of a running Dask scheduler, e.g. tcp://host:8786 ({exc})") from None
    if hasattr(scheduler, "scheduler_address"):  # LocalCluster, SpecCluster, ...
        return distributed.Client(scheduler), True
    raise ConfigError(
        "scheduler",
        repr(scheduler),
        "a 'tcp://host:port' address, a distributed.Client or a cluster",
    )


def run_dask(jobs: Sequence[Job], context: Any, *, scheduler: Any, on_done: OnDone) -> None:
    """Run ``jobs`` on a Dask cluster; records come back to ``on_done`` here (module doc)."""
    import distributed

    client, own = dask_client(scheduler)
    try:
        shared = client.scatter(context, broadcast=True)
        futures = [
            client.submit(
                _execute,
                job,
                shared,
                key=f"ecoacc-{job.key}-{os.getpid()}-{time.time_ns()}",
                pure=False,
                retries=MAX_ATTEMPTS - 1,
            )
            for job in jobs
        ]
        by_future = dict(zip(futures, jobs, strict=True))
        for fut in distributed.as_completed(futures):
            job = by_future[fut]
            try:
                rec = fut.result()
            except Exception as exc:  # worker lost MAX_ATTEMPTS times, or similar
                rec = job.error_record(f"{type(exc).__name__}: {exc}")
            on_done(rec)
    finally:
        if own:
            client.close()


def run_jobs(jobs: Sequence[Job], context: Any, *, on_done: OnDone, scheduler: Any = None,
             workers: int | None = None) -> None:
    """:func:`run_dask` with a ``scheduler``, else :func:`run_local` (``workers`` default: the CPU count)."""
    if not jobs:
        return
    if scheduler is not None:
        run_dask(jobs, context, scheduler=scheduler, on_done=on_done)
    else:
        run_local(jobs, context, workers=workers if workers is not None else (os.cpu_count() or 1),
                  on_done=on_done)
