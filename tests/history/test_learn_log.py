"""Learning a signal from a controller log: the real ``atspm`` sample and a synthetic oracle."""

from __future__ import annotations

import dataclasses
import logging
from datetime import datetime, timedelta
from pathlib import Path

import numpy as np
import pytest

from ecoacc.config.scenario import Pmf, load_scenario
from ecoacc.errors import ConfigError
from ecoacc.history.atspm import SignalLog, write_atspm
from ecoacc.history.learn_log import (
    MIN_CYCLES_WARN,
    learn_signal,
    scenario_with_learned_signal,
)
from ecoacc.history.readers import log_format, read_detector_channels, read_signal_log

atspm = pytest.importorskip("atspm")  # the [history] / [test] extras install it
DATA = Path(atspm.__file__).parent / "data"
RAW, CONFIG = DATA / "sample_raw_data.parquet", DATA / "sample_config.parquet"
DEVICE = 1136  # the sample's only controller
CYCLE_TOL_S = 1.0  # [s] the issue's target: median cycle within 1 s of the events' own
SPLIT_SUM_REL_TOL = 0.05  # [-] medians are not additive: median green + yellow + red vs median cycle


def _pandas_phase_events(phase: int):
    """The sample's events of ``phase`` read independently of ecoacc (pandas)."""
    pd = pytest.importorskip("pandas")
    df = pd.read_parquet(RAW)
    df = df[(df.DeviceId == DEVICE) & (df.Parameter == phase) & df.EventId.isin([1, 8, 10])]
    return df.sort_values("TimeStamp", kind="stable")


def _independent_cycles(phase: int) -> tuple[float, int]:
    """(median interval between consecutive green onsets, complete cycles) from pandas."""
    df = _pandas_phase_events(phase)
    greens = df[df.EventId == 1].TimeStamp.to_numpy()
    median_s = float(np.median(np.diff(greens) / np.timedelta64(1, "s")))
    # a complete cycle: the codes between two greens start with 8 then 10
    codes = df.EventId.to_numpy()
    starts = np.flatnonzero(codes == 1)
    n = sum(1 for a, b in zip(starts[:-1], starts[1:], strict=True)
            if list(codes[a + 1:b][:2]) == [8, 10])
    return median_s, n


@pytest.fixture(scope="module")
def real_log() -> SignalLog:
    return read_signal_log(RAW)


@pytest.mark.parametrize("phase", [2, 6])
def test_real_sample_cycle_split_and_counts_match_the_log(real_log, phase):
    channels = read_detector_channels(CONFIG, phase)
    learned = learn_signal(real_log, phase, channels)
    median_s, n_complete = _independent_cycles(phase)
    assert abs(learned.cycle_s - median_s) <= CYCLE_TOL_S
    assert learned.n_cycles == n_complete
    summary = learned.summary()
    assert summary["queue_delay_s"]["n_samples"] == summary["red_extension_s"]["n_samples"] == n_complete
    split = learned.green_s + learned.yellow_s + learned.red_s
    assert abs(split - learned.cycle_s) <= SPLIT_SUM_REL_TOL * learned.cycle_s
    assert learned.scenario_green_s + learned.yellow_s + learned.nominal_red_s == pytest.approx(learned.cycle_s)
    assert learned.yellow_s == pytest.approx(4.0)  # every yellow of the sample lasts 4.0 s
    assert learned.warnings == ()  # two hours: 79 and 96 cycles


def test_real_sample_detectors_and_device():
    assert read_detector_channels(CONFIG, 2) == (4,)  # Presence
    assert read_detector_channels(CONFIG, 6, DEVICE) == (19, 20, 37, 57)  # Presence + stop bar count
    with pytest.raises(ConfigError, match=r"^phase: got 4;.*stop-bar detector"):
        read_detector_channels(CONFIG, 4)
    with pytest.raises(ConfigError, match=r"^signal: got 5;.*1136"):
        read_signal_log(RAW, device=5)
    assert read_signal_log(RAW, "atspm-parquet", DEVICE).device == DEVICE


def test_detector_config_as_csv(tmp_path):
    cfg = tmp_path / "detectors.csv"
    cfg.write_text("DeviceId,Phase,Parameter,Function\n7,2,4,Presence\n7,2,3,Advance\n7,2,9,stop bar count\n"
                   "8,2,5,Presence\n", "utf-8")
    assert read_detector_channels(cfg, 2, 7) == (4, 9)
    with pytest.raises(ConfigError, match=r"^signal: got None;.*one of 7, 8"):
        read_detector_channels(cfg, 2)
    with pytest.raises(ConfigError, match=r"^detectors: got .*missing Function"):
        (tmp_path / "bad.csv").write_text("DeviceId,Phase,Parameter\n7,2,4\n", "utf-8")
        read_detector_channels(tmp_path / "bad.csv", 2, 7)


def test_real_sample_learned_into_a_scenario_that_runs(real_log):
    from ecoacc.experiments.runs import run_one

    base = load_scenario("arcadia")
    one = dataclasses.replace(base.signals[0], position_m=300.0)
    short = base.replace(name="one-signal", road=dataclasses.replace(base.road, length_m=600.0),
                         signals=(one,))
    learned = learn_signal(real_log, 2, read_detector_channels(CONFIG, 2))
    sc = scenario_with_learned_signal(short, 0, learned)
    sig = sc.signals[0]
    assert (sig.cycle_s, sig.red_s, sig.yellow_s) == (learned.cycle_s, learned.nominal_red_s, learned.yellow_s)
    assert sig.adaptive and sig.red_extension_s == learned.red_extension_s
    res = run_one(sc, controller="eco-acc", traffic="builtin", seed=0, fuel=False)
    s = res.summary
    assert s.completed and s.red_light_violations == 0 and s.collisions == 0


# --- a synthetic log with known timing, red extensions and queue delays (the oracle) ---------

CYCLE_S, YELLOW_S, RED_S, OFFSET_S = 90.0, 4.0, 30.0, 17.0  # [s] the synthetic controller's sheet
EXTENSIONS_S = [3, 3, 0, 6, 3, 3, 3, 3, 9, 3, 3, 0, 3, 3, 3, 3, 3, 6, 3, 3, 3, 0, 3, 3, 3, 3, 3, 3, 3, 3,
                3, 3, 9, 3, 3, 3]  # per cycle, delays its green onset (paper's fixed-cycle model)
ALPHAS_S = [0, 3, 5, 3, 8, 3, 5, 0, 3, 5, 8, 3, 0, 3, 5, 3, 3, 5, 8, 0, 3, 5, 3, 3, 0, 5, 3, 8, 3, 5,
            3, 0, 5, 3, 3, 8]  # queue delay of each green on channel 1 (channel 2: shorter)
T0 = datetime(2024, 4, 15, 7, 0, 0)


INCOMPLETE = 4  # this cycle's begin red clearance is missing from the log: not a complete cycle


def _synthetic_log(n: int = len(EXTENSIONS_S)) -> SignalLog:
    rows = [(0.0, 0, 2)]  # phase 2 on at the log's start (the reference time)
    for k in range(n):
        g = OFFSET_S + k * CYCLE_S + EXTENSIONS_S[k]
        y = OFFSET_S + (k + 1) * CYCLE_S - RED_S - YELLOW_S
        r = y + YELLOW_S
        rows += [(g, 1, 2), (y, 8, 2), (r + 1.5, 11, 2)] + ([] if k == INCOMPLETE else [(r, 10, 2)])
        a = ALPHAS_S[k]
        if a > 0:  # a vehicle waits over loop 1 at green onset; the queue leaves it at g + a
            rows += [(g - 5.0, 82, 1), (g + a, 81, 1), (g + a + 12.0, 82, 1), (g + a + 12.5, 81, 1)]
            rows += [(g - 5.0, 82, 2), (g + a / 2, 81, 2)]  # lane 2: a shorter queue
    g_last = OFFSET_S + n * CYCLE_S + EXTENSIONS_S[n % len(EXTENSIONS_S)]
    rows.append((g_last, 1, 2))  # closes the last cycle
    return SignalLog.from_rows(rows, start=T0)


def _pmf(samples) -> Pmf:
    vals, counts = np.unique(np.asarray(samples, dtype=float), return_counts=True)
    return Pmf(values=tuple(vals.tolist()), probs=tuple((counts / counts.sum()).tolist()))


def test_synthetic_log_pmfs_and_timing_are_recovered_exactly(tmp_path):
    n = len(EXTENSIONS_S) - 1  # cycle k's red holds the extension of the next green
    log = read_signal_log(write_atspm(tmp_path / "sig.csv", _synthetic_log(n)))
    learned = learn_signal(log, 2, [1, 2])
    complete = [k for k in range(n) if k != INCOMPLETE]
    assert learned.n_cycles == len(complete) == n - 1
    assert learned.cycle_s == CYCLE_S  # most cycles hold no extension change
    assert (learned.yellow_s, learned.nominal_red_s) == (YELLOW_S, RED_S)  # the shortest red
    assert learned.offset_s == OFFSET_S
    want_ext = _pmf([EXTENSIONS_S[(k + 1) % len(EXTENSIONS_S)] for k in complete])
    assert learned.red_extension_s.values == want_ext.values
    assert learned.red_extension_s.probs == pytest.approx(want_ext.probs, abs=1e-12)
    want_q = _pmf([ALPHAS_S[k] for k in complete])
    assert learned.queue_delay_s.values == want_q.values
    assert learned.queue_delay_s.probs == pytest.approx(want_q.probs, abs=1e-12)
    assert learned.red_clearance_s == pytest.approx(1.5)


def test_offset_follows_the_reference_time(tmp_path):
    log = read_signal_log(write_atspm(tmp_path / "sig.csv", _synthetic_log()))
    later = learn_signal(log, 2, [1], start=T0 + timedelta(seconds=100.0))
    # the first cycle starting after 100 s has its nominal onset at 17 + 2 * 90 = 197 s
    assert later.offset_s == pytest.approx((OFFSET_S + 2 * CYCLE_S - 100.0) % CYCLE_S, abs=1e-9)


def test_few_cycles_warn_and_too_few_are_an_error(tmp_path, caplog):
    few = MIN_CYCLES_WARN // 3
    log = read_signal_log(write_atspm(tmp_path / "few.csv", _synthetic_log(few)))
    with caplog.at_level(logging.WARNING, logger="ecoacc.history.learn_log"):
        learned = learn_signal(log, 2, [1])
    assert learned.n_cycles == few - 1 and len(learned.warnings) == 1  # one is incomplete
    assert f"only {few - 1} complete cycles" in learned.warnings[0] and "few.csv" in caplog.text
    two = read_signal_log(write_atspm(tmp_path / "two.csv", _synthetic_log(2)))
    with pytest.raises(ConfigError, match=r"^phase: got 2;.*at least 3 complete cycles.*it has 2"):
        learn_signal(two, 2, [1])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda log: learn_signal(log, 4, [1]), r"^phase: got 4;.*events \(1, 8, 10\) in the log: 2$"),
        (lambda log: learn_signal(log, 2, []), r"^detector: got \[\];.*stop-bar detector channel"),
        (lambda log: learn_signal(log, 2, [1, 7]), r"^detector: got \[7\];.*in the log: 1, 2$"),
        (lambda log: learn_signal(log, 2, [1], start=T0 + timedelta(days=1)), r"^start: got"),
    ],
)
def test_bad_learning_inputs_name_the_field(tmp_path, call, match):
    log = read_signal_log(write_atspm(tmp_path / "sig.csv", _synthetic_log()))
    with pytest.raises(ConfigError, match=match):
        call(log)


def test_bad_log_inputs_name_the_field(tmp_path):
    with pytest.raises(ConfigError, match=r"^format: got '\(from log.xlsx\)'"):
        log_format(tmp_path / "log.xlsx")
    with pytest.raises(ConfigError, match=r"^format: got 'excel'"):
        log_format(tmp_path / "log.csv", "excel")
    multi = tmp_path / "multi.csv"
    multi.write_text("SignalID,Timestamp,EventCode,EventParam\n"
                     "11,2024-04-15 07:00:00.0,1,2\n12,2024-04-15 07:00:00.5,1,2\n", "utf-8")
    with pytest.raises(ConfigError, match=r"^signal: got None;.*11, 12"):
        read_signal_log(multi)
    with pytest.raises(ConfigError, match=r"^signal: got 13;.*11, 12"):
        read_signal_log(multi, device=13)
    picked = read_signal_log(multi, device=12)
    assert picked.t_s.tolist() == [7 * 3600.0 + 0.5] and picked.device == 12
    assert read_signal_log(multi, device=11).device == 11
    base = load_scenario("arcadia")
    learned = learn_signal(read_signal_log(RAW), 2, (4,))
    with pytest.raises(ConfigError, match=r"^index: got 9; allowed: a signal of the scenario: 1..8"):
        scenario_with_learned_signal(base, 8, learned)


ROOT = Path(__file__).resolve().parents[2]


def test_the_docs_example_prints_what_docs_signal_data_shows(tmp_path, capsys, monkeypatch):
    import re

    from ecoacc.cli import main

    doc = (ROOT / "docs" / "signal-data.md").read_text("utf-8")
    assert main(["history", "learn", str(RAW), "--phase", "2", "--detectors", str(CONFIG), "--scenario",
                 "arcadia", "--index", "1", "--start", "2024-04-15 12:00:00",
                 "--out", str(tmp_path / "corridor.toml")]) == 0
    printed = [ln for ln in capsys.readouterr().out.splitlines() if not ln.startswith("wrote ")]
    (shown,) = [b for b in re.findall(r"```text\n(.*?)```", doc, flags=re.S) if "signal 1, phase 2" in b]
    assert printed == shown.splitlines()
    (code,) = re.findall(r"```python\n(.*?)```", doc, flags=re.S)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "docs/signal-data.md", "exec"), {})  # noqa: S102 - our own documentation
    assert (tmp_path / "phase2_queue_delay.png").stat().st_size > 0
