"""The signal model's rules at their edges, each worked out by hand: the quantile at eta = 1 with
a PMF summing just under 1, stretched cycle starts with gaps in the extensions, which draw goes
to which cycle, the time to change in the red, windows touching the query interval at a point,
crossing windows on yellow (both extension models), empty windows, and the forecast signature."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ecoacc.config.scenario import Pmf, SignalConfig
from ecoacc.models.signals import Phase, SignalForecast, SignalTimeline, pmf_quantile, sample_pmf

C, R, Y, OFF = 100.0, 40.0, 4.0, 7.0  # cycle, red, yellow, offset [s]
G = C - R - Y  # green: 56 s


def sig(**kw) -> SignalConfig:
    base = dict(position_m=100.0, cycle_s=C, red_s=R, yellow_s=Y, offset_s=OFF,
                queue_delay_s=Pmf(values=(0.0, 2.0), probs=(0.5, 0.5)))
    base.update(kw)
    return SignalConfig(**base)


def stretch(**kw) -> SignalConfig:
    return sig(adaptive=True, red_extension_model="stretch",
               red_extension_s=Pmf(values=(0.0, 5.0), probs=(0.5, 0.5)), **kw)


def test_the_quantile_at_eta_1_of_a_pmf_summing_just_under_1_is_its_largest_value():
    pmf = Pmf(values=(1.0, 3.0, 8.0), probs=(0.3, 0.3, 0.4 - 5e-7))  # within the 1e-6 sum tolerance
    assert pmf_quantile(pmf, 1.0) == 8.0
    assert pmf_quantile(pmf, 0.6) == 3.0  # exactly the CDF at 3 (the 1e-12 slack)


def test_stretched_cycle_starts_add_the_extensions_before_them_also_across_gaps():
    tl = SignalTimeline(stretch(), {-2: 3.0, -1: 2.0, 0: 5.0, 2: 4.0})  # no draw for cycle 1
    by_hand = {-3: OFF - 3 * C - 5.0, -2: OFF - 2 * C - 5.0, -1: OFF - C - 2.0, 0: OFF,
               1: OFF + C + 5.0, 2: OFF + 2 * C + 5.0, 3: OFF + 3 * C + 9.0, 4: OFF + 4 * C + 9.0}
    for n, t in by_hand.items():
        assert tl.cycle_start_s(n) == pytest.approx(t, abs=1e-9), n


def test_each_cycle_gets_its_draw_in_cycle_order_from_the_cycle_before_time_0():
    for offset, horizon in ((-200.0, 600.0), (37.0, 900.0), (0.0, 300.0), (0.0, 350.0)):
        cfg = sig(offset_s=offset, adaptive=True, red_extension_s=Pmf(values=(0.0, 3.0, 6.0), probs=(0.3, 0.3, 0.4)))
        tl = SignalTimeline.sample(cfg, np.random.default_rng(11), horizon)
        nominal = SignalTimeline(cfg)
        first = nominal.cycle_index(0.0) - 1
        k = nominal.cycle_index(horizon)
        after = k if nominal.cycle_start_s(k) == horizon else k + 1  # the first cycle starting at or after the horizon
        last = after + 2
        assert sorted(tl.extensions_s) == list(range(first, last + 1)), offset
        draws = sample_pmf(cfg.red_extension_s, np.random.default_rng(11), size=last - first + 1)
        assert [tl.extensions_s[n] for n in range(first, last + 1)] == list(draws)


def test_the_time_to_change_in_the_red_runs_to_the_next_green_onset():
    tl = SignalTimeline(sig(adaptive=True, red_extension_s=Pmf(values=(0.0, 5.0), probs=(0.5, 0.5))), {1: 5.0})
    red_on = OFF + G + Y  # cycle 0's red: [67, 112) with cycle 1's 5 s extension
    for t in (red_on, red_on + 10.0, OFF + C, OFF + C + 4.0):
        assert tl.phase_at(t) == Phase.RED
        assert tl.time_to_change_s(t) == pytest.approx(OFF + C + 5.0 - t, abs=1e-9), t


def test_a_window_touching_the_query_interval_at_a_point_does_not_overlap_it():
    tl = SignalTimeline(sig())
    g_on, g_end = OFF, OFF + G
    assert tl.green_windows(g_end, g_end + 10.0).shape == (0, 2)  # the green ends where the query starts
    assert tl.green_windows(g_on - 10.0, g_on).shape == (0, 2)  # the green starts where it ends
    np.testing.assert_allclose(tl.green_windows(g_end - 1.0, g_end + 1.0), [[g_on, g_end]])
    r_on, r_end = OFF + G + Y, OFF + C
    assert tl.red_windows(r_end, r_end + 10.0).shape == (0, 2)
    assert tl.red_windows(r_on - 3.0, r_on).shape == (0, 2)
    np.testing.assert_allclose(tl.red_windows(r_on, r_on + 1.0), [[r_on, r_end]])
    fc = SignalForecast(sig())
    q = 2.0  # the queue delay at eta = 1
    assert fc.crossing_windows(g_end, g_end + 10.0, 1.0).shape == (0, 2)
    assert fc.crossing_windows(g_on + q - 10.0, g_on + q, 1.0).shape == (0, 2)
    np.testing.assert_allclose(fc.crossing_windows(g_on + q, g_on + q + 1.0, 1.0), [[g_on + q, g_end]])


@pytest.mark.parametrize(("margin", "usable"), [(1.0, 3.0), (2.5, 1.5), (4.0, 0.0), (6.0, 0.0)])
def test_a_crossing_window_runs_into_the_yellow_up_to_the_margin_before_red(margin, usable):
    fc = SignalForecast(sig())
    w = fc.crossing_windows(0.0, 150.0, 1.0, yellow_margin_s=margin)
    np.testing.assert_allclose(w, [[OFF + 2.0, OFF + G + usable], [OFF + C + 2.0, OFF + C + G + usable]])
    no_yellow = [[OFF + 2.0, OFF + G], [OFF + C + 2.0, OFF + C + G]]
    np.testing.assert_allclose(fc.crossing_windows(0.0, 150.0, 1.0), no_yellow)


def test_a_stretch_forecast_runs_into_the_yellow_too():
    cfg = stretch()
    last = 1234.5
    fc = SignalForecast(cfg, ((5, last),))
    q_known, q_unknown = 2.0, pmf_quantile(cfg.alpha_pmf(), 1.0)  # 2 and 2 + 5
    w = fc.crossing_windows(last, last + 1.5 * C, 1.0, yellow_margin_s=1.0)
    np.testing.assert_allclose(w, [[last + q_known, last + G + 3.0], [last + C + q_unknown, last + C + G + 3.0]])


def test_a_window_of_zero_length_is_no_window():
    late = OFF + G - 2.0  # SPaT reports cycle 0's green onset so late that onset + q is the green end
    fc = SignalForecast(sig(), ((0, late),))
    w = fc.crossing_windows(0.0, 150.0, 1.0)
    np.testing.assert_allclose(w, [[OFF + C + 2.0, OFF + C + G]])
    cfg = stretch()
    fc = SignalForecast(cfg, ((0, 500.0),))  # a stretch signal re-anchored on the onset
    w = fc.crossing_windows(0.0, 700.0, 1.0)
    assert np.all(w[:, 1] > w[:, 0])


def test_stretch_forecast_windows_start_before_the_query_end_and_are_never_empty():
    cfg = stretch(queue_delay_s=Pmf(values=(0.0, 50.0), probs=(0.5, 0.5)))  # q_unknown = 55 s: 1 s of green left
    last = 300.0
    fc = SignalForecast(cfg, ((0, last),))
    for t1 in (last + C + 55.0, last + C + 55.5, last + 3 * C + 60.0):
        w = fc.crossing_windows(last, t1, 1.0)
        assert np.all(w[:, 0] < t1) and np.all(w[:, 1] > w[:, 0]), (t1, w)
    w = fc.crossing_windows(last, last + C + 55.0, 1.0)  # the next window would start exactly at t1
    np.testing.assert_allclose(w, [[last + 50.0, last + G]])
    big = dataclasses.replace(cfg, queue_delay_s=Pmf(values=(0.0, 50.9), probs=(0.5, 0.5)))
    w = SignalForecast(big, ((0, last),)).crossing_windows(last, last + 5 * C, 1.0)
    assert np.all(w[:, 1] > w[:, 0])


def test_the_signature_sees_a_tenth_of_a_second_and_the_yellow_margin_but_not_float_noise():
    fc = SignalForecast(sig(), ((0, OFF + 0.3),))
    base = SignalForecast(sig(), ((0, OFF),))
    assert fc.signature(0.0, 150.0, 1.0) != base.signature(0.0, 150.0, 1.0)
    noisy = SignalForecast(sig(), ((0, OFF + 1e-7),))
    noisier = SignalForecast(sig(), ((0, OFF + 4e-7),))
    assert noisy.signature(0.0, 150.0, 1.0) == noisier.signature(0.0, 150.0, 1.0)
    assert base.signature(0.0, 150.0, 1.0, yellow_margin_s=1.0) != base.signature(0.0, 150.0, 1.0)


def test_stretch_windows_that_end_by_the_query_start_are_left_out():
    cfg = stretch()
    last = 300.0
    fc = SignalForecast(cfg, ((0, last),))
    q_unknown = pmf_quantile(cfg.alpha_pmf(), 1.0)  # 7 s
    first_end = last + C + G  # the first forecast window ends here (k = 1: no extension between)
    for t0 in (first_end, first_end + 5.0):
        w = fc.crossing_windows(t0, t0 + 150.0, 1.0)
        assert np.all(w[:, 1] > t0), (t0, w)
        np.testing.assert_allclose(w[0], [last + 2 * C + 2.5 + q_unknown, last + 2 * C + 2.5 + G])  # k = 2: + E[X]
    w = fc.crossing_windows(last + G, last + G + 10.0, 1.0)  # the observed cycle's green ends at t0
    assert w.shape == (0, 2)
    w = fc.crossing_windows(last + 2.0 - 10.0, last + 2.0, 1.0)  # its window starts at t1
    assert w.shape == (0, 2)
