"""Progress bars, collected warnings and ``--quiet``/``--verbose`` (``ecoacc.progress``,
``ecoacc.cli.logs``)."""

from __future__ import annotations

import io
import json
import logging
import subprocess
import sys
from pathlib import Path

import pytest

from ecoacc import progress as pg


class _Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_a_bar_off_a_terminal_prints_a_line_per_period_with_the_eta_of_the_rate_so_far(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(pg.time, "perf_counter", clock)
    out = io.StringIO()  # not a terminal
    bar = pg.ProgressBar(10, desc="campaign", unit="runs", initial=2, stream=out)
    lines = []
    for k in range(8):  # 8 runs of 3 s each; 2 were done before (a resumed campaign)
        clock.t += 3.0
        bar.update(note=f"run{k}")
        lines = out.getvalue().splitlines()
    bar.close()
    # oracle: a line at the first run, then at most one per LINE_PERIOD_S (10 s: every 4th run
    # of 3 s), and the last one at 10/10
    assert len(lines) == 1 + 1 + 1  # t = 3 s, 15 s, and the end at 24 s
    assert lines[0] == "campaign: 3/10 runs (30 %), 0:03 elapsed, ETA 0:21; run0"
    # ETA = 3 s per run done here x 7 runs left = 21 s (the 2 resumed runs set no rate)
    assert lines[1].startswith("campaign: 7/10 runs (70 %), 0:15 elapsed, ETA 0:09")
    assert lines[-1] == "campaign: 10/10 runs (100 %), 0:24 elapsed; run7"


def test_quiet_prints_nothing_and_a_quantity_bar_counts_what_it_is_set_to(monkeypatch):
    out = io.StringIO()
    bar = pg.ProgressBar(1200.0, desc="eco-acc", unit="m", stream=out, enabled=False)
    bar.set(600.0)
    bar.set(1200.0)
    assert out.getvalue() == "" and bar.n == 1200.0
    shown = pg.ProgressBar(1200.0, desc="eco-acc", unit="m", stream=out)
    shown.set(1200.0)
    assert out.getvalue().startswith("eco-acc: 1200/1200 m (100 %)")


def test_collected_warnings_are_counted_by_kind_and_written_to_the_log(tmp_path):
    log = logging.getLogger("ecoacc.test_progress")
    collector = pg.WarningCollector()
    log.addHandler(collector)
    try:
        for t in (1.0, 2.5, 9.0):
            log.warning("ACC fallback at t=%.1f s: %s (%s) -> %s", t, "infeasible", "qp", "braking")
        log.warning("campaign: %s is broken; the run is done again", "x.json")
        log.info("not a warning")
    finally:
        log.removeHandler(collector)
    assert collector.kinds == {"ACC fallback": 3, "campaign": 1}
    path = collector.write(tmp_path / "ecoacc.log")
    text = path.read_text("utf-8").splitlines()
    assert len(text) == 4 and text[0] == ("WARNING ecoacc.test_progress: ACC fallback at t=1.0 s: "
                                          "infeasible (qp) -> braking")
    assert collector.summary_line(path) == f"4 warnings (ACC fallback x3, campaign x1); all in {path}"
    assert pg.WarningCollector().summary_line(None) is None


def test_warnings_caught_in_a_worker_are_collected_again_in_the_parent():
    with pg.capture_warnings() as caught:
        logging.getLogger("ecoacc.control.controller").warning("ACC fallback at t=%.1f s: %s", 3.0, "x")
    assert caught == [{"logger": "ecoacc.control.controller", "kind": "ACC fallback",
                       "message": "ACC fallback at t=3.0 s: x"}]
    collector = pg.WarningCollector()
    root = logging.getLogger("ecoacc")
    root.addHandler(collector)
    try:
        pg.forward_warnings(caught, "run000001")
    finally:
        root.removeHandler(collector)
    assert collector.kinds == {"ACC fallback": 1}
    assert collector.lines == ["WARNING ecoacc.control.controller: ACC fallback at t=3.0 s: x [run000001]"]


@pytest.fixture(scope="module")
def campaign_with_faults(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """Six campaign runs whose drawn solver faults make the ACC fall back (seed 3)."""
    out = tmp_path_factory.mktemp("camp") / "c"
    proc = subprocess.run([sys.executable, "-m", "ecoacc", "campaign", "--runs", "6", "--seed", "3",
                           "--workers", "2", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_a_campaign_prints_one_summary_line_and_logs_every_warning_its_runs_logged(campaign_with_faults):
    out, proc = campaign_with_faults
    # oracle: the warnings each run's record carries (caught in its worker)
    per_run = [json.loads(p.read_text("utf-8")).get("warnings", []) for p in sorted((out / "runs").glob("*.json"))]
    n = sum(len(w) for w in per_run)
    assert n > 0, "the drawn faults of seed 3 make the ACC fall back"
    log_lines = (out / "ecoacc.log").read_text("utf-8").splitlines()
    assert len(log_lines) == n
    assert "ACC fallback at t=" not in proc.stderr  # none printed between progress lines
    summary = [line for line in proc.stderr.splitlines() if line.startswith("ecoacc: ")]
    assert summary == [f"ecoacc: {n} warnings (ACC fallback x{n}); all in {out / 'ecoacc.log'}"]
    progress = [line for line in proc.stderr.splitlines() if line.startswith("campaign: ")]
    assert progress and progress[-1].startswith("campaign: 6/6 runs (100 %)")


def test_verbose_prints_each_warning_and_quiet_prints_nothing(tmp_path):
    path = tmp_path / "short.toml"
    path.write_text('extends = "arcadia"\n[road]\nlength_m = 300.0\nspeed_limit_mps = 15.0\n'
                    "[[signals]]\nposition_m = 200.0\ncycle_s = 60.0\nred_s = 25.0\nyellow_s = 4.0\n", "utf-8")
    base = [sys.executable, "-m", "ecoacc", "run", str(path), "--traffic", "none", "--controller", "acc-only"]
    quiet = subprocess.run([*base, "--quiet"], capture_output=True, text=True, timeout=120)
    assert quiet.returncode == 0 and quiet.stderr == "", quiet.stderr
    verbose = subprocess.run([*base, "--verbose"], capture_output=True, text=True, timeout=120)
    assert verbose.returncode == 0 and "acc-only on short: " in verbose.stderr
    both = subprocess.run([*base, "--quiet", "--verbose"], capture_output=True, text=True, timeout=120)
    assert both.returncode == 2 and "not allowed with argument" in both.stderr


def test_a_few_warnings_are_printed_whole_and_many_are_summarised(tmp_path):
    log = logging.getLogger("ecoacc.test_progress")
    few, many = pg.WarningCollector(), pg.WarningCollector()
    log.addHandler(few)
    for k in range(2):
        log.warning("small sample: %s: only %d cycles", "a.csv", 19 + k)
    log.removeHandler(few)
    assert few.closing_lines(None) == ["warning: small sample: a.csv: only 19 cycles",
                                       "warning: small sample: a.csv: only 20 cycles"]
    assert few.kinds == {"small sample": 2}
    log.addHandler(many)
    for k in range(4):
        log.warning("%s: %s", "x", k)  # no words in the template: its kind is "other"
    log.removeHandler(many)
    assert many.closing_lines(tmp_path / "ecoacc.log") == [
        f"4 warnings (other x4); all in {tmp_path / 'ecoacc.log'}"]
