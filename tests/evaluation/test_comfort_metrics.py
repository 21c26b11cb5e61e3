"""The ISO 15622 comfort evaluation (``episode_metrics``) on scripted acceleration profiles.

Oracle: the standard's numbers (2 s average deceleration <= 3.5 m/s^2 at 20 m/s and above, 5.0 at
5 m/s and below; 2 s average acceleration <= 2.0 ... 4.0 m/s^2; 1 s average negative jerk <= 2.5
... 5.0 m/s^3, linear in between) and the profiles' own arithmetic; the averages are recomputed
here with plain loops. Each profile starts with 4 s of cruising, past the initial transient.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.evaluation.metrics import COMFORT_TOL, episode_metrics

DT = 0.2
CRUISE_STEPS = 20  # 4 s


@pytest.fixture(scope="module")
def sc():
    return load_scenario("arcadia")


def profile(v0: float, *segments: tuple[float, float]):
    """Rows after each step: 4 s at v0, then each (acceleration, duration) segment, then 2 s
    cruising. Returns t, v, a."""
    acc = [0.0] * CRUISE_STEPS
    for a, dur in segments:
        acc += [a] * int(round(dur / DT))
    acc += [0.0] * 10
    a = np.array(acc)
    v = v0 + np.cumsum(a) * DT
    t = (np.arange(len(a)) + 1) * DT
    return t, v, a


def metrics(sc, t, v, a, gap=None, lead=None, sources=None):
    n = len(t)
    gap = np.full(n, np.nan) if gap is None else np.asarray(gap, dtype=float)
    lead = np.full(n, np.nan) if lead is None else np.asarray(lead, dtype=float)
    return episode_metrics(sc, t, v, a, gap, lead, sources or ["mpc"] * n)


def avg(x, n):
    """Trailing mean over n samples (fewer at the start), by hand."""
    return np.array([np.mean(x[max(0, k - n + 1):k + 1]) for k in range(len(x))])


def test_a_short_hard_burst_is_within_the_2_s_average_deceleration(sc):
    """6 m/s^2 for 1 s at 20 m/s: the 2 s average peaks at 3.0 m/s^2 <= 3.5 (but the braking
    builds up within a step: a jerk exceedance, and only that)."""
    t, v, a = profile(20.0, (-6.0, 1.0))
    m = metrics(sc, t, v, a)
    assert "decel" not in m["comfort_detail"] and "jerk" in m["comfort_detail"]
    assert m["peak_decel_mps2"] == pytest.approx(6.0)


def test_sustained_braking_beyond_the_limit_is_flagged_with_its_details(sc):
    """From 30 m/s, braking built up at 2 m/s^3 to 4.8 m/s^2, then 5 m/s^2 for 2 s: the first
    step whose 2 s average exceeds the limit at its speed is reported, with the number of such
    steps."""
    ramp = [(-0.4 * (k + 1), DT) for k in range(12)]  # 0 -> -4.8 at 2 m/s^3
    t, v, a = profile(30.0, *ramp, (-5.0, 2.0))
    m = metrics(sc, t, v, a)
    dec = m["comfort_detail"]["decel"]
    limit = 5.0 + (3.5 - 5.0) * np.clip((v - 5.0) / 15.0, 0.0, 1.0)
    over = -avg(a, 10) > limit * (1 + COMFORT_TOL)
    k = int(np.flatnonzero(over)[0])
    assert dec["steps"] == int(over.sum()) and dec["first_t_s"] == pytest.approx(t[k])
    assert dec["value"] == pytest.approx(-avg(a, 10)[k]) and dec["limit"] == pytest.approx(limit[k])
    assert dec["v_mps"] == pytest.approx(v[k]) and m["comfort_exceedance"]
    assert "jerk" not in m["comfort_detail"]  # 2 m/s^3 < 2.5 ... 5.0


def test_acceleration_is_held_to_its_2_s_average_limit(sc):
    """From 5 m/s at 3.5 m/s^2: the limit 4 - 2 (v - 5) / 15 falls below 3.5 above 8.75 m/s;
    a 1 s burst at 3.5 m/s^2 averages 1.75 over 2 s, within any limit."""
    t, v, a = profile(5.0, (3.5, 3.0))
    m = metrics(sc, t, v, a)
    assert "accel" in m["comfort_detail"] and m["comfort_detail"]["accel"]["v_mps"] > 8.75
    t, v, a = profile(5.0, (3.5, 1.0))
    assert "accel" not in metrics(sc, t, v, a)["comfort_detail"]


def test_only_negative_jerk_is_limited(sc):
    """From 30 m/s (above 20 m/s the limit is 2.5 m/s^3): braking built up at 3 m/s^3 is
    flagged, at 1.5 m/s^3 not; releasing the brake at once (+15 m/s^3 for a step, at about
    24 m/s) is no negative jerk, only an absolute one."""
    build = lambda rate: [(-rate * DT * (k + 1), DT) for k in range(int(round(3.0 / rate / DT)))]  # noqa: E731
    t, v, a = profile(30.0, *build(3.0), (-3.0, 1.0))
    assert "jerk" in metrics(sc, t, v, a)["comfort_detail"]
    t, v, a = profile(30.0, *build(1.5), (-3.0, 1.0))  # then the release at the end of profile()
    m = metrics(sc, t, v, a)
    assert "jerk" not in m["comfort_detail"] and m["abs_jerk_exceedance_steps"] > 0
    assert m["max_abs_jerk_1s_mps3"] == pytest.approx(3.0, abs=1e-9)  # 15 m/s^3 for one of 5 steps


def _hard_stop(sc):
    """6 m/s^2 for 1.6 s from 20 m/s, built up at 2.5 m/s^3 so that only the deceleration can
    exceed a limit."""
    ramp = [(-0.5 * (k + 1), DT) for k in range(12)]
    return profile(20.0, *ramp, (-6.0, 1.6))


def test_braking_a_closing_lead_requires_is_emergency_braking(sc):
    """A standing car kept 5 m ahead (2 m beyond d_min) needs v^2 / 4 > 3.5 m/s^2 while the ego
    is above 3.7 m/s, i.e. all through its braking from 20 m/s: the hard braking is an
    emergency, exempt; 80 m ahead it needs at most 20^2 / 154 = 2.6 and the same braking is a
    comfort exceedance."""
    t, v, a = _hard_stop(sc)
    n = len(t)
    assert "decel" in metrics(sc, t, v, a)["comfort_detail"]
    lead = np.zeros(n)
    near = metrics(sc, t, v, a, gap=np.full(n, 5.0), lead=lead)
    assert "decel" not in near["comfort_detail"] and near["emergency_steps"] > 0
    far = metrics(sc, t, v, a, gap=np.full(n, 80.0), lead=lead)
    assert "decel" in far["comfort_detail"] and far["emergency_steps"] == 0


def test_a_lead_braking_hard_to_a_stop_makes_it_an_emergency(sc):
    """Lead and ego at 20 m/s, 12 m apart: no closing speed, but a lead braking at 6 m/s^2
    stops within 33.3 m, so keeping d_min needs 400 / (2 (12 - 3 + 33.3)) = 4.7 > 3.5 m/s^2; a
    lead slowing at 1 m/s^2 (stops within 200 m) needs 0.96 and exempts nothing."""
    t, v, a = _hard_stop(sc)
    n = len(t)
    for decel, exempt in ((6.0, True), (1.0, False)):
        lead = np.full(n, 20.0)
        k0 = CRUISE_STEPS - 5
        lead[k0:] = np.maximum(20.0 - decel * DT * np.arange(1, n - k0 + 1), 0.0)
        m = metrics(sc, t, v, a, gap=np.full(n, 12.0), lead=lead)
        assert ("decel" not in m["comfort_detail"]) is exempt, decel


def test_hard_braking_in_the_first_seconds_is_a_transient(sc):
    """A drawn start may need hard braking at once: 6 m/s^2 in the first second is exempt."""
    a = np.array([-6.0] * 5 + [0.0] * 30)
    v = 20.0 + np.cumsum(a) * DT
    t = (np.arange(len(a)) + 1) * DT
    m = metrics(sc, t, v, a)
    assert "decel" not in m["comfort_detail"] and m["emergency_steps"] > 0


def test_the_time_gap_counts_only_when_moving(sc):
    t = np.arange(1, 6) * DT
    v = np.array([10.0, 10.0, 1.0, 0.5, 12.0])
    gap = np.array([20.0, 25.0, 0.5, 0.2, 36.0])
    m = metrics(sc, t, v, np.zeros(5), gap=gap, lead=v)
    assert m["min_time_gap_s"] == pytest.approx(2.0)  # 1.0 and 0.5 m/s are not moving
    assert metrics(sc, t, v, np.zeros(5))["min_time_gap_s"] is None


def test_an_empty_episode_has_empty_metrics(sc):
    m = episode_metrics(sc, [], [], [], [], [], [])
    assert m == {"comfort_exceedance": False, "comfort_exceedance_steps": 0, "comfort_detail": {},
                 "min_time_gap_s": None, "emergency_steps": 0, "peak_decel_mps2": 0.0,
                 "max_abs_jerk_1s_mps3": 0.0}


def test_accelerating_only_has_no_peak_deceleration(sc):
    t, v, a = profile(5.0, (1.0, 2.0))
    m = metrics(sc, t, v, a)
    assert m["peak_decel_mps2"] == 0.0 and not m["comfort_exceedance"] and m["comfort_exceedance_steps"] == 0


# ---- the emergency classification at its thresholds (ISO 3.5 m/s^2, pad 2 s = 10 steps) -------

def _braking_lead_rows(required_mps2):
    """Four rows 0.2 s apart: ego at 15 m/s, lead from 15 m/s braking at 5 m/s^2, its gap chosen
    so that at row 3 (the first with 0.6 s of lead history) the braking-lead rule
    v^2 / (2 (gap - d_min + vl^2 / (2 a))) asks exactly ``required_mps2``."""
    t = np.array([0.0, 0.2, 0.4, 0.6]) + 10.0
    vl = 15.0 - 5.0 * (t - 10.0)
    g3 = 225.0 / (2.0 * required_mps2) + 3.0 - 12.0**2 / 10.0
    gap = g3 + 0.9 - 2.5 * (t - 10.0) ** 2
    return t, np.full(4, 15.0), np.zeros(4), gap, vl


@pytest.mark.parametrize(("required", "steps"), [(3.6, 4), (3.4, 0)])
def test_a_braking_lead_is_an_emergency_exactly_above_the_iso_deceleration(sc, required, steps):
    t, v, a, gap, vl = _braking_lead_rows(required)
    closing_rule = (15.0 - vl[3]) ** 2 / (2.0 * (gap[3] - 3.0))
    assert closing_rule < 1.0  # the constant-speed rule alone asks far less
    assert metrics(sc, t, v, a, gap, vl)["emergency_steps"] == steps


@pytest.mark.parametrize(("required", "steps"), [(3.6, 1 + 2 * 10), (3.4, 0)])
def test_a_closing_lead_is_an_emergency_exactly_above_the_iso_deceleration(sc, required, steps):
    """One row, mid-episode, where a lead 4 m/s slower asks 16 / (2 room) = ``required``: that
    row and 10 rows (2 s) either side are emergency."""
    t, v, a = profile(15.0, (0.0, 6.0))
    n = len(t)
    gap, vl = np.full(n, np.nan), np.full(n, np.nan)
    k = 25
    gap[k], vl[k] = 3.0 + 16.0 / (2.0 * required), 11.0
    assert metrics(sc, t, v, a, gap, vl)["emergency_steps"] == steps


def test_a_faster_lead_close_ahead_is_no_emergency(sc):
    t, v, a = profile(15.0, (0.0, 2.0))
    n = len(t)
    assert metrics(sc, t, v, a, np.full(n, 3.05), np.full(n, 16.0))["emergency_steps"] == 0


@pytest.mark.parametrize(("t_hard", "a_hard", "steps"), [(1.0, -4.0, 5 + 1 + 10), (1.0, -3.5, 0), (2.0, -4.0, 0)])
def test_hard_braking_is_a_transient_only_strictly_within_the_first_2_s(sc, t_hard, a_hard, steps):
    """Rows from t0 = 100 s: braking harder than 3.5 m/s^2 at 1 s is the initial transient
    (emergency: that row dilated 10 rows each side, the first rows cut off); at exactly 3.5 it is
    not; at exactly 2 s it is past the transient."""
    t = 100.0 + 0.2 * np.arange(40)
    a = np.zeros(40)
    k = int(round(t_hard / 0.2))
    a[k] = a_hard
    v = np.full(40, 15.0)
    assert metrics(sc, t, v, a)["emergency_steps"] == steps


def test_a_short_acceleration_burst_is_within_the_2_s_average(sc):
    """0.4 s at 3 m/s^2 at 25 m/s (limit 2): the 2 s average is 0.6."""
    t, v, a = profile(25.0, (3.0, 0.4))
    m = metrics(sc, t, np.full(len(t), 25.0), a)
    assert "accel" not in m["comfort_detail"]  # (its abrupt end is a jerk exceedance)


@pytest.mark.parametrize(("fraction", "flagged"), [(0.99, False), (1.01, False), (1.03, True)])
def test_the_deceleration_limit_has_a_2_percent_tolerance(sc, fraction, flagged):
    t, _, a = profile(25.0, (-3.5 * fraction, 4.0))
    m = metrics(sc, t, np.full(len(t), 25.0), a)
    assert ("decel" in m["comfort_detail"]) is flagged  # (the step into it is a jerk exceedance)


def test_an_acceleration_exceedance_alone_is_an_exceedance(sc):
    t, _, a = profile(25.0, (2.5, 4.0))
    m = metrics(sc, t, np.full(len(t), 25.0), a)
    assert set(m["comfort_detail"]) == {"accel"} and m["comfort_exceedance"] is True
    assert m["comfort_exceedance_steps"] == m["comfort_detail"]["accel"]["steps"]


def test_a_jerk_exceedance_reports_its_magnitude(sc):
    t, v, a = profile(25.0, (-3.0, 0.2), (0.0, 2.0))  # -3 m/s^2 in one step: -15 m/s^3 for a step
    m = metrics(sc, t, np.full(len(t), 25.0), a)
    d = m["comfort_detail"]["jerk"]
    assert d["value"] == pytest.approx(3.0, abs=1e-9) and d["limit"] == pytest.approx(2.5, abs=1e-12)


def test_smooth_driving_has_no_absolute_jerk_exceedance(sc):
    t, v, a = profile(15.0, (0.5, 2.0), (-0.5, 2.0))
    assert metrics(sc, t, v, a)["abs_jerk_exceedance_steps"] == 0
