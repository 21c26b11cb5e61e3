"""The ground-truth metrics' rules at their boundaries (``ecoacc.evaluation.metrics``), with
numbers exact in binary: speeding (above the limit by more than 0.5 m/s, zones from the first
metre, samples without a position left out), the lead's deceleration (window 0.6 s; a gap step
of exactly 2 m is the same lead), the moving averages of the comfort check, the swept contacts
between samples (a lead gains at most 4 m/s^2 x dt^2 / 2; a sample within 2 m of the swept
position is the same car) and the d_min stretches (a contact is not a breach).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecoacc.config.scenario import RoadConfig, SpeedZone, load_scenario
from ecoacc.evaluation.metrics import (
    LEAD_ACCEL_BOUND_MPS2,
    SPEEDING_TOL_MPS,
    _moving_average,
    d_min_breaches,
    lead_decel_mps2,
    speeding,
    swept_gaps,
)
from ecoacc.models.kinematics import NEW_LEAD_JUMP_M

SC = load_scenario("arcadia").replace(road=RoadConfig(length_m=500.0, speed_limit_mps=15.0), signals=())


# ---- speeding ---------------------------------------------------------------------------------

def test_an_excess_of_exactly_the_tolerance_is_not_speeding():
    assert SPEEDING_TOL_MPS == 0.5
    r = speeding(SC, [10.0, 20.0, 30.0], [15.5, 15.5, 15.5])
    assert (r["speed_limit_violations"], r["speeding_steps"], r["max_speed_excess_mps"]) == (0, 0, 0.5)


def test_a_speeding_stretch_is_one_event_with_its_start():
    r = speeding(SC, [10.0, 20.0, 30.0, 40.0], [15.0, 16.0, 16.25, 15.0], t_s=[0.0, 0.5, 1.0, 1.5])
    assert r == {"speed_limit_violations": 1, "speeding_steps": 2, "max_speed_excess_mps": 1.25,
                 "speed_limit_violation_events": [{"t_s": 0.5, "s_m": 20.0, "v_mps": 16.0, "limit_mps": 15.0}]}
    assert speeding(SC, [10.0, 20.0], [16.0, 16.0])["speed_limit_violation_events"][0]["t_s"] is None


def test_samples_without_a_position_or_speed_are_left_out():
    r = speeding(SC, [math.nan, 20.0, 30.0], [25.0, math.nan, 15.0])
    assert (r["speed_limit_violations"], r["speeding_steps"], r["max_speed_excess_mps"]) == (0, 0, 0.0)


def test_a_zone_in_the_first_metre_is_the_limit_there():
    sc = SC.replace(road=RoadConfig(length_m=500.0, speed_limit_mps=15.0,
                                    speed_zones=(SpeedZone(start_m=0.0, end_m=0.75, limit_mps=5.0),)))
    r = speeding(sc, [0.5, 2.0], [6.0, 6.0])
    assert r["speed_limit_violations"] == 1 and r["speed_limit_violation_events"][0]["limit_mps"] == 5.0


def test_no_samples_no_excess():
    assert speeding(SC, [], [])["max_speed_excess_mps"] == 0.0


# ---- the lead's deceleration ------------------------------------------------------------------

def test_with_steps_longer_than_the_window_the_estimate_is_over_one_step():
    out = lead_decel_mps2(np.array([30.0, 29.0, 28.0]), np.array([10.0, 8.0, 6.0]), 1.0)
    assert out.tolist() == [0.0, 2.0, 2.0]


def test_a_gap_step_of_exactly_2_m_is_the_same_lead():
    assert NEW_LEAD_JUMP_M == 2.0
    gaps = np.array([30.0, 28.0, 26.0, 24.0, 22.0])
    vl = np.array([10.0, 9.0, 8.0, 7.0, 6.0])  # -1 m/s per 0.2 s: 5 m/s^2
    out = lead_decel_mps2(gaps, vl, 0.2)
    assert out[3] == pytest.approx(5.0, abs=1e-9) and out[4] == pytest.approx(5.0, abs=1e-9)
    jumped = lead_decel_mps2(np.array([30.0, 28.0, 25.75, 23.75, 21.75]), vl, 0.2)
    assert jumped[3] == 0.0 and jumped[4] == 0.0  # 2.25 m at step 2: a new lead within the window


# ---- moving averages --------------------------------------------------------------------------

def test_the_moving_average_warms_up_over_the_first_samples():
    x = np.array([2.0, 4.0, 6.0, 8.0])
    assert _moving_average(x, 1).tolist() == [2.0, 4.0, 6.0, 8.0]
    assert _moving_average(x, 2).tolist() == [2.0, 3.0, 5.0, 7.0]
    assert _moving_average(x, 3).tolist() == [2.0, 3.0, 4.0, 6.0]
    assert _moving_average(x, 10).tolist() == [2.0, 3.0, 4.0, 5.0]


# ---- swept contacts ---------------------------------------------------------------------------
# dt 0.5 s: a lead 1 m ahead at 2 m/s reaches at most 1 + 1 + 4 x 0.25 / 2 = 2.5 m further.
DT = 0.5


def test_the_swept_reach_by_hand():
    assert LEAD_ACCEL_BOUND_MPS2 == 4.0
    gap, vl = swept_gaps(DT, [0.0, 3.0], [1.0, 30.0], [2.0, 12.0])
    assert gap.tolist() == [1.0, -0.5] and vl.tolist() == [2.0, 2.0]  # passed through it 0.5 m


def test_a_lead_of_unknown_speed_is_taken_standing():
    gap, _ = swept_gaps(DT, [0.0, 3.0], [1.0, 30.0], [math.nan, 12.0])
    assert gap[1] == pytest.approx(1.0 + 0.5 - 3.0, abs=1e-12)


def test_travel_of_exactly_the_reach_is_no_contact():
    gap, _ = swept_gaps(DT, [0.0, 2.5], [1.0, math.nan], [2.0, math.nan])
    assert math.isnan(gap[1])


def test_a_sample_within_2_m_of_the_swept_position_is_the_same_car():
    """Travel 4.5 m: swept -2 m; a sample at 0 m (= -2 + 2) is that car, seen again."""
    gap, _ = swept_gaps(DT, [0.0, 4.5], [1.0, 0.0], [2.0, 2.0])
    assert gap[1] == 0.0
    gap, _ = swept_gaps(DT, [0.0, 4.5], [1.0, 0.25], [2.0, 2.0])
    assert gap[1] == -2.0


def test_a_contact_row_is_not_swept_again():
    gap, _ = swept_gaps(DT, [0.0, 3.0], [0.0, 20.0], [0.0, 0.0])
    assert gap.tolist() == [0.0, 20.0]


def test_rows_without_a_lead_do_not_stop_the_sweep():
    gap, _ = swept_gaps(DT, [0.0, 1.0, 4.0], [math.nan, 1.0, 30.0], [math.nan, 2.0, 12.0])
    assert gap[1] == 1.0 and gap[2] == pytest.approx(-0.5, abs=1e-12)


# ---- d_min stretches --------------------------------------------------------------------------

def _breaches(gaps):
    n = len(gaps)
    t = [0.2 * k for k in range(n)]
    s = [10.0 + 2.0 * k for k in range(n)]
    return d_min_breaches(SC, t, s, [10.0] * n, gaps, [10.0] * n)


def test_a_breach_in_the_first_sample_counts():
    assert len(_breaches([2.0, 10.0, 10.0])) == 1


def test_a_contact_is_not_a_d_min_breach():
    assert _breaches([10.0, 0.0, 10.0]) == []


def test_each_stretch_below_the_floor_counts_once():
    out = _breaches([10.0, 2.5, 2.0, 10.0, 2.0, 10.0])
    assert [b["t_s"] for b in out] == pytest.approx([0.2, 0.8]) and out[0]["floor_m"] == pytest.approx(2.7)
    assert out[0]["gap_m"] == 2.5


# ---- collision_avoidable: where the lead was acquired, and the braking oracle ------------------
from ecoacc.evaluation.metrics import brake_limit_mps2, collision_avoidable, lead_profile_avoidable  # noqa: E402

B = brake_limit_mps2(SC)  # 4500 / (1950.37 x 0.336) = 6.87 m/s^2
STOP_10_M = 10.0 * 0.2 + 100.0 / (2.0 * B)  # 10 m/s: one step of reaction, then the brake limit


def _log(gaps, *, v=10.0, vl=0.0):
    """Ego at constant ``v`` (s = v t, dt 0.2 s); the lead's speed ``vl`` (a number or a list)."""
    n = len(gaps)
    t = [0.2 * k for k in range(n)]
    s = [v * 0.2 * k for k in range(n)]
    vls = list(vl) if isinstance(vl, list | tuple) else [vl] * n
    return t, s, [v] * n, list(gaps), vls


def _hit(gaps, **kw):
    t, s, v, g, vl = _log(gaps, **kw)
    k_hit = next(k for k, x in enumerate(g) if x <= 0.0)
    return collision_avoidable(SC, t, s, v, g, vl, k_hit)


def _standing(x_lead, n, v=10.0, extra=()):
    return [x_lead - v * 0.2 * k for k in range(n)] + list(extra)


def test_a_standing_car_seen_from_the_first_row_by_hand():
    """Seen 25 m ahead at 10 m/s: braking after one step stops 2 + 100 / (2 B) short of it."""
    r = _hit(_standing(25.0, 14, extra=(25.0,)))  # a new car 25 m ahead after the contact
    assert (r["acquired_t_s"], r["gap_at_acquisition_m"]) == (0.0, 25.0)
    assert r["min_gap_max_braking_m"] == pytest.approx(25.0 - STOP_10_M, abs=1e-9) and r["avoidable"]


def test_by_default_avoidable_means_stopping_short_of_contact():
    r = _hit(_standing(STOP_10_M + 0.5, 8))
    assert r["min_gap_max_braking_m"] == pytest.approx(0.5, abs=1e-9) and r["avoidable"] is True
    r = _hit(_standing(STOP_10_M - 0.5, 8))
    assert r["min_gap_max_braking_m"] == pytest.approx(-0.5, abs=1e-9) and r["avoidable"] is False


@pytest.mark.parametrize(("first_gap", "vl", "acquired_s"), [
    (30.0, 0.0, 0.0),    # a drop of 4 m = 2 m + the closing 10 m/s x 0.2 s: the same car
    (30.5, 0.0, 0.2),    # 4.5 m: a car that cut in at row 1
    (29.0, 5.0, 0.0),    # lead at 5 m/s: 2 + 5 x 0.2 = 3 m, the boundary
    (29.5, 5.0, 0.2),    # 3.5 m > 3 m: a new car
    (24.0, 0.0, 0.0),    # the gap grew by exactly 2 m: the same car
    (23.75, 0.0, 0.2),   # by 2.25 m: a new car
])
def test_where_the_lead_was_acquired(first_gap, vl, acquired_s):
    closing = (10.0 - vl) * 0.2
    gaps = [first_gap] + [26.0 - closing * k for k in range(int(26.0 / closing) + 2)]
    assert _hit(gaps, vl=vl)["acquired_t_s"] == pytest.approx(acquired_s, abs=1e-12)


def test_the_impact_speed_is_the_closing_speed_at_the_contact():
    gaps = _standing(6.0, 4)
    t, s, v, g, vl = _log(gaps, v=10.5, vl=10.0)
    g[-1] = -0.1
    assert collision_avoidable(SC, t, s, v, g, vl, len(g) - 1)["impact_speed_mps"] == pytest.approx(0.5, abs=1e-12)
    vl[-1] = math.nan  # the car hit is not tracked at the contact: taken standing
    assert collision_avoidable(SC, t, s, v, g, vl, len(g) - 1)["impact_speed_mps"] == 10.5


# ---- lead_profile_avoidable (reaction 1 s, brake 5 m/s^2: 10 m/s stops in 10 + 10 m) ------------

def _profile(gap, lead_v=0.0, lead_decel=0.0, ego=10.0):
    return lead_profile_avoidable(ego_v_mps=ego, gap_m=gap, lead_v_mps=lead_v, lead_decel_mps2=lead_decel,
                                  brake_mps2=5.0, reaction_s=1.0)


def test_a_standing_car_at_exactly_the_stopping_distance_is_reached():
    r = _profile(20.0)
    assert r["min_gap_m"] == 0.0 and r["avoidable"] is False and r["impact_speed_mps"] == 0.0
    r = _profile(25.0)
    assert r["min_gap_m"] == pytest.approx(5.0, abs=1e-9) and r["avoidable"] is True


def test_the_impact_speed_when_braking_falls_short():
    """A standing car 19.95 m ahead: the ego reaches it at sqrt(100 - 10 x 9.95) = 0.71 m/s."""
    r = _profile(19.95)
    assert r["avoidable"] is False and r["impact_speed_mps"] == pytest.approx(math.sqrt(0.5), abs=0.06)


def test_a_gently_braking_lead_is_a_braking_lead():
    """A lead at 10 m/s braking at 0.5 m/s^2 stops after 100 m; the ego (same speed, 5 m
    behind, braking at 5 after 1 s): 0.25 m lost in the reaction, then 0.5^2 / (2 x 4.5) more
    until the speeds are equal."""
    r = _profile(5.0, lead_v=10.0, lead_decel=0.5)
    assert r["avoidable"] is True
    assert r["min_gap_m"] == pytest.approx(5.0 - 0.25 - 0.25 / 9.0, abs=1e-3)


def test_hitting_a_lead_that_has_stopped_reports_the_ego_speed():
    """Lead 3 m ahead at 2 m/s braking at 8 m/s^2 (stops 0.25 m on after 0.25 s); the ego at
    10 m/s reaches it at 0.325 s, in its reaction, at 10 m/s."""
    r = _profile(3.0, lead_v=2.0, lead_decel=8.0)
    assert r["avoidable"] is False and r["impact_speed_mps"] == pytest.approx(10.0, abs=1e-9)


# ---- collision_avoidable: the lead extrapolated beyond the last row at its last deceleration ----

def _braking_lead_log(n_rows, *, x_lead0=5.0, vl0=10.0, a_lead=-8.0, extra_rows=()):
    """Ego at 10 m/s (s = 2 k); a lead at ``vl0`` changing speed at ``a_lead`` from row 0 (its
    positions exact: x0 + vl0 t + a t^2 / 2); ``extra_rows``: (gap, lead speed) after them."""
    t = [0.2 * k for k in range(n_rows)]
    s = [10.0 * x for x in t]
    xl = [x_lead0 + vl0 * x + 0.5 * a_lead * x * x for x in t]
    vl = [vl0 + a_lead * x for x in t]
    g = [a - b for a, b in zip(xl, s, strict=True)]
    for gap, v_l in extra_rows:
        t.append(t[-1] + 0.2)
        s.append(s[-1] + 2.0)
        g.append(gap)
        vl.append(v_l)
    return t, s, [10.0] * len(t), g, vl


def _min_gap_by_hand(x_lead0, vl0, a_known, n_known, a_after, n_total=11):
    """Lead: the known rows at ``a_known``, then from the last known row on at ``a_after`` (to a
    stop); ego: 10 m/s for one step, then the brake limit B to a stop; the least gap on the 0.2 s
    grid of ``n_total`` rows."""
    gaps = []
    t_k = 0.2 * (n_known - 1)
    x_k = x_lead0 + vl0 * t_k + 0.5 * a_known * t_k**2
    v_k = vl0 + a_known * t_k
    for k in range(n_total):
        tau = 0.2 * k
        if k < n_known:
            xl = x_lead0 + vl0 * tau + 0.5 * a_known * tau**2
        else:
            u = tau - t_k
            u_stop = v_k / -a_after if a_after < 0.0 else math.inf
            u = min(u, u_stop)
            xl = x_k + v_k * u + 0.5 * a_after * u * u
        tb = min(max(tau - 0.2, 0.0), 10.0 / B)
        ego = 10.0 * min(tau, 0.2) + 10.0 * tb - 0.5 * B * tb * tb
        gaps.append(xl - ego)
    return min(gaps)


def test_a_braking_lead_is_extrapolated_at_its_last_deceleration():
    """A lead braking at 8 m/s^2 (harder than the ego's brake limit) from 10 m/s, 5 m ahead: it
    stops after 6.25 m, the ego after 2 + 100 / (2 B) = 9.28 m; seen for 0.8 s."""
    t, s, v, g, vl = _braking_lead_log(5)
    r = collision_avoidable(SC, t, s, v, g, vl, 4)
    assert r["acquired_t_s"] == 0.0
    assert r["min_gap_max_braking_m"] == pytest.approx(_min_gap_by_hand(5.0, 10.0, -8.0, 5, -8.0), abs=1e-9)
    assert r["min_gap_max_braking_m"] == pytest.approx(5.0 + 6.25 - STOP_10_M, abs=1e-9)
    at_constant_speed = _min_gap_by_hand(5.0, 10.0, -8.0, 5, 0.0)
    assert r["min_gap_max_braking_m"] < at_constant_speed - 0.5  # the extrapolation matters here


def test_rows_after_the_contact_do_not_enter_the_extrapolation():
    t, s, v, g, vl = _braking_lead_log(5, extra_rows=((5.0, 12.0), (7.0, 12.0)))
    r = collision_avoidable(SC, t, s, v, g, vl, 4)
    assert r["min_gap_max_braking_m"] == pytest.approx(_min_gap_by_hand(5.0, 10.0, -8.0, 5, -8.0), abs=1e-9)


def test_a_lead_seen_for_two_rows_is_extrapolated_from_those_two():
    t, s, v, g, vl = _braking_lead_log(3)
    g[0] = g[1] + 10.0  # row 0 shows another car: the lead was acquired at row 1
    r = collision_avoidable(SC, t, s, v, g, vl, 2)
    assert r["acquired_t_s"] == pytest.approx(0.2, abs=1e-12)
    # from row 1: the lead 6.84 m along (4.84 m ahead of the ego) at 8.4 m/s, 8 m/s^2 down
    by_hand = _min_gap_by_hand(5.0 + 10.0 * 0.2 - 4.0 * 0.04 - 2.0, 8.4, -8.0, 2, -8.0)
    assert r["min_gap_max_braking_m"] == pytest.approx(by_hand, abs=1e-9)


def test_an_accelerating_lead_is_extrapolated_at_constant_speed():
    t, s, v, g, vl = _braking_lead_log(5, x_lead0=5.0, vl0=6.0, a_lead=2.0)
    r = collision_avoidable(SC, t, s, v, g, vl, 4)
    assert r["min_gap_max_braking_m"] == pytest.approx(_min_gap_by_hand(5.0, 6.0, 2.0, 5, 0.0), abs=1e-9)


def test_a_d_min_breach_is_avoidable_only_if_the_gap_could_stay_above_the_floor():
    floor = SC.acc.d_min_m * 0.9  # 2.7 m
    n = 6
    gaps = _standing(STOP_10_M + 1.0, n)  # braking at the brake limit stops 1 m short: below the floor
    t = [0.2 * k for k in range(n)]
    s = [2.0 * k for k in range(n)]
    (b,) = d_min_breaches(SC, t, s, [10.0] * n, gaps, [0.0] * n)
    assert b["floor_m"] == pytest.approx(floor) and b["min_gap_max_braking_m"] == pytest.approx(1.0, abs=1e-9)
    assert b["avoidable"] is False
    gaps = _standing(STOP_10_M + floor + 0.5, n + 2)
    (b,) = d_min_breaches(SC, t + [1.2, 1.4], s + [12.0, 14.0], [10.0] * (n + 2), gaps, [0.0] * (n + 2))
    assert b["avoidable"] is True


# ---- the emergency classification of the comfort check at its edges -----------------------------
from ecoacc.evaluation.metrics import episode_metrics  # noqa: E402

D_MIN = SC.acc.d_min_m  # 3 m


def test_a_required_deceleration_of_exactly_3_5_is_no_emergency():
    """12 m/s behind a 5 m/s lead with 7 m of room beyond d_min: 7^2 / (2 x 7) = 3.5 exactly."""
    m = episode_metrics(SC, [10.0], [12.0], [0.0], [D_MIN + 7.0], [5.0], ["mpc"])
    assert m["emergency_steps"] == 0
    m = episode_metrics(SC, [10.0], [12.0], [0.0], [D_MIN + 6.75], [5.0], ["mpc"])
    assert m["emergency_steps"] == 1


def test_a_gap_without_a_lead_speed_is_no_evidence_of_an_emergency():
    m = episode_metrics(SC, [10.0], [12.0], [0.0], [D_MIN + 0.05], [math.nan], ["mpc"])
    assert m["emergency_steps"] == 0


def test_closing_on_a_slow_lead_within_the_iso_deceleration_is_no_emergency():
    """From 20 m/s toward a lead at a constant 2 m/s, braking at 3.45 m/s^2 all the way: the room
    beyond d_min is kept at (v - 2)^2 / (2 x 3.45) + 0.5 m, so the required deceleration stays
    below 3.45. The lead is not braking, so its stopping distance does not count."""
    a_e = 3.45
    t = np.arange(26) * 0.2
    v = 20.0 - a_e * t
    room0 = 18.0**2 / (2.0 * a_e) + 0.5
    gap = D_MIN + room0 + 2.0 * t - (20.0 * t - 0.5 * a_e * t * t)
    m = episode_metrics(SC, t, v, np.full(26, -a_e), gap, np.full(26, 2.0), ["mpc"] * 26)
    required = (v - 2.0) ** 2 / (2.0 * (gap - D_MIN))
    assert required.max() < 3.45
    assert m["emergency_steps"] == 0 and m["comfort_exceedance"] is False


def test_a_lead_that_appears_after_a_row_without_one_is_measured_from_its_own_rows():
    """No vehicle ahead at row 0, then a lead braking at 2.5 m/s^2 from row 1 on: measured once it
    has been the lead for the whole 0.6 s window."""
    vl = [math.nan] + [15.0 - 0.5 * k for k in range(7)]
    gap = [math.nan] + [40.0 - 0.1 * k for k in range(7)]
    a = lead_decel_mps2(gap, vl, 0.2)
    assert np.all(a[:4] == 0.0) and a[4:] == pytest.approx(2.5, abs=1e-9)


def test_a_slowly_accelerating_lead_is_extrapolated_at_its_last_speed():
    """A lead at 2 m/s gaining 1 m/s^2, 20 m ahead, seen for 0.4 s: the speeds meet around 1.2 s,
    after the last row, with the lead held at its last speed (2.4 m/s)."""
    t, s, v, g, vl = _braking_lead_log(3, x_lead0=20.0, vl0=2.0, a_lead=1.0)
    r = collision_avoidable(SC, t, s, v, g, vl, 2)
    assert r["min_gap_max_braking_m"] == pytest.approx(_min_gap_by_hand(20.0, 2.0, 1.0, 3, 0.0), abs=1e-9)


def test_a_lead_that_stops_after_the_ego_is_extrapolated_step_by_step():
    """A lead at 6 m/s braking at 3 m/s^2, 3 m ahead, seen for 0.4 s: the ego (10 m/s, braking at
    B after one step) matches its speed near 1.4 s, while the lead is still rolling."""
    t, s, v, g, vl = _braking_lead_log(3, x_lead0=3.0, vl0=6.0, a_lead=-3.0)
    r = collision_avoidable(SC, t, s, v, g, vl, 2)
    assert r["min_gap_max_braking_m"] == pytest.approx(_min_gap_by_hand(3.0, 6.0, -3.0, 3, -3.0), abs=1e-9)


def test_the_a_priori_stop_is_exact_between_samples():
    """10.005 m/s, 1 s reaction, 5 m/s^2: at rest after 10.005 + 10.005^2 / 10 m, at 3.001 s,
    between two 0.01 s samples."""
    stop = 10.005 + 10.005**2 / 10.0
    r = _profile(stop + 2.0, ego=10.005)
    assert r["min_gap_m"] == pytest.approx(2.0, abs=1e-9)


def test_the_a_priori_impact_speed_is_the_first_sample_in_contact():
    """A standing car 15 m ahead: the ego (10 m/s, 1 s reaction, 5 m/s^2) reaches it at
    tau = 1 + (10 - sqrt 50) / 5 = 1.586 s; the first 0.01 s sample in contact is 1.59 s, at
    10 - 5 x 0.59 = 7.05 m/s (sqrt 50 = 7.07 m/s exactly)."""
    r = _profile(15.0)
    assert r["avoidable"] is False
    assert r["impact_speed_mps"] == pytest.approx(7.05, abs=1e-9)
    assert abs(r["impact_speed_mps"] - math.sqrt(50.0)) < 0.05


def test_a_lead_slowing_at_exactly_0_5_m_s2_is_not_braking():
    """10 m/s behind a lead slowing from 1.3 to 1.0 m/s over the 0.6 s window (0.5 m/s^2 to the
    last bit), 12 m of room beyond d_min: the closing alone needs 9^2 / 24 = 3.4 m/s^2; a braking
    lead would add its stop and need 100 / 26 = 3.8."""
    gap = [17.0, 16.4, 15.7, D_MIN + 12.0]
    vl = [1.3, 1.2, 1.1, 1.0]
    assert lead_decel_mps2(gap, vl, 0.2)[-1] == 0.5
    m = episode_metrics(SC, [10.0, 10.2, 10.4, 10.6], [10.0] * 4, [0.0] * 4, gap, vl, ["mpc"] * 4)
    assert m["emergency_steps"] == 0
    vl_b = [1.4, 1.2, 1.1, 1.0]  # 0.67 m/s^2: braking
    m = episode_metrics(SC, [10.0, 10.2, 10.4, 10.6], [10.0] * 4, [0.0] * 4, gap, vl_b, ["mpc"] * 4)
    assert m["emergency_steps"] == 4


def test_a_gap_that_only_reaches_the_threshold_is_not_kept_above_it():
    gaps = _standing(STOP_10_M + 1.0, 6)
    t, s, v, g, vl = _log(gaps)
    reached = collision_avoidable(SC, t, s, v, g, vl, 5)["min_gap_max_braking_m"]
    assert reached == pytest.approx(1.0, abs=1e-9)
    assert collision_avoidable(SC, t, s, v, g, vl, 5, threshold_m=reached)["avoidable"] is False
    assert collision_avoidable(SC, t, s, v, g, vl, 5, threshold_m=reached - 1e-6)["avoidable"] is True


def test_a_comfort_value_of_exactly_its_limit_is_no_exceedance():
    """With a 1 s step the 2 s deceleration mean of two equal values, the 1 s jerk and the first
    row's acceleration are those values to the last bit, so each can sit exactly on its limit
    (1.02 x the ISO curve at 10 m/s); the rows are past the 2 s initial transient and there is no
    lead, so nothing is exempt. On the limit: no exceedance; a hair beyond: one."""
    import dataclasses

    from ecoacc.evaluation.metrics import COMFORT_TOL
    from ecoacc.models.comfort import accel_limit_mps2, decel_limit_mps2, jerk_limit_mps3

    sc = SC.replace(acc=dataclasses.replace(SC.acc, dt_s=1.0))
    tol = 1.0 + COMFORT_TOL
    lim_dec, lim_jerk = tol * float(decel_limit_mps2(10.0)), tol * float(jerk_limit_mps3(10.0))
    lim_acc = tol * float(accel_limit_mps2(10.0))
    t, v = [float(k) for k in range(8)], [10.0] * 8
    nan8 = [math.nan] * 8

    def detail(a):
        m = episode_metrics(sc, t, v, a, nan8, nan8, ["mpc"] * 8)
        return m["comfort_detail"], m["abs_jerk_exceedance_steps"]

    d, _ = detail([0.0, 0.0, 0.0, 0.0, -lim_dec, -lim_dec, 0.0, 0.0])  # the mean over rows 4-5
    assert "decel" not in d
    d, _ = detail([0.0, 0.0, 0.0, 0.0, -lim_dec * 1.001, -lim_dec * 1.001, 0.0, 0.0])
    assert d["decel"]["steps"] == 1
    d, n_abs = detail([0.0, 0.0, 0.0, 0.0, -lim_jerk, -lim_jerk, -lim_jerk, -lim_jerk])  # one jerk step at row 4
    assert "jerk" not in d and n_abs == 0
    d, n_abs = detail([0.0, 0.0, 0.0, 0.0, -lim_jerk * 1.001] * 1 + [-lim_jerk * 1.001] * 3)
    assert d["jerk"]["steps"] == 1 and n_abs == 1
    d, _ = detail([lim_acc] + [0.0] * 7)  # the first row's mean is its own value
    assert "accel" not in d
    d, _ = detail([lim_acc * 1.001] + [0.0] * 7)
    assert d["accel"]["steps"] == 1
