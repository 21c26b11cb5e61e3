"""What the planner learns of an actuated signal (``learn_actuated_history``) and the crossing
windows it plans on from live SPaT (``live_crossing_windows``), checked against the truth of
episodes the history never saw:

- the empirical quantiles against their definitions, by enumeration over every sample;
- the learned durations and end-time excesses against a fresh timeline of another seed: the
  end reached with probability eta is reached in at least eta of that timeline's broadcasts
  (3 standard errors), for fully actuated and coordinated-actuated signals;
- the chance constraint of the windows: over every 0.5 s of two fresh hours, a vehicle crossing
  at a window edge the windows claim (the end of a green with a known end, the next green
  onset) finds the signal green in at least eta of the broadcasts;
- the windows are ordered and disjoint; fixed-time signals never get a live forecast.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecoacc.config.scenario import ActuationConfig, SignalConfig
from ecoacc.models.actuated import (
    ActuatedTimeline,
    LiveTiming,
    learn_actuated_history,
    live_crossing_windows,
    lower_quantile,
    upper_quantile,
)
from ecoacc.models.signals import Phase, SignalForecast

SHEET = dict(position_m=100.0, cycle_s=90.0, red_s=38.0, yellow_s=4.0, offset_s=7.0)  # green 48 s
ETA = 0.9
FRESH_SEED = 4242  # not the history's seed


def _signal(control, **act):
    return SignalConfig(**SHEET, control=control, actuation=ActuationConfig(**act))


def _live(tl: ActuatedTimeline, t: float) -> LiveTiming:
    lo, hi, _ = tl.spat_timing(t)
    return LiveTiming(t, tl.phase_at(t), t + lo, t + hi if math.isfinite(hi) else None)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("eta", [0.0, 0.1, 0.5, 0.9, 1.0])
def test_quantiles_are_their_definitions(seed, eta):
    xs = np.sort(np.random.default_rng(seed).integers(0, 6, size=int(7 + 5 * seed)).astype(float))
    n = len(xs)
    ok_lo = [x for x in xs if np.count_nonzero(xs >= x) / n >= eta - 1e-12]
    ok_hi = [x for x in xs if np.count_nonzero(xs <= x) / n >= eta - 1e-12]
    assert lower_quantile(xs, eta) == max(ok_lo)
    assert upper_quantile(xs, eta) == min(ok_hi)


@pytest.mark.parametrize("control, act", [
    ("actuated", {}),
    ("actuated", dict(main_flow_vph=900.0, side_flow_vph=150.0)),
    ("coordinated", dict(side_flow_vph=500.0)),
])
def test_the_learned_bounds_hold_on_a_history_it_never_saw(control, act):
    cfg = _signal(control, **act)
    h = learn_actuated_history(cfg)
    assert len(h.green_s) > 50 and np.all(np.diff(h.green_s) >= 0.0)
    tl = ActuatedTimeline.sample(cfg, np.random.default_rng(FRESH_SEED), 0.0, 7200.0)
    cyc = [c for c in tl.cycles if math.isfinite(c.g_end) and c.next_g_on < 7000.0]
    green = np.array([c.g_end - c.g_on for c in cyc])
    red = np.array([c.next_g_on - c.g_end - cfg.yellow_s for c in cyc])
    se = 3.0 * math.sqrt(ETA * (1 - ETA) / len(cyc))
    assert np.mean(green >= lower_quantile(h.green_s, ETA)) >= ETA - se
    assert np.mean(red <= upper_quantile(h.red_s, ETA)) >= ETA - se
    assert np.mean(red >= lower_quantile(h.red_s, ETA)) >= ETA - se
    # the true end of the current phase against min + the learned excess, per kind of broadcast
    hits = {"lo": [], "hi": []}
    for t in np.arange(0.0, 7000.0, 0.5):
        live = _live(tl, t)
        if live.phase == Phase.YELLOW or live.exact:
            continue
        ex = h.excess(live.phase, live.max_end_s is not None)
        if len(ex) == 0:
            continue
        true = t + tl.time_to_change_s(t)
        hits["lo"].append(true >= live.min_end_s + lower_quantile(ex, ETA) - 1e-9)
        hits["hi"].append(true <= live.min_end_s + upper_quantile(ex, ETA) + 1e-9)
    n_eff = len(hits["lo"]) / 40.0  # broadcasts within a phase are correlated: count ~ phases
    se = 3.0 * math.sqrt(ETA * (1 - ETA) / n_eff)
    assert np.mean(hits["lo"]) >= ETA - se
    assert np.mean(hits["hi"]) >= ETA - se


@pytest.mark.parametrize("control", ["actuated", "coordinated"])
def test_the_windows_keep_the_chance_constraint_on_a_fresh_history(control):
    """Every window edge the windows claim holds in >= eta of the broadcasts of a fresh history:
    the signal is green just before a claimed end and just after a claimed start (no queue
    delay, no usable yellow here)."""
    cfg = _signal(control)
    h = learn_actuated_history(cfg)
    tl = ActuatedTimeline.sample(cfg, np.random.default_rng(FRESH_SEED + 1), 0.0, 7200.0)
    ok_start, ok_end, unclaimed = [], [], 0
    for t in np.arange(0.0, 7000.0, 0.5):
        live = _live(tl, t)
        w = live_crossing_windows(cfg, h, live, t, t + 400.0, ETA, 0.0, 0.0)
        assert len(w) and np.all(w[:, 1] > w[:, 0]) and np.all(w[1:, 0] >= w[:-1, 1])
        assert w[-1, 1] > t + 400.0  # nothing is claimed beyond the next green onset
        for a, b in w:
            if a > t:
                ok_start.append(tl.phase_at(a + 1e-6) == Phase.GREEN)
            if b < t + 400.0:
                ok_end.append(tl.phase_at(b - 1e-6) == Phase.GREEN)
        unclaimed += len(w) == 1 and w[0, 0] <= t  # a resting green: no window claimed
    assert unclaimed > 0 if control == "actuated" else True
    for ok in (ok_start, ok_end):
        assert len(ok) > 1000
        n_eff = len(ok) / 40.0  # broadcasts within a phase are correlated: count ~ phases
        assert np.mean(ok) >= ETA - 3.0 * math.sqrt(ETA * (1 - ETA) / n_eff)


def test_an_exact_broadcast_gives_the_exact_window_edge():
    cfg = _signal("actuated")
    h = learn_actuated_history(cfg)
    red = live_crossing_windows(cfg, h, LiveTiming(10.0, Phase.RED, 17.0, 17.0), 10.0, 200.0, ETA, 2.0, 1.0)
    assert red.tolist() == [[17.0 + 2.0, 201.0]]  # the exact onset + the queue delay, then unclaimed
    green = live_crossing_windows(cfg, h, LiveTiming(10.0, Phase.GREEN, 30.0, 30.0), 10.0, 200.0, ETA, 2.0, 1.0)
    r_hi = upper_quantile(h.red_s, ETA)
    assert np.allclose(green, [[10.0, 31.0], [30.0 + cfg.yellow_s + r_hi + 2.0, 201.0]])
    resting = live_crossing_windows(cfg, h, LiveTiming(10.0, Phase.GREEN, 13.0, None), 10.0, 200.0, ETA, 2.0, 1.0)
    assert resting.tolist() == [[10.0, 201.0]]


def test_a_fixed_signal_is_never_planned_live():
    cfg = SignalConfig(**SHEET)
    with pytest.raises(ValueError, match="actuated"):
        learn_actuated_history(cfg)
    sheet = SignalForecast(cfg).crossing_windows(0.0, 300.0, ETA)
    assert np.array_equal(SignalForecast(cfg, live=None).crossing_windows(0.0, 300.0, ETA), sheet)


def _fixed_green_history(green_s=30.0, reds_s=(20.0, 21.0, 22.0, 23.0, 24.0, 25.0, 25.0, 25.0, 25.0, 25.0)):
    from ecoacc.models.actuated import history_from_broadcasts

    red = list(reds_s)
    # red broadcasts: the true end came 0..5 s after minEndTime (the red less 20 s)
    reds = [(Phase.RED, 10.0, 25.0, 10.0 + x - 20.0) for x in red]
    return history_from_broadcasts(reds + [(Phase.GREEN, 5.0, 5.0, 5.0)], [green_s] * len(red), red,
                                   seed=1, horizon_s=100.0)


def test_a_history_learns_durations_and_excess_from_its_broadcasts():
    from ecoacc.models.actuated import history_from_broadcasts

    h = history_from_broadcasts([
        (Phase.RED, 10.0, 25.0, 13.0),  # excess 3
        (Phase.RED, 10.0, 25.0, math.inf),  # its end never came: skipped
        (Phase.GREEN, 5.0, 5.0, 5.0),  # exact: skipped
        (Phase.GREEN, 4.0, math.nan, 9.0),  # resting: excess 5
        (Phase.GREEN, 4.0, 20.0, 6.0),  # called: excess 2
        (Phase.YELLOW, 3.0, 3.0, 3.0),  # skipped
    ], [31.0, 30.0], [22.0], seed=7, horizon_s=50.0)
    assert h.red_s.tolist() == [22.0] and h.green_s.tolist() == [30.0, 31.0]
    assert h.excess_red_s.tolist() == [3.0]
    assert h.excess_green_resting_s.tolist() == [5.0] and h.excess_green_called_s.tolist() == [2.0]
    assert (h.seed, h.horizon_s) == (7, 50.0)
    assert not h.fixed_green and _fixed_green_history().fixed_green


def test_a_fixed_green_carries_the_onset_bounds_over_the_next_cycles():
    """Greens that all last G = 30 s, reds of 20-25 s: from a green ending at 10 (yellow 4),
    the next onset lies in [10 + 4 + R_lo, 10 + 4 + R_hi], its green is claimed from the upper
    bound + the queue delay to the lower bound + G (+ the usable yellow), and so on while the
    spread leaves a window."""
    cfg = _signal("actuated")
    h = _fixed_green_history()
    r_lo, r_hi = lower_quantile(h.red_s, ETA), upper_quantile(h.red_s, ETA)
    assert (r_lo, r_hi) == (21.0, 25.0)  # 9 of 10 reds >= 21 s, 9 of 10 <= 25 s
    q, yu, Y = 2.0, 1.0, cfg.yellow_s
    w = live_crossing_windows(cfg, h, LiveTiming(0.0, Phase.GREEN, 10.0, 10.0), 0.0, 200.0, ETA, q, yu)
    lo, hi, want = 10.0 + Y + r_lo, 10.0 + Y + r_hi, [(0.0, 10.0 + yu)]
    while hi + q < 200.0 and lo + 30.0 + yu > hi + q:
        want.append((hi + q, lo + 30.0 + yu))
        lo, hi = lo + 30.0 + Y + r_lo, hi + 30.0 + Y + r_hi
    want.append((hi + q, 201.0))
    want = [ab for ab in want if ab[0] < 200.0]  # what starts beyond the horizon is not planned on
    assert len(want) == 4  # the green now and three more (the spread grows 4 s a cycle)
    assert np.allclose(w, want)
    # a red now: the onset from min + the excess bounds (1 and 5 s here)
    w = live_crossing_windows(cfg, h, LiveTiming(0.0, Phase.RED, 12.0, 27.0), 0.0, 60.0, ETA, q, yu)
    assert np.allclose(w[0], [12.0 + 5.0 + q, 12.0 + 1.0 + 30.0 + yu])
    # greens of the built-in controller vary: nothing is claimed after the next onset
    hv = learn_actuated_history(cfg)
    assert not hv.fixed_green
    w = live_crossing_windows(cfg, hv, LiveTiming(0.0, Phase.GREEN, 10.0, 10.0), 0.0, 200.0, ETA, q, yu)
    assert len(w) == 2 and w[-1, 1] == 201.0
