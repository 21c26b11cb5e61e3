"""Local worker processes share the CPUs: each one's numba kernels get ``cpu_count // workers``
threads, so that a pool of ``workers`` processes never runs more kernel threads than cores.

Oracle: the worker itself reports ``numba.get_num_threads()``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ecoacc.experiments.executor import run_local, worker_threads


@dataclass(frozen=True)
class _ThreadsJob:
    key: str
    needs_own_process: bool = False

    def run(self, context):
        import numba

        return {"key": self.key, "threads": numba.get_num_threads(), "pid": os.getpid()}

    def error_record(self, message):
        return {"key": self.key, "error": message}


def test_each_worker_gets_its_share_of_the_cores(monkeypatch):
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    records = []
    run_local([_ThreadsJob("a"), _ThreadsJob("b")], None, workers=2, on_done=records.append)
    assert len(records) == 2
    expected = max(1, (os.cpu_count() or 1) // 2)
    assert worker_threads(2) == expected and worker_threads(1) == (os.cpu_count() or 1)
    assert {r["threads"] for r in records} == {expected}
