"""``ecoacc history`` end to end (a short SUMO run), and the green-duration check."""

from __future__ import annotations

import csv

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
    rc = main(["history", "arcadia", "--hours", str(SHORT_HOURS), "--seed", "3",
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
    assert text.startswith("# Learned from SUMO signal history by: ecoacc history arcadia")
    assert "--seed 3" in text.splitlines()[0]
    sc = load_scenario(out / "scenario.toml")
    assert sc.name == "arcadia_learned"
    for sig in sc.signals:
        assert sig.queue_delay_s.max < sig.green_s
        assert "learned from 0.1 h of SUMO history" in sig.source
    assert "signal 8: queue delay mean" in capsys.readouterr().out


def test_history_command_needs_hours(tmp_path, capsys):
    assert main(["history", "--out", str(tmp_path)]) == 2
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
