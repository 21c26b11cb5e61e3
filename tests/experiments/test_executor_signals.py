"""Workers end with their parent: SIGTERM to a command running a local pool leaves no process."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to list child processes")


def _children(pid: int) -> set[int]:
    out = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split() if (task / "children").exists() else []
        out.update(int(x) for x in text)
    return out


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.split(") ")[-1][0] != "Z"


def test_sigterm_stops_the_campaign_workers(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "ecoacc", "campaign", "--runs", "40", "--workers", "2",
                             "--out", str(tmp_path / "camp")], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 90.0
        kids: set[int] = set()
        while time.monotonic() < deadline and len(kids) < 2:  # the pool's two workers (+ tracker)
            kids = _children(proc.pid)
            time.sleep(0.2)
        assert len(kids) >= 2, "the pool did not start"
        time.sleep(1.0)
        kids = _children(proc.pid)
        os.kill(proc.pid, signal.SIGTERM)
        assert proc.wait(timeout=30) == 128 + signal.SIGTERM
        deadline = time.monotonic() + 15.0
        while time.monotonic() < deadline and any(_alive(k) for k in kids):
            time.sleep(0.2)
        assert not [k for k in kids if _alive(k)]
    finally:
        if proc.poll() is None:
            proc.kill()
