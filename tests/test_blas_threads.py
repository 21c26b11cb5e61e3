"""One BLAS thread in the processes ecoacc runs (ecoacc.blas_threads): in a fresh process (numpy's
and scipy's OpenBLAS, loaded before and after the call), its children, the pool's workers; a
user's own setting kept."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

from ecoacc.blas_threads import BLAS_THREAD_VARIABLES, blas_threads_in_use
from ecoacc.experiments.executor import run_local

PROBE = """
import json, sys
import numpy  # its OpenBLAS is loaded before the call
from ecoacc.blas_threads import blas_threads_in_use, limit_blas_threads
default = blas_threads_in_use()
in_force = limit_blas_threads()
import scipy.linalg  # scipy's own OpenBLAS is loaded after it
import subprocess
child = subprocess.run([sys.executable, "-c", "import numpy, scipy.linalg, json;"
                        "from ecoacc.blas_threads import blas_threads_in_use;"
                        "print(json.dumps(blas_threads_in_use()))"],
                       capture_output=True, text=True, check=True).stdout
print(json.dumps({"default": default, "in_force": in_force, "after": blas_threads_in_use(),
                  "child": json.loads(child)}))
"""


def _probe(**env) -> dict:
    # as a user's shell would be (Dask's nanny, for one, sets OMP_NUM_THREADS=1, which OpenBLAS reads too)
    unset = (*BLAS_THREAD_VARIABLES, "ECOACC_BLAS_THREADS_SET", "OMP_NUM_THREADS", "GOTO_NUM_THREADS")
    clean = {k: v for k, v in os.environ.items() if k not in unset}
    out = subprocess.run([sys.executable, "-c", PROBE], env={**clean, **env}, capture_output=True, text=True,
                         check=True, timeout=120)
    return json.loads(out.stdout)


def _threads(libs: list[dict]) -> set[int]:
    return {lib["num_threads"] for lib in libs}


def test_a_fresh_process_and_its_children_get_one_blas_thread():
    r = _probe()
    assert r["in_force"] is True
    assert len(r["after"]) >= 2, r["after"]  # numpy's and scipy's OpenBLAS (two copies in the wheels)
    assert _threads(r["after"]) == {1}, r
    assert r["child"] and _threads(r["child"]) == {1}, r["child"]
    # the default it replaces: one thread per core (the reason for the module)
    if (os.cpu_count() or 1) > 1:
        assert max(_threads(r["default"])) > 1, r["default"]


def test_a_users_own_blas_setting_is_kept():
    r = _probe(OPENBLAS_NUM_THREADS="2")
    assert r["in_force"] is False
    assert _threads(r["after"]) == {2} and _threads(r["child"]) == {2}, r


@dataclasses.dataclass(frozen=True)
class _BlasJob:
    key: str = "blas"
    needs_own_process: bool = False

    def run(self, context):
        import scipy.linalg  # noqa: F401 - scipy's OpenBLAS too

        return {"key": self.key, "blas": blas_threads_in_use()}

    def error_record(self, message):
        return {"key": self.key, "error": message}


def test_sweep_and_campaign_workers_run_one_blas_thread(monkeypatch):
    # the parent as a user's process would be: no limit of its own
    for name in (*BLAS_THREAD_VARIABLES, "ECOACC_BLAS_THREADS_SET"):
        monkeypatch.delenv(name, raising=False)
    records = []
    run_local([_BlasJob()], None, workers=1, on_done=records.append)
    assert records and "error" not in records[0], records
    assert len(records[0]["blas"]) >= 2 and _threads(records[0]["blas"]) == {1}, records
