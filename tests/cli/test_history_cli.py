"""``ecoacc history simulate`` end to end (a short SUMO run), the green-duration check, and
``ecoacc history learn`` on the ``atspm`` package's real sample."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from ecoacc.cli import main
from ecoacc.config.scenario import Pmf, load_scenario
from ecoacc.errors import ConfigError
from ecoacc.history.estimate import IntersectionDistributions
from ecoacc.history.learn import check_fits_green, clip_overflow_cycles

SHORT_HOURS = 0.1  # [h] a few cycles of every signal


@pytest.mark.sumo
def test_history_command_writes_logs_distributions_and_scenario(tmp_path, capsys):
    pytest.importorskip("libsumo")
    out = tmp_path / "hist"
    rc = main(["history", "simulate", "arcadia", "--hours", str(SHORT_HOURS), "--seed", "3",
               "--name", "arcadia_learned", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    n = len(load_scenario("arcadia").signals)
    for k in range(1, n + 1):
        head = (out / f"signal_{k}.csv").read_text().splitlines()[:2]
        assert head[0] == "timestamp,event_code,parameter" and len(head) == 2
    with open(out / "distributions.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {int(r["signal_index"]) for r in rows} == set(range(n))
    for i in range(n):
        cdf = [float(r["cdf"]) for r in rows if int(r["signal_index"]) == i]
        assert cdf[-1] == pytest.approx(1.0, abs=1e-5) and np.all(np.diff(cdf) > 0)
    assert (out / "queue_delay_fig5.png").stat().st_size > 0
    text = (out / "scenario.toml").read_text()
    assert text.startswith("# Learned from SUMO signal history by: ecoacc history simulate arcadia")
    assert "--seed 3" in text.splitlines()[0]
    sc = load_scenario(out / "scenario.toml")
    assert sc.name == "arcadia_learned"
    for sig in sc.signals:
        assert sig.queue_delay_s.max < sig.green_s
        assert "learned from 0.1 h of SUMO history" in sig.source
    assert "signal 8: queue delay mean" in capsys.readouterr().out


@pytest.mark.parametrize("form", [["history", "simulate"], ["history"]])  # the form without simulate too
def test_history_command_needs_hours(tmp_path, capsys, form):
    assert main([*form, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ecoacc: error: --hours") and "\n" not in err


def test_a_delay_as_long_as_the_green_is_a_clear_error():
    sc = load_scenario("arcadia")
    ok = IntersectionDistributions(queue_delay_s=Pmf(values=(0.0, 2.0), probs=(0.5, 0.5)),
                                   n_cycles=2, red_duration_s=None, red_extension_s=Pmf(),
                                   adaptive=False, samples_s=np.array([0.0, 2.0]))
    green = sc.signals[1].green_s
    bad = IntersectionDistributions(queue_delay_s=Pmf(values=(3.0, green), probs=(0.75, 0.25)),
                                    n_cycles=4, red_duration_s=None, red_extension_s=Pmf(),
                                    adaptive=False,
                                    samples_s=np.array([3.0, 3.0, 3.0, green]))
    check_fits_green(sc, [ok] * len(sc.signals))
    want = rf"signals\[1\].*shorter than its green {green:g} s"
    with pytest.raises(ConfigError, match=want) as exc:
        check_fits_green(sc, [ok, bad] + [ok] * (len(sc.signals) - 2))
    assert "1 of its 4 cycles" in str(exc.value) and "\n" not in str(exc.value)
    clipped, counts = clip_overflow_cycles(sc, [ok, bad] + [ok] * (len(sc.signals) - 2))
    assert counts == (0, 1) + (0,) * (len(sc.signals) - 2)
    assert clipped[1].queue_delay_s.values == (3.0, green - 1.0)
    assert clipped[1].queue_delay_s.probs == pytest.approx((0.75, 0.25))
    check_fits_green(sc, clipped)


def _atspm_data() -> Path:
    atspm = pytest.importorskip("atspm")
    return Path(atspm.__file__).parent / "data"


def test_history_learn_chains_over_a_corridor(tmp_path, capsys):
    data = _atspm_data()
    log, cfg = str(data / "sample_raw_data.parquet"), str(data / "sample_config.parquet")
    first, second = tmp_path / "step1.toml", tmp_path / "step2.toml"
    rc = main(["history", "learn", log, "--phase", "2", "--detectors", cfg, "--scenario", "arcadia",
               "--index", "1", "--start", "2024-04-15 12:00:00", "--out", str(first)])
    assert rc == 0, capsys.readouterr().err
    facts = json.loads((tmp_path / "step1.signal1.json").read_text())
    assert facts["n_cycles"] == facts["queue_delay_s"]["n_samples"] == 79  # two hours of phase 2
    assert facts["detector_channels"] == [4] and facts["warnings"] == []
    rc = main(["history", "learn", log, "--format", "atspm-parquet", "--signal", "1136", "--phase", "6",
               "--detector", "37", "--detector", "57", "--scenario", str(first), "--index", "2",
               "--out", str(second)])
    assert rc == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "signal 2, phase 6: cycle" in out and f"wrote {second}" in out
    base, sc = load_scenario("arcadia"), load_scenario(second)
    assert sc.signals[0].cycle_s == facts["cycle_s"]["median"]  # step 1 kept
    assert sc.signals[0].offset_s == facts["scenario_timing_s"]["offset_s"]
    assert sc.signals[1].cycle_s == json.loads((tmp_path / "step2.signal2.json").read_text())["cycle_s"]["median"]
    assert "phase 6, detectors 37, 57" in sc.signals[1].source
    assert sc.signals[2:] == base.signals[2:]
    assert second.read_text().startswith("# Signal 2 learned from a controller log by: ecoacc history learn")


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--phase", "3", "--detector", "4"], "--phase: got 3"),
        (["--phase", "4", "--detectors", "CFG"], "--phase: got 4"),
        (["--phase", "2", "--signal", "7", "--detector", "4"], "--signal: got 7"),
        (["--phase", "2"], "--detector: got []"),
        (["--phase", "2", "--detector", "999"], "--detector: got 999"),
        (["--phase", "2", "--detector", "4", "--format", "indiana-csv"], "RAW: got '(unreadable)'"),
        (["--detector", "4"], "--phase: got None"),
        (["--phase", "2", "--detector", "4", "--index", "9"], "--index: got 9"),
    ],
)
def test_history_learn_bad_input_is_one_line(tmp_path, capsys, extra, match):
    data = _atspm_data()
    extra = [str(data / "sample_config.parquet") if a == "CFG" else a for a in extra]
    argv = ["history", "learn", str(data / "sample_raw_data.parquet"), "--out", str(tmp_path / "o.toml")]
    if "--index" not in extra:
        argv += ["--index", "1"]
    assert main(argv + extra) == 2
    err = capsys.readouterr().err.strip()
    match = match.replace("RAW", str(data / "sample_raw_data.parquet"))
    assert err.startswith(f"ecoacc: error: {match}") and "\n" not in err
    assert list(tmp_path.iterdir()) == []  # nothing half-written
