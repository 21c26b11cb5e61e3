"""Ground-truth metrics: swept contacts between samples."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecoacc.evaluation.metrics import LEAD_ACCEL_BOUND_MPS2, swept_gaps

DT_S = 0.2


def test_a_car_passed_through_within_a_step_is_a_contact():
    """30 m/s, a stopped car 0.1 m ahead, the next sample shows the car behind it 50 m ahead:
    the swept gap is 0.1 + A dt^2/2 - 6.0 m (the oracle: the ego's travel in the step)."""
    s = np.array([0.0, 6.0, 12.0])
    gap, vl = swept_gaps(DT_S, s, [0.1, 50.0, 44.0], [0.0, 0.0, 0.0])
    assert gap[1] == pytest.approx(0.1 + 0.5 * LEAD_ACCEL_BOUND_MPS2 * DT_S**2 - 6.0)
    assert gap[0] == 0.1 and gap[2] == 44.0  # nothing else changed


@pytest.mark.parametrize(
    "s,gaps,vls",
    [
        ([0.0, 3.0, 6.0], [10.0, 10.0, 10.0], [15.0, 15.0, 15.0]),  # following at the same speed
        ([0.0, 3.0, 6.0], [20.0, 60.0, 60.0], [15.0, 15.0, 15.0]),  # the lead left the lane
        ([0.0, 1.0, 2.0], [2.0, math.nan, math.nan], [0.0, math.nan, math.nan]),  # gone 2 m ahead, ego moved 1 m
    ],
)
def test_no_contact_is_invented(s, gaps, vls):
    gap, _ = swept_gaps(DT_S, np.array(s), gaps, vls)
    np.testing.assert_array_equal(gap, np.array(gaps, dtype=float))


def test_a_standing_car_that_vanished_from_the_samples_was_hit_if_the_ego_passed_it():
    gap, vl = swept_gaps(DT_S, np.array([0.0, 3.0]), [2.0, math.nan], [0.0, math.nan])
    assert gap[1] == pytest.approx(2.0 + 0.5 * LEAD_ACCEL_BOUND_MPS2 * DT_S**2 - 3.0) and vl[1] == 0.0


@pytest.mark.parametrize("n", [1, 3, 20, 21, 40])
def test_metrics_of_a_very_short_episode(n):
    """A 40 m road ends within the 2 s emergency window: the metrics still have n steps
    (np.convolve's 'same' returned the window's length and the comparison failed)."""
    from ecoacc.config.scenario import load_scenario
    from ecoacc.evaluation.metrics import episode_metrics

    sc = load_scenario("arcadia")
    t = np.arange(n) * DT_S
    a = np.full(n, -5.0)  # hard braking from the start: an emergency
    m = episode_metrics(sc, t, 10.0 + a * t, a, np.full(n, np.nan), np.full(n, np.nan), ["braking"] * n)
    assert m["emergency_steps"] == n and not m["comfort_exceedance"]


# -- avoidability: closed forms of constant-deceleration kinematics ------------------------------
def test_stop_or_clear_at_a_yellow_onset():
    """Stopping distance v t_r + v^2 / (2 b); reach within the yellow, accelerating to v_max."""
    from ecoacc.evaluation.metrics import stop_or_clear

    kw = dict(brake_mps2=6.0, reaction_s=0.2, accel_mps2=2.0)
    at_limit = stop_or_clear(15.0, 40.0, 3.0, v_max_mps=15.0, **kw)  # no room to accelerate
    assert at_limit["stopping_distance_m"] == pytest.approx(15.0 * 0.2 + 225.0 / 12.0)
    assert at_limit["clear_reach_m"] == pytest.approx(45.0)
    assert at_limit["can_stop"] and at_limit["can_clear"]
    reaches_limit = stop_or_clear(10.0, 38.75, 3.0, v_max_mps=15.0, **kw)  # at 15 m/s after 2.5 s
    assert reaches_limit["clear_reach_m"] == pytest.approx(10.0 * 2.5 + 0.5 * 2.0 * 2.5**2 + 15.0 * 0.5)
    assert not reaches_limit["can_clear"]  # exactly at the line when red comes: not cleared
    accelerating = stop_or_clear(10.0, 30.0, 3.0, v_max_mps=20.0, **kw)  # still accelerating at red
    assert accelerating["clear_reach_m"] == pytest.approx(10.0 * 3.0 + 0.5 * 2.0 * 9.0) and accelerating["can_clear"]
    stop_d = 10.0 * 0.2 + 100.0 / 12.0
    assert stop_or_clear(10.0, stop_d, 3.0, v_max_mps=20.0, **kw)["can_stop"]  # exactly at the line: stops
    assert not stop_or_clear(10.0, stop_d - 0.01, 3.0, v_max_mps=20.0, **kw)["can_stop"]


def test_a_standing_obstacle_hit_after_reaction_and_braking():
    """20 m/s, reaction 0.5 s, braking at 10 m/s^2: 10 m + 20 m to stop. 25 m ahead: 15 m of
    braking, 15 = 20 tau - 5 tau^2, tau = 1 s, impact at 10 m/s; 35 m ahead: stops 5 m short."""
    from ecoacc.evaluation.metrics import lead_profile_avoidable

    hit = lead_profile_avoidable(ego_v_mps=20.0, gap_m=25.0, lead_v_mps=0.0, lead_decel_mps2=0.0,
                                 brake_mps2=10.0, reaction_s=0.5)
    assert not hit["avoidable"] and hit["impact_speed_mps"] == pytest.approx(10.0, abs=0.15)
    free = lead_profile_avoidable(ego_v_mps=20.0, gap_m=35.0, lead_v_mps=0.0, lead_decel_mps2=0.0,
                                  brake_mps2=10.0, reaction_s=0.5)
    assert free["avoidable"] and free["min_gap_m"] == pytest.approx(5.0, abs=1e-6) and free["impact_speed_mps"] == 0.0


def test_a_braking_lead_followed_at_the_same_deceleration():
    """Both at 15 m/s, the lead brakes at 5 m/s^2 to a stop (22.5 m), the ego 0.5 s later at the
    same rate (7.5 + 22.5 m): the gap shrinks by the reaction distance's difference only and is
    smallest at rest, 10 + 22.5 - 30 = 2.5 m; at 1 m/s^2 more braking for the lead it hits."""
    from ecoacc.evaluation.metrics import lead_profile_avoidable

    kw = dict(ego_v_mps=15.0, gap_m=10.0, lead_v_mps=15.0, brake_mps2=5.0, reaction_s=0.5)
    same = lead_profile_avoidable(lead_decel_mps2=5.0, **kw)
    assert same["avoidable"] and same["min_gap_m"] == pytest.approx(2.5, abs=1e-6)
    harder = lead_profile_avoidable(lead_decel_mps2=9.0, **kw)  # stops in 12.5 m: 22.5 ahead < 30
    assert not harder["avoidable"] and harder["impact_speed_mps"] > 0.0
    cruising = lead_profile_avoidable(lead_decel_mps2=0.0, **kw)  # the lead drives on
    assert cruising["avoidable"] and cruising["min_gap_m"] == pytest.approx(10.0, abs=1e-6)


def test_the_brake_limit_is_the_torque_limit_at_the_wheel():
    from ecoacc.config.scenario import load_scenario
    from ecoacc.evaluation.metrics import brake_limit_mps2

    sc = load_scenario("arcadia")
    v = sc.vehicle
    assert brake_limit_mps2(sc) == pytest.approx(-v.wheel_torque_min_nm / (v.mass_kg * v.wheel_radius_m), rel=1e-12)
    assert brake_limit_mps2(sc) > 0.0


def test_the_lead_deceleration_over_its_window():
    """A lead slowing at 2 m/s^2 reads 2 m/s^2 once a whole window of it is seen, 0 before;
    a new vehicle ahead (the gap jumps) starts a new window."""
    from ecoacc.evaluation.metrics import lead_decel_mps2
    from ecoacc.models.kinematics import LEAD_DECEL_WINDOW_S

    n = 20
    t = np.arange(n) * DT_S
    vl = 15.0 - 2.0 * t
    gap = 30.0 - 0.5 * 2.0 * t**2 * 0.0 + 0.0 * t + 20.0  # a smooth gap: the same vehicle
    a = lead_decel_mps2(gap, vl, DT_S)
    w = int(round(LEAD_DECEL_WINDOW_S / DT_S))
    assert np.all(a[:w] == 0.0) and a[w:] == pytest.approx(2.0, abs=1e-9)
    gap2 = gap.copy()
    gap2[10:] += 15.0  # another vehicle from step 10
    a2 = lead_decel_mps2(gap2, vl, DT_S)
    assert np.all(a2[10:10 + w] == 0.0) and a2[10 + w:] == pytest.approx(2.0, abs=1e-9)
    accel = lead_decel_mps2(gap, 10.0 + 2.0 * t, DT_S)  # speeding up is not braking
    assert np.all(accel == 0.0)


@pytest.mark.parametrize("margin_m", [2.0, -2.0])
def test_a_contact_with_a_car_that_appeared_ahead_is_avoidable_iff_full_braking_stops_short(margin_m):
    """At 20 m/s a standing car appears at gap g; braking at the brake limit b one step later
    stops after 20 dt + 400 / (2 b): avoidable iff g exceeds that (here by +-2 m), with the gap
    left at the stop as the minimum. The ego of the log did not brake and hit the car."""
    from ecoacc.config.scenario import load_scenario
    from ecoacc.evaluation.metrics import brake_limit_mps2, collision_avoidable

    sc = load_scenario("arcadia")
    b, dt = brake_limit_mps2(sc), sc.acc.dt_s
    stop_m = 20.0 * dt + 400.0 / (2.0 * b)
    g0 = stop_m + margin_m
    n = int(g0 / (20.0 * dt)) + 4  # two rows before it appears, then until the contact
    t = np.arange(n) * dt
    s = 20.0 * t
    gap = np.concatenate(([np.nan, np.nan], g0 - (s[2:] - s[2])))
    vl = np.where(np.isfinite(gap), 0.0, np.nan)
    k_hit = int(np.flatnonzero(gap <= 0.0)[0])
    out = collision_avoidable(sc, t, s, np.full(n, 20.0), gap, vl, k_hit)
    assert out["acquired_t_s"] == pytest.approx(t[2]) and out["gap_at_acquisition_m"] == pytest.approx(g0)
    assert out["avoidable"] is (margin_m > 0)
    assert out["min_gap_max_braking_m"] == pytest.approx(margin_m, abs=1e-6)
    assert out["impact_speed_mps"] == pytest.approx(20.0)


def test_a_contact_with_a_braking_lead_extrapolates_its_braking():
    """Ego at 20 m/s, a lead at 15 m/s braking at 3 m/s^2 appears 12 m ahead (the ego did not
    brake and hit it). Full braking one step after it appeared, against the lead braking on at
    3 m/s^2 to a stop (extrapolated past the contact): the least gap over the step times, from the
    closed forms x_L = g + 15 tau - 1.5 tau^2 (to its stop) and the ego's reaction-then-braking
    motion; the impact speed is the closing speed at the contact."""
    from ecoacc.config.scenario import load_scenario
    from ecoacc.evaluation.metrics import brake_limit_mps2, collision_avoidable

    sc = load_scenario("arcadia")
    b, dt = brake_limit_mps2(sc), sc.acc.dt_s
    n = 12
    t = np.arange(n) * dt
    s = 20.0 * t
    tau = np.clip(t - t[2], 0.0, None)
    x_lead = s[2] + 12.0 + 15.0 * tau - 1.5 * tau**2
    v_lead = 15.0 - 3.0 * tau
    gap = np.where(t >= t[2], x_lead - s, np.nan)
    vl = np.where(t >= t[2], v_lead, np.nan)
    k_hit = int(np.flatnonzero(gap <= 0.0)[0])
    out = collision_avoidable(sc, t, s, np.full(n, 20.0), gap, vl, k_hit)
    T = np.arange(200) * dt
    lead = 12.0 + 15.0 * np.minimum(T, 5.0) - 1.5 * np.minimum(T, 5.0) ** 2
    tb = np.clip(T - dt, 0.0, 20.0 / b)
    ego = 20.0 * np.minimum(T, dt) + 20.0 * tb - 0.5 * b * tb**2
    assert out["min_gap_max_braking_m"] == pytest.approx(float(np.min(lead - ego)), abs=1e-6)
    assert out["avoidable"] is bool(np.min(lead - ego) > 0.0)
    assert out["impact_speed_mps"] == pytest.approx(20.0 - v_lead[k_hit], abs=1e-9) and v_lead[k_hit] > 5.0


def test_a_moving_lead_hit_after_reaction_reports_the_closing_speed():
    """Ego 20 m/s, lead 10 m/s braking at 8 m/s^2 5 m ahead, the ego brakes at 4 m/s^2 after
    1 s: it hits during its reaction, at t with 5 + 10 t - 4 t^2 = 20 t, i.e. 4 t^2 + 10 t - 5 = 0,
    t = 0.40 s, when the lead does 10 - 3.2 = 6.8 m/s: impact at 13.2 m/s (0.01 s sampling)."""
    from ecoacc.evaluation.metrics import lead_profile_avoidable

    out = lead_profile_avoidable(ego_v_mps=20.0, gap_m=5.0, lead_v_mps=10.0, lead_decel_mps2=8.0,
                                 brake_mps2=4.0, reaction_s=1.0)
    t_hit = (-10.0 + np.sqrt(100.0 + 80.0)) / 8.0
    assert not out["avoidable"] and out["impact_speed_mps"] == pytest.approx(20.0 - (10.0 - 8.0 * t_hit), abs=0.1)
