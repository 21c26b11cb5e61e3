"""Signal logs: ATSPM round trip, exact PMF recovery from a known distribution, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from ecoacc.config.scenario import Pmf, load_scenario
from ecoacc.errors import ConfigError
from ecoacc.history import (
    SignalLog,
    estimate_distributions,
    plot_distributions,
    read_atspm,
    write_atspm,
    write_scenario_with_distributions,
)
from ecoacc.history import atspm as ev

CYCLE_S = 90.0  # [s]
GREEN_S = 48.0  # [s]
YELLOW_S = 4.0  # [s]
ALL_RED_S = 2.0  # [s]
# the known distributions: counts per value (so the PMF is exact)
ALPHA_COUNTS = {0.0: 6, 1.0: 10, 2.0: 8, 3.0: 4, 5.0: 2}  # queue delay [s]
EXTENSION_COUNTS = {0.0: 20, 2.0: 6, 4.0: 4}  # red extension [s]
NOMINAL_RED_S = 38.0  # [s]


def _synthetic_log(rng: np.random.Generator) -> tuple[SignalLog, list[float], list[float]]:
    """Cycles with a known queue delay and red extension each, in random order.

    A queue delay a > 0 is realised by a standing queue whose last vehicle leaves the stop-bar
    loop exactly a seconds after the green onset (saturation headways of 1.6 s on the loop),
    followed by a vehicle arriving 6 s later (not queued); a = 0 by the first vehicle arriving
    10 s after the onset. Each cycle's red lasts NOMINAL_RED_S plus its extension.
    """
    alphas = [a for a, n in ALPHA_COUNTS.items() for _ in range(n)]
    exts = [x for x, n in EXTENSION_COUNTS.items() for _ in range(n)]
    rng.shuffle(alphas)
    rng.shuffle(exts)
    rows = []
    t = 100.0
    for a, x in zip(alphas, exts, strict=True):
        g = t
        rows.append((g, ev.EVENT_BEGIN_GREEN, ev.MAIN_PHASE))
        if a > 0:
            n_queue = int(a // 1.6) + 1
            offs = [a - 1.6 * k for k in range(n_queue)][::-1]  # leave times
            for off in offs:
                rows.append((g + max(off - 0.4, 0.0), ev.EVENT_DETECTOR_ON, 1))
                rows.append((g + off, ev.EVENT_DETECTOR_OFF, 1))
            nxt = g + a + 6.0
        else:
            nxt = g + 10.0
        rows.append((nxt, ev.EVENT_DETECTOR_ON, 1))
        rows.append((nxt + 0.4, ev.EVENT_DETECTOR_OFF, 1))
        y = g + GREEN_S
        rows.append((y, ev.EVENT_BEGIN_YELLOW, ev.MAIN_PHASE))
        rows.append((y + YELLOW_S, ev.EVENT_BEGIN_RED_CLEARANCE, ev.MAIN_PHASE))
        rows.append((y + YELLOW_S + ALL_RED_S, ev.EVENT_END_RED_CLEARANCE, ev.MAIN_PHASE))
        rows.append((y + YELLOW_S + ALL_RED_S, ev.EVENT_BEGIN_GREEN, ev.SIDE_PHASE))
        t = y + YELLOW_S + NOMINAL_RED_S + x
    rows.append((t, ev.EVENT_BEGIN_GREEN, ev.MAIN_PHASE))  # closes the last red
    return SignalLog.from_rows(rows), alphas, exts


def _expected(counts: dict[float, int]) -> Pmf:
    total = sum(counts.values())
    vals = sorted(counts)
    return Pmf(values=tuple(vals), probs=tuple(counts[v] / total for v in vals))


def test_known_distribution_is_recovered_exactly(tmp_path):
    log, _, _ = _synthetic_log(np.random.default_rng(0))
    path = write_atspm(tmp_path / "signal_1.csv", log)
    back = read_atspm(path)
    assert len(back) == len(log)
    (d,) = estimate_distributions([back], nominal_red_s=[NOMINAL_RED_S])
    want = _expected(ALPHA_COUNTS)
    assert d.queue_delay_s.values == want.values
    assert d.queue_delay_s.probs == pytest.approx(want.probs, abs=1e-12)
    assert d.n_cycles == sum(ALPHA_COUNTS.values())
    ext = _expected(EXTENSION_COUNTS)
    assert d.red_extension_s.values == ext.values
    assert d.red_extension_s.probs == pytest.approx(ext.probs, abs=1e-12)
    assert d.adaptive
    v, cdf = d.cdf()
    assert cdf[-1] == pytest.approx(1.0) and np.all(np.diff(cdf) > 0)


def test_distributions_go_into_a_scenario_file(tmp_path):
    log, _, _ = _synthetic_log(np.random.default_rng(1))
    sc = load_scenario("arcadia")
    dists = estimate_distributions([log] * len(sc.signals), nominal_red_s=[NOMINAL_RED_S] * 8)
    path = write_scenario_with_distributions(sc, dists, tmp_path / "learned.toml")
    sc2 = load_scenario(path)
    for sig in sc2.signals:
        assert sig.queue_delay_s == dists[0].queue_delay_s
        assert sig.adaptive and sig.red_extension_s == dists[0].red_extension_s
    out = plot_distributions(dists, tmp_path / "fig5.png")
    assert out.stat().st_size > 0


def test_real_export_layout_is_read(tmp_path):
    p = tmp_path / "export.csv"
    p.write_text(
        "SignalID,Timestamp,EventCode,EventParam\n"
        "1234,05/07/2019 16:00:00.0,1,2\n"
        "1234,05/07/2019 16:00:01.5,82,1\n"
        "1234,05/07/2019 16:00:02.1,81,1\n"
        "1234,05/07/2019 16:00:48.0,8,2\n", "utf-8")
    log = read_atspm(p)
    assert log.code.tolist() == [1, 82, 81, 8]
    assert log.t_s[2] - log.t_s[0] == pytest.approx(2.1)


@pytest.mark.parametrize(
    ("line", "match"),
    [
        ("2019-05-07 16:00:0x.000,1,2", "timestamp"),
        ("2019-05-07 16:00:05.000,one,2", "integer"),
        ("2019-05-07 16:00:05.000,1", "too few columns"),
        ("2019-05-07 16:00:05.000,70000,2", r"\[0, 65535\]"),
        ("2019-05-07 15:00:05.000,1,2", "time order"),
    ],
)
def test_corrupt_log_names_file_and_line(tmp_path, line, match):
    p = tmp_path / "bad.csv"
    p.write_text("timestamp,event_code,parameter\n2019-05-07 16:00:00.000,1,2\n" + line + "\n",
                 "utf-8")
    with pytest.raises(ConfigError, match=match) as exc:
        read_atspm(p)
    assert "bad.csv:3" in str(exc.value)
