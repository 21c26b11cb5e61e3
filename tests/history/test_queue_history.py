"""The queue delays a drawn SUMO corridor learns from its own history (ecoacc.history.queue_history)."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from ecoacc.config.scenario import Pmf, load_scenario
from ecoacc.errors import ConfigError
from ecoacc.history.estimate import pmf_from_samples
from ecoacc.models.signals import pmf_quantile

pytest.importorskip("libsumo")
pytestmark = pytest.mark.sumo

from ecoacc.history import queue_history as qh  # noqa: E402

SHORT_S = 1200.0  # [s] history length of these tests (20 min: about 10 cycles a signal)


@functools.cache
def _arcadia():
    return load_scenario("arcadia_sumo")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(qh, "_memory", {})
    return tmp_path


def test_without_traffic_no_cycle_has_a_queue(cache):
    """Demand x0: SUMO inserts no vehicle, so every green starts on an empty stop bar: every
    learned delay is exactly 0 s, over as many complete cycles as the sheet's cycle fits in the
    recorded hour's part after the warm-up (one less or more at either end)."""
    sc = _arcadia()
    learned = qh.learned_queue_delays(sc, demand_scale=0.0, duration_s=SHORT_S)
    assert len(learned) == len(sc.signals)
    for x, sig in zip(learned, sc.signals, strict=True):
        assert x.pmf == Pmf(values=(0.0,), probs=(1.0,)) and x.clipped == 0
        assert abs(x.n_cycles - SHORT_S / sig.cycle_s) <= 1.5, (sig.name, x.n_cycles)


def test_the_queue_delay_grows_with_the_demand(cache):
    """The standing queue a green discharges grows with the arrival rate: at demand x1.2 every
    signal's mean learned delay is at least 3 s above its mean at x0.4 (about 6 s against 14-17 s
    on Live Oak), and so is the quantile the chance constraint reads (eta 0.8)."""
    sc = _arcadia()
    low = qh.learned_queue_delays(sc, demand_scale=0.4, duration_s=SHORT_S)
    high = qh.learned_queue_delays(sc, demand_scale=1.2, duration_s=SHORT_S)
    for lo, hi, sig in zip(low, high, sc.signals, strict=True):
        assert hi.pmf.mean >= lo.pmf.mean + 3.0, (sig.name, lo.pmf.mean, hi.pmf.mean)
        assert pmf_quantile(hi.pmf, 0.8) > pmf_quantile(lo.pmf, 0.8), sig.name
        assert min(lo.n_cycles, hi.n_cycles) >= int(SHORT_S / sig.cycle_s) - 1


def test_the_learned_delays_are_cached_by_what_they_depend_on(cache, monkeypatch):
    """A second learn of the same corridor is read back from the disk cache, equal; another
    demand, timing or seed learns again."""
    sc = _arcadia()
    first = qh.learned_queue_delays(sc, demand_scale=0.5, duration_s=600.0)
    assert list((cache / "sumo" / "histories").glob("queue-*.json"))
    monkeypatch.setattr(qh, "_memory", {})
    calls = []
    real = qh._learn

    def counting(*a, **k):
        calls.append(a)
        return real(*a, **k)

    monkeypatch.setattr(qh, "_learn", counting)
    assert qh.learned_queue_delays(sc, demand_scale=0.5, duration_s=600.0) == first and not calls
    retimed = sc.replace(signals=(dataclasses.replace(sc.signals[0], red_s=sc.signals[0].red_s + 2.0),
                                  *sc.signals[1:]))
    qh.learned_queue_delays(sc, demand_scale=0.6, duration_s=600.0)
    qh.learned_queue_delays(retimed, demand_scale=0.5, duration_s=600.0)
    qh.learned_queue_delays(sc, demand_scale=0.5, duration_s=600.0, seed=3)
    assert len(calls) == 3


def test_delays_the_scenario_cannot_hold_go_to_the_last_bin_it_allows():
    """The last 1 s bin the scenario allows is the largest one below the green less the largest
    red extension (delay + extension < green); a delay whose bin lies above it is set to it and
    counted, the others (the top bin's own included) are kept as measured; the scenario accepts
    the clipped PMF."""
    x, n = qh.clip_to_usable([0.0, 3.2, 10.4, 10.6, 25.0], 10.0)
    assert n == 2 and np.array_equal(x, [0.0, 3.2, 10.4, 10.0, 10.0])
    sig = _arcadia().signals[0]
    for green, ext, top in ((6.4, 0.0, 6.0), (6.0, 0.0, 5.0), (12.5, 5.0, 7.0), (12.0, 5.0, 6.0)):
        s = dataclasses.replace(sig, cycle_s=green + sig.red_s + sig.yellow_s, adaptive=ext > 0.0, queue_delay_s=Pmf(),
                                red_extension_s=Pmf(values=(0.0, ext), probs=(0.5, 0.5)) if ext else Pmf())
        assert s.green_s == pytest.approx(green) and qh._usable_top_s(s) == pytest.approx(top), (green, ext)
        clipped, _ = qh.clip_to_usable([0.0, top + 0.4, top + 0.6, 30.0], top)
        dataclasses.replace(s, queue_delay_s=pmf_from_samples(clipped))  # no ConfigError: it fits the green
        with pytest.raises(ConfigError):  # one bin more does not
            dataclasses.replace(s, queue_delay_s=pmf_from_samples([top + 1.0]))


def test_the_scenario_gets_the_learned_delays_and_says_where_they_come_from(cache):
    sc = _arcadia()
    out = qh.with_learned_queue_delays(sc, demand_scale=0.4, duration_s=SHORT_S)
    learned = qh.learned_queue_delays(sc, demand_scale=0.4, duration_s=SHORT_S)
    for sig, x, old in zip(out.signals, learned, sc.signals, strict=True):
        assert sig.queue_delay_s == x.pmf != old.queue_delay_s
        assert "this corridor's SUMO history" in sig.source and "demand x0.4" in sig.source
        assert dataclasses.replace(sig, queue_delay_s=old.queue_delay_s, source=old.source) == old


@pytest.mark.parametrize(("clipped", "n", "eta", "over"), [
    (3, 30, 0.9, False), (4, 30, 0.9, True),  # 1 - eta = 0.1 of 30 cycles: 3
    (15, 30, 0.5, False), (16, 30, 0.5, True),
    (0, 30, 1.0, False), (1, 30, 1.0, True),
    (0, 0, 0.9, False),  # no cycle: nothing known, nothing oversaturated
])
def test_a_signal_is_oversaturated_when_more_than_1_minus_eta_of_its_cycles_overflowed(clipped, n, eta, over):
    x = qh.LearnedQueueDelay(Pmf(values=(0.0, 5.0), probs=(0.5, 0.5)), n, clipped)
    assert qh.oversaturated(x, eta) is over


def test_an_oversaturated_signal_is_planned_without_a_queue_delay(cache, monkeypatch):
    """Learned delays where signal 2 overflowed in 5 of 20 cycles (> 1 - 0.9): its PMF becomes a
    point mass at 0 and its source says why; the others keep what was learned."""
    sc = _arcadia()
    learned = tuple(qh.LearnedQueueDelay(Pmf(values=(4.0, 9.0), probs=(0.5, 0.5)), 20, 5 if i == 2 else 1)
                    for i in range(len(sc.signals)))
    monkeypatch.setattr(qh, "learned_queue_delays", lambda *a, **k: learned)
    out = qh.with_learned_queue_delays(sc)
    for i, (sig, x) in enumerate(zip(out.signals, learned, strict=True)):
        if i == 2:
            assert sig.queue_delay_s == Pmf(values=(0.0,), probs=(1.0,)) and "oversaturated" in sig.source
        else:
            assert sig.queue_delay_s == x.pmf and "oversaturated" not in sig.source
