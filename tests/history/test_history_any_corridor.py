"""``ecoacc history simulate`` on a corridor that is not the shipped one: SUMO runs the network
built for the scenario, and the logged green onsets are the scenario's programs."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.history.atspm import DEFAULT_START, EVENT_BEGIN_GREEN, MAIN_PHASE, read_atspm
from ecoacc.history.run import run_history

pytestmark = pytest.mark.sumo

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "my_corridor.toml"
HOURS = 0.05  # 180 s: two or three cycles of each signal


def test_the_logged_green_onsets_are_the_programs_of_the_scenario(tmp_path, monkeypatch):
    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path / "cache"))
    sc = load_scenario(EXAMPLE)  # 3 signals at 300/700/1050 m: not the shipped 8-signal network
    logs = run_history(sc, HOURS, 0, tmp_path / "out", signals="fixed")
    assert len(logs) == len(sc.signals) == 3
    end_s = HOURS * 3600.0
    for path, sig in zip(sorted((tmp_path / "out").glob("signal_*.csv")), sc.signals, strict=True):
        log = read_atspm(path)
        origin_s = (DEFAULT_START - log.start).total_seconds()  # SUMO's t = 0 in the log's clock
        got = [round(t - origin_s, 1) for t in log.select(EVENT_BEGIN_GREEN, MAIN_PHASE)]
        # oracle: the sheet, green onsets at offset + n cycle strictly after t = 0
        n0 = math.floor(-sig.offset_s / sig.cycle_s) + 1
        want = [round(sig.offset_s + n * sig.cycle_s, 1) for n in range(n0, 100)
                if 0.0 < sig.offset_s + n * sig.cycle_s < end_s]
        assert got == want, (sig.position_m, got, want)
