"""Signal phase convention, timelines and the chance-constraint quantile (paper eq. 10-11)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ecoacc.config.scenario import Pmf, SignalConfig, load_scenario
from ecoacc.errors import ConfigError
from ecoacc.models.signals import (
    Phase,
    SignalForecast,
    SignalTimeline,
    pmf_quantile,
    sample_pmf,
)

EPS_S = 1e-6  # [s] "just before" a boundary
PROB_TOL = 1e-9  # [-]
HYP = settings(max_examples=150, deadline=None)


def fixed_signal() -> SignalConfig:
    """Arcadia signal 1: cycle 90 s, red 38 s, yellow 4 s, green 48 s."""
    return load_scenario("arcadia").signals[0]


def adaptive_signal() -> SignalConfig:
    return SignalConfig(
        position_m=100.0,
        cycle_s=100.0,
        red_s=40.0,
        yellow_s=4.0,
        offset_s=7.0,
        queue_delay_s=Pmf(values=(0.0, 1.0, 2.0), probs=(0.3, 0.5, 0.2)),
        adaptive=True,
        red_extension_s=Pmf(values=(0.0, 5.0, 10.0), probs=(0.5, 0.3, 0.2)),
    )


# -- phase convention -------------------------------------------------------------------------


@pytest.mark.parametrize("n", [-2, 0, 1, 7])
def test_phase_at_cycle_boundaries(n: int) -> None:
    cfg = fixed_signal()
    tl = SignalTimeline(cfg)
    g, y = cfg.green_s, cfg.yellow_s
    assert g == 48.0
    t0 = cfg.offset_s + n * cfg.cycle_s
    expected = [
        (0.0, Phase.GREEN),
        (EPS_S, Phase.GREEN),
        (g - EPS_S, Phase.GREEN),
        (g, Phase.YELLOW),
        (g + y - EPS_S, Phase.YELLOW),
        (g + y, Phase.RED),
        (cfg.cycle_s - EPS_S, Phase.RED),
        (cfg.cycle_s, Phase.GREEN),
    ]
    for c, phase in expected:
        assert tl.phase_at(t0 + c) is phase, f"c = {c}"


def test_phase_integer_codes() -> None:
    assert (Phase.GREEN, Phase.YELLOW, Phase.RED) == (0, 1, 2)


def test_phase_durations_over_a_cycle_sum_to_the_program() -> None:
    cfg = fixed_signal()
    tl = SignalTimeline(cfg)
    dt = 0.01
    t = cfg.offset_s + np.arange(0.0, cfg.cycle_s, dt) + dt / 2
    phases = np.array([tl.phase_at(x) for x in t])
    assert np.sum(phases == Phase.GREEN) * dt == pytest.approx(cfg.green_s, abs=1e-6)
    assert np.sum(phases == Phase.YELLOW) * dt == pytest.approx(cfg.yellow_s, abs=1e-6)
    assert np.sum(phases == Phase.RED) * dt == pytest.approx(cfg.red_s, abs=1e-6)


@HYP
@given(
    t_s=st.floats(min_value=-500.0, max_value=2000.0),
    adaptive=st.booleans(),
    seed=st.integers(0, 2**16),
)
def test_time_to_change_is_consistent_with_phase_at(t_s: float, adaptive: bool, seed: int) -> None:
    cfg = adaptive_signal() if adaptive else fixed_signal()
    tl = SignalTimeline.sample(cfg, np.random.default_rng(seed), horizon_s=2500.0)
    ttc = tl.time_to_change_s(t_s)
    assert 0.0 < ttc <= cfg.cycle_s
    now = tl.phase_at(t_s)
    if ttc > 2 * EPS_S:  # (for a sub-ulp ttc, t + ttc / 2 may round onto the boundary)
        assert tl.phase_at(t_s + 0.5 * ttc) is now
        assert tl.phase_at(t_s + ttc - EPS_S) is now
    # (just past the boundary: t + (b - t) may round one ulp short of b)
    assert tl.phase_at(t_s + ttc + EPS_S) is not now


def test_phase_at_green_onset_with_non_integer_program() -> None:
    rng = np.random.default_rng(0)
    for _ in range(500):
        cfg = SignalConfig(
            position_m=10.0,
            cycle_s=float(rng.uniform(30.0, 150.0)),
            red_s=10.0,
            yellow_s=3.3,
            offset_s=float(rng.uniform(-100.0, 100.0)),
        )
        tl = SignalTimeline(cfg)
        onset = tl.green_onset_s(int(rng.integers(-50, 200)))
        assert tl.phase_at(onset) is Phase.GREEN
        assert tl.time_to_change_s(onset) > 0.0
        assert tl.time_to_change_s(math.nextafter(onset, -math.inf)) > 0.0


def test_time_to_change_at_the_boundaries() -> None:
    cfg = fixed_signal()
    tl = SignalTimeline(cfg)
    t0 = cfg.offset_s
    assert tl.time_to_change_s(t0) == pytest.approx(cfg.green_s)
    assert tl.time_to_change_s(t0 + cfg.green_s) == pytest.approx(cfg.yellow_s)
    assert tl.time_to_change_s(t0 + cfg.green_s + cfg.yellow_s) == pytest.approx(cfg.red_s)


# -- windows ------------------------------------------------------------------------------------


def test_green_windows_have_length_g_and_are_spaced_by_the_cycle() -> None:
    cfg = fixed_signal()
    tl = SignalTimeline(cfg)
    t0, t1 = 13.0, 1000.0
    w = tl.green_windows(t0, t1)
    assert w.shape[1] == 2 and len(w) >= int((t1 - t0) // cfg.cycle_s)
    np.testing.assert_allclose(w[:, 1] - w[:, 0], cfg.green_s)
    np.testing.assert_allclose(np.diff(w[:, 0]), cfg.cycle_s)
    np.testing.assert_allclose(np.mod(w[:, 0] - cfg.offset_s, cfg.cycle_s), 0.0, atol=1e-9)
    assert np.all(w[:, 1] > t0) and np.all(w[:, 0] < t1)
    # every green instant of [t0, t1] is inside a window, and nothing else
    for t in np.linspace(t0, t1, 997):
        inside = bool(np.any((w[:, 0] <= t) & (t < w[:, 1])))
        assert inside == (tl.phase_at(t) is Phase.GREEN), t


def test_red_windows_complement_green_and_yellow() -> None:
    cfg = fixed_signal()
    tl = SignalTimeline(cfg)
    r = tl.red_windows(0.0, 500.0)
    np.testing.assert_allclose(r[:, 1] - r[:, 0], cfg.red_s)
    g = tl.green_windows(0.0, 600.0)
    for _r_on, r_end in r:
        assert np.any(np.isclose(g[:, 0], r_end))  # red ends at a green onset


def test_adaptive_timeline_delays_green_by_the_drawn_extension() -> None:
    cfg = adaptive_signal()
    tl = SignalTimeline.sample(cfg, np.random.default_rng(3), horizon_s=3000.0)
    drawn = []
    for n in range(0, 29):
        x = tl.extensions_s[n]
        drawn.append(x)
        start = cfg.offset_s + n * cfg.cycle_s
        assert tl.green_onset_s(n) == pytest.approx(start + x)
        assert tl.green_end_s(n) == pytest.approx(start + cfg.green_s)  # cycle length fixed
        assert tl.phase_at(start + x) is Phase.GREEN
        if x > 0:
            assert tl.phase_at(start + x - EPS_S) is Phase.RED
            assert tl.time_to_change_s(start) == pytest.approx(x)
    assert set(drawn) <= set(cfg.red_extension_s.values)
    assert len(set(drawn)) > 1
    w = tl.green_windows(cfg.offset_s + EPS_S, cfg.offset_s + 29 * cfg.cycle_s - EPS_S)
    np.testing.assert_allclose(w[:, 1] - w[:, 0], cfg.green_s - np.array(drawn))


def test_timeline_with_explicit_extension() -> None:
    cfg = adaptive_signal()
    tl = SignalTimeline(cfg, {3: 7.0})
    start = cfg.offset_s + 3 * cfg.cycle_s
    assert tl.phase_at(start + 6.9) is Phase.RED
    assert tl.phase_at(start + 7.0) is Phase.GREEN
    assert tl.green_onset_s(4) == pytest.approx(start + cfg.cycle_s)  # other cycles unchanged


def test_sampled_extensions_follow_the_pmf() -> None:
    cfg = adaptive_signal()
    draws = sample_pmf(cfg.red_extension_s, np.random.default_rng(11), size=20_000)
    for v, p in zip(cfg.red_extension_s.values, cfg.red_extension_s.probs, strict=True):
        assert np.mean(draws == v) == pytest.approx(p, abs=0.015)  # ~4.5 sigma at n = 20000


def test_fixed_time_sample_has_no_extensions() -> None:
    tl = SignalTimeline.sample(fixed_signal(), np.random.default_rng(0), horizon_s=1000.0)
    assert tl.extensions_s == {}


# -- chance-constraint quantile -----------------------------------------------------------------


@st.composite
def pmfs(draw: st.DrawFn) -> Pmf:
    n = draw(st.integers(1, 8))
    values = draw(st.lists(st.integers(0, 60), min_size=n, max_size=n, unique=True))
    weights = draw(
        st.lists(st.integers(0, 20), min_size=n, max_size=n).filter(lambda w: sum(w) > 0)
    )
    total = sum(weights)
    return Pmf(values=tuple(float(v) / 4 for v in values), probs=tuple(w / total for w in weights))


def cdf(pmf: Pmf, x: float) -> float:
    return math.fsum(p for v, p in zip(pmf.values, pmf.probs, strict=True) if v <= x)


@HYP
@given(pmf=pmfs(), eta=st.floats(min_value=0.0, max_value=1.0))
def test_quantile_is_the_smallest_support_value_meeting_eta(pmf: Pmf, eta: float) -> None:
    q = pmf_quantile(pmf, eta)
    assert cdf(pmf, q) >= eta - PROB_TOL  # P(alpha <= q) >= eta
    if eta == 0.0:
        assert q == 0.0
        return
    assert q in pmf.values
    for v in pmf.values:
        if v < q:
            assert cdf(pmf, v) < eta, f"{v} < {q} already meets eta = {eta}"


@HYP
@given(pmf=pmfs(), e1=st.floats(0.0, 1.0), e2=st.floats(0.0, 1.0))
def test_quantile_increases_with_reliability(pmf: Pmf, e1: float, e2: float) -> None:
    lo, hi = sorted((e1, e2))
    assert pmf_quantile(pmf, lo) <= pmf_quantile(pmf, hi)


@pytest.mark.parametrize(
    ("eta", "q_s"),
    [
        (0.0, 0.0),
        (0.05, 0.0),
        (0.064, 0.0),
        (0.1, 1.0),
        (0.354, 1.0),
        (0.5, 2.0),
        (0.694, 2.0),
        (0.9, 3.0),
        (0.928, 3.0),
        (0.95, 4.0),
        (1.0, 4.0),
    ],
)
def test_quantile_of_arcadia_signal7(eta: float, q_s: float) -> None:
    """CDF of signal 7's alpha: 0.064, 0.354, 0.694, 0.928, 1 at 0, 1, 2, 3, 4 s."""
    assert pmf_quantile(load_scenario("arcadia").signals[6].queue_delay_s, eta) == q_s


def test_quantile_ignores_zero_probability_tail() -> None:
    pmf = Pmf(values=(0.0, 1.0, 9.0), probs=(0.5, 0.5, 0.0))
    assert pmf_quantile(pmf, 1.0) == 1.0


# -- forecast crossing windows ----------------------------------------------------------------


@pytest.mark.parametrize("eta", [0.0, 0.5, 0.9, 1.0])
def test_fixed_time_crossing_windows_start_at_onset_plus_quantile(eta: float) -> None:
    cfg = fixed_signal()
    q = pmf_quantile(cfg.queue_delay_s, eta)
    t0, t1 = 0.0, 800.0
    cw = SignalForecast(cfg).crossing_windows(t0, t1, eta)
    gw = SignalTimeline(cfg).green_windows(t0, t1)
    # the same cycles (a window whose start moved past t1 drops out)
    gw = gw[gw[:, 0] + q < t1]
    np.testing.assert_allclose(cw[:, 0], gw[:, 0] + q)
    np.testing.assert_allclose(cw[:, 1], gw[:, 1])


def test_adaptive_crossing_windows_use_the_combined_quantile_until_onset_is_known() -> None:
    cfg = adaptive_signal()
    eta = 0.9
    q_alpha = pmf_quantile(cfg.alpha_pmf(), eta)
    q_queue = pmf_quantile(cfg.queue_delay_s, eta)
    assert q_alpha > q_queue  # the unknown extension widens the margin
    observed_onset = cfg.offset_s + 2 * cfg.cycle_s + 5.0
    fc = SignalForecast(cfg, known_onsets_s=((2, observed_onset),))
    cw = fc.crossing_windows(cfg.offset_s + EPS_S, cfg.offset_s + 4 * cfg.cycle_s - EPS_S, eta)
    assert len(cw) == 4
    for n, (start, end) in enumerate(cw):
        nominal = cfg.offset_s + n * cfg.cycle_s
        assert end == pytest.approx(nominal + cfg.green_s)
        expected = observed_onset + q_queue if n == 2 else nominal + q_alpha
        assert start == pytest.approx(expected)


def test_alpha_pmf_of_adaptive_signal_is_the_convolution() -> None:
    cfg = adaptive_signal()
    alpha = cfg.alpha_pmf()
    assert sum(alpha.probs) == pytest.approx(1.0, abs=PROB_TOL)
    assert alpha.mean == pytest.approx(cfg.queue_delay_s.mean + cfg.red_extension_s.mean, abs=1e-12)
    assert alpha.std == pytest.approx(
        math.hypot(cfg.queue_delay_s.std, cfg.red_extension_s.std), abs=1e-12
    )


def test_forecast_signature_changes_with_knowledge() -> None:
    cfg = adaptive_signal()
    a = SignalForecast(cfg).signature(0.0, 500.0, 0.9)
    b = SignalForecast(cfg, known_onsets_s=((1, cfg.offset_s + cfg.cycle_s),)).signature(
        0.0, 500.0, 0.9
    )
    assert a != b
    assert a == SignalForecast(cfg).signature(0.0, 500.0, 0.9)


# -- stretch model (uncoordinated actuated controllers) ----------------------------------------------
def stretch_signal(ext: Pmf | None = None) -> SignalConfig:
    return dataclasses.replace(adaptive_signal(), red_extension_model="stretch",
                               red_extension_s=ext or adaptive_signal().red_extension_s)


@HYP
@given(seed=st.integers(0, 2**16))
def test_stretch_timeline_keeps_the_green_and_stretches_the_cycle(seed: int) -> None:
    cfg = stretch_signal()
    tl = SignalTimeline.sample(cfg, np.random.default_rng(seed), horizon_s=3000.0)
    for n in range(-3, 25):
        x = tl.extensions_s.get(n, 0.0)
        on, end = tl.green_onset_s(n), tl.green_end_s(n)
        assert end - on == pytest.approx(cfg.green_s, abs=1e-9)  # the green is never shortened
        assert tl.cycle_start_s(n + 1) - tl.cycle_start_s(n) == pytest.approx(cfg.cycle_s + x, abs=1e-9)
        assert tl.cycle_index(on + EPS_S) == n and tl.cycle_index(tl.cycle_start_s(n)) == n
        assert tl.phase_at(on - EPS_S) is Phase.RED and tl.phase_at(on + EPS_S) is Phase.GREEN
        assert tl.phase_at(end + EPS_S) is Phase.YELLOW
        assert tl.phase_at(end + cfg.yellow_s + EPS_S) is Phase.RED
    # the drift accumulates: cycle 20 starts the sum of the extensions of cycles 0..19 late
    drift = sum(tl.extensions_s.get(n, 0.0) for n in range(20))
    assert tl.cycle_start_s(20) - (cfg.offset_s + 20 * cfg.cycle_s) == pytest.approx(drift, abs=1e-9)


@HYP
@given(t_s=st.floats(min_value=-500.0, max_value=2000.0), seed=st.integers(0, 2**16))
def test_stretch_time_to_change_is_consistent_with_phase_at(t_s: float, seed: int) -> None:
    cfg = stretch_signal()
    tl = SignalTimeline.sample(cfg, np.random.default_rng(seed), horizon_s=2500.0)
    ttc = tl.time_to_change_s(t_s)
    now = tl.phase_at(t_s)
    assert 0.0 < ttc <= cfg.red_s + cfg.red_extension_s.max + 1e-9 or now is not Phase.RED
    if ttc > 2 * EPS_S:
        assert tl.phase_at(t_s + 0.5 * ttc) is now
    assert tl.phase_at(t_s + ttc + EPS_S) is not now


def test_stretch_forecast_re_anchors_on_the_latest_observed_onset() -> None:
    cfg = stretch_signal()
    eta = 0.9
    q_known = pmf_quantile(cfg.queue_delay_s, eta)
    q_unknown = pmf_quantile(cfg.alpha_pmf(), eta)
    mean_x = float(np.dot(cfg.red_extension_s.values, cfg.red_extension_s.probs))
    last = 1234.5  # far off the offset grid (7 + n * 100)
    fc = SignalForecast(cfg, ((3, 1000.0), (5, last)))
    w = fc.crossing_windows(last - 1.0, last + 3.5 * cfg.cycle_s, eta)
    g, c = cfg.green_s, cfg.cycle_s
    expect = [(last + q_known, last + g)]
    for k in (1, 2, 3):
        on = last + k * c + (k - 1) * mean_x
        expect.append((on + q_unknown, on + g))
    np.testing.assert_allclose(w, np.asarray(expect), atol=1e-9)
    # without any observed onset the forecast is the nominal program (as for fixed-cycle signals)
    nominal = SignalForecast(dataclasses.replace(cfg, red_extension_model="fixed-cycle"))
    np.testing.assert_allclose(SignalForecast(cfg).crossing_windows(0.0, 500.0, eta),
                               nominal.crossing_windows(0.0, 500.0, eta))


def test_stretch_timeline_with_only_negative_cycle_extensions_keeps_cycle_0_on_its_offset() -> None:
    cfg = stretch_signal()
    tl = SignalTimeline(cfg, {-3: 5.0})
    assert tl.cycle_start_s(0) == pytest.approx(cfg.offset_s, abs=1e-12)
    assert tl.cycle_start_s(-3) == pytest.approx(cfg.offset_s - 3 * cfg.cycle_s - 5.0, abs=1e-12)
    assert tl.cycle_start_s(-2) - tl.cycle_start_s(-3) == pytest.approx(cfg.cycle_s + 5.0, abs=1e-12)


def test_unknown_red_extension_model_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="red_extension_model"):
        dataclasses.replace(adaptive_signal(), red_extension_model="coordinated")
