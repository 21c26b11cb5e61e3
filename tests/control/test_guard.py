"""The observation guard: stale SPaT is red within stopping reach, plausibility holds, radar coasting."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ecoacc.config.scenario import RoadConfig, SignalConfig, load_scenario
from ecoacc.control.guard import LEAD_ACCEL_SMOOTHING, ObservationGuard
from ecoacc.models.observation import Observation, RadarTrack, SpatMessage
from ecoacc.models.signals import Phase

LINE_M = 200.0  # [m] the only stop line


@pytest.fixture()
def guard():
    sc = load_scenario("arcadia")
    sig = SignalConfig(position_m=LINE_M, cycle_s=90.0, red_s=30.0, yellow_s=4.0)
    return ObservationGuard(sc.replace(road=RoadConfig(length_m=400.0, speed_limit_mps=15.0), signals=(sig,)))


def obs(t, s, v, *, spat=(), radar=None, cut_out=False):
    return Observation(t_s=t, s_m=s, v_mps=v, a_mps2=0.0, radar=radar, spat=tuple(spat), done=False,
                       radar_cut_out=cut_out)


def green(t, ttc=30.0):
    return SpatMessage(signal_index=0, position_m=LINE_M, phase=Phase.GREEN, time_to_change_s=ttc, timestamp_s=t)


def test_fresh_spat_passes_unchanged(guard):
    o = guard.filter(obs(0.0, 100.0, 10.0, spat=[green(0.0)]))
    assert o.spat == (green(0.0),)


def test_spat_older_than_1_s_is_red_within_stopping_reach(guard):
    guard.filter(obs(0.0, 100.0, 10.0, spat=[green(0.0)]))
    o = guard.filter(obs(0.8, 108.0, 10.0))  # 0.8 s old: still used (the ACC ages it)
    assert o.spat[0].phase == Phase.GREEN and o.spat[0].timestamp_s == 0.0
    o = guard.filter(obs(1.2, 112.0, 10.0))  # 1.2 s old, 88 m to go: stoppable at 3.5 m/s^2
    m = o.spat[0]
    assert m.phase == Phase.RED and m.timestamp_s == 1.2 and m.time_to_change_s > 8.0
    assert guard.counts["stale_spat_red"] == 1


def test_stale_spat_beyond_stopping_reach_keeps_the_committed_message(guard):
    guard.filter(obs(0.0, 190.0, 15.0, spat=[green(0.0)]))
    o = guard.filter(obs(1.4, 195.0, 15.0))  # 5 m before the line at 15 m/s: committed
    assert o.spat[0].phase == Phase.GREEN
    assert guard.counts["stale_spat_committed"] == 1


def test_a_signal_never_heard_of_is_red_when_within_reach(guard):
    o = guard.filter(obs(0.0, 150.0, 5.0))
    assert o.spat[0].phase == Phase.RED


def test_expired_red_countdown_is_a_red_of_unknown_end(guard):
    red = SpatMessage(signal_index=0, position_m=LINE_M, phase=Phase.RED, time_to_change_s=0.0, timestamp_s=5.0)
    o = guard.filter(obs(5.0, 150.0, 5.0, spat=[red]))
    assert o.spat[0].phase == Phase.RED and o.spat[0].time_to_change_s > 8.0


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -3.0])
def test_invalid_speed_is_held_then_passed_on(guard, bad):
    guard.filter(obs(0.0, 100.0, 10.0, spat=[green(0.0)]))
    assert guard.filter(obs(0.2, 102.0, bad, spat=[green(0.2)])).v_mps == 10.0
    late = guard.filter(obs(1.6, 116.0, bad, spat=[green(1.6)])).v_mps  # beyond the 1 s hold
    assert not (late == late and late >= 0.0 and math.isfinite(late))


def test_invalid_position_is_dead_reckoned(guard):
    guard.filter(obs(0.0, 100.0, 10.0))
    assert guard.filter(obs(0.2, math.nan, 10.0)).s_m == pytest.approx(102.0)


def test_lost_radar_track_is_coasted_for_1_s(guard):
    """A track lost 40 m ahead at 10 m/s (beyond the 3 s phantom gap) is coasted, then dropped."""
    guard.filter(obs(0.0, 100.0, 10.0, radar=RadarTrack(gap_m=40.0, rel_speed_mps=-2.0)))
    r = guard.filter(obs(0.4, 104.0, 10.0)).radar
    assert r is not None and r.gap_m == pytest.approx(40.0 + 8.0 * 0.4 - 4.0)
    assert guard.filter(obs(1.6, 116.0, 10.0)).radar is None


def test_a_braking_lead_lost_close_is_coasted_braking_then_kept_as_a_phantom(guard):
    """Lead 12 m ahead braking at 2 m/s^2 (fixes every 0.2 s), then lost: coasted braking on
    (oracle: x0 + v t - a t^2 / 2), then for 2 s braking at acc.lead_decel_max_mps2 (6) to a
    stop, then dropped."""
    v_l, x_l = 10.0, 112.0
    for k in range(11):  # 2 s of fixes: the smoothed estimate converges to -2 m/s^2
        t = 0.2 * k
        guard.filter(obs(t, 100.0 + 10.0 * t, 10.0, radar=RadarTrack(
            gap_m=x_l + v_l * t - t * t - (100.0 + 10.0 * t), rel_speed_mps=(v_l - 2.0 * t) - 10.0)))
    t0, x0, v0 = 2.0, x_l + v_l * 2.0 - 4.0, v_l - 4.0  # the last fix: 6 m/s
    est = -2.0 * (1.0 - (1.0 - LEAD_ACCEL_SMOOTHING) ** 10)  # 10 exact differences of -2 m/s^2, smoothed
    r = guard.filter(obs(t0 + 1.0, 130.0, 8.0)).radar  # the end of the 1 s coast
    assert r.gap_m == pytest.approx(x0 + v0 * 1.0 + 0.5 * est - 130.0, abs=1e-9)
    v1 = v0 + est
    r = guard.filter(obs(t0 + 1.6, 134.0, 7.0)).radar  # phantom: 0.6 s at -6 m/s^2
    tau = min(0.6, v1 / 6.0)
    assert r.gap_m == pytest.approx(x0 + v0 + 0.5 * est + v1 * tau - 3.0 * tau * tau - 134.0, abs=1e-9)
    assert r.rel_speed_mps == pytest.approx(max(v1 - 6.0 * 0.6, 0.0) - 7.0)
    assert guard.counts["phantom_radar"] == 1
    assert guard.filter(obs(t0 + 3.2, 140.0, 3.0)).radar is None  # after 1 s + 2 s: dropped


@pytest.mark.parametrize(("lead_at_m", "lead_v_mps", "phantom"), [
    (LINE_M + 1.6, 6.7, False),  # moving, just past the line: turned off (SUMO run 147)
    (LINE_M - 4.0, 6.7, False),  # rear 4 m before the line, moving: entering the junction
    (LINE_M + 29.0, 6.7, False),  # still in the junction
    (LINE_M - 8.0, 6.7, True),  # before the junction: a blind radar
    (LINE_M + 35.0, 6.7, True),  # past the junction
    (LINE_M - 2.0, 0.0, True),  # standing at the line: it turned nowhere
])
def test_a_lead_lost_while_crossing_an_intersection_is_coasted_not_kept_as_a_phantom(
        guard, lead_at_m, lead_v_mps, phantom):
    """Oracle: the lead's rear in [line - 5 m, line + 30 m] moving at >= 1 m/s -> coasted 1 s at
    its last speed, then dropped; elsewhere (or standing) -> 2 s more of phantom."""
    ego_m = lead_at_m - 12.0
    guard.filter(obs(0.0, ego_m, 8.0, radar=RadarTrack(gap_m=12.0, rel_speed_mps=lead_v_mps - 8.0)))
    r = guard.filter(obs(1.0, ego_m + 8.0, 8.0)).radar  # the end of the coast: the same for both
    assert r.gap_m == pytest.approx(lead_at_m + lead_v_mps - ego_m - 8.0, abs=1e-9)
    late = guard.filter(obs(1.6, ego_m + 12.0, 6.0)).radar
    assert (late is not None) == phantom
    if phantom:
        assert guard.counts["phantom_radar"] == 1


@pytest.mark.parametrize("cut_out", [False, True])
def test_a_close_lead_seen_to_leave_the_lane_is_released_not_kept_as_a_phantom(guard, cut_out):
    """A lead 12 m ahead at 8 m/s, 100 m past the line (no junction), lost: a blind radar's loss
    is coasted 1 s then a phantom for 2 s; a cut-out (the radar saw it leave the lane) is
    released at once, and stays released (the next steps pass None)."""
    guard.filter(obs(0.0, 288.0, 8.0, radar=RadarTrack(gap_m=12.0, rel_speed_mps=0.0)))
    first = guard.filter(obs(0.2, 289.6, 8.0, cut_out=cut_out)).radar
    later = [guard.filter(obs(0.2 + 0.2 * k, 289.6 + 1.6 * k, 8.0)).radar for k in range(1, 10)]
    if cut_out:
        assert first is None and all(r is None for r in later)
        assert guard.counts == {"released_cut_out": 1}
    else:
        assert first is not None and first.gap_m == pytest.approx(12.0)  # 0.2 s coast at 8 m/s, ego at 8 m/s
        assert all(r is not None for r in later)  # coast until 1.2 s, then the phantom
        assert guard.counts["phantom_radar"] >= 1


def test_a_cut_out_with_a_new_target_in_view_passes_the_new_target():
    """The old target leaves and the radar already tracks the next car 40 m on: that track is
    passed unchanged, and a later loss of it is coasted as usual (the flag released only the old)."""
    sc = load_scenario("arcadia")
    g = ObservationGuard(sc.replace(road=RoadConfig(length_m=400.0, speed_limit_mps=15.0), signals=()))
    g.filter(obs(0.0, 100.0, 10.0, radar=RadarTrack(gap_m=12.0, rel_speed_mps=0.0)))
    new = RadarTrack(gap_m=40.0, rel_speed_mps=-1.0)
    assert g.filter(obs(0.2, 102.0, 10.0, radar=new, cut_out=True)).radar == new
    coasted = g.filter(obs(0.4, 104.0, 10.0)).radar
    assert coasted is not None and coasted.gap_m == pytest.approx(40.0 - 0.2)
    assert "released_cut_out" not in g.counts


def test_invalid_radar_values_are_coasted(guard):
    guard.filter(obs(0.0, 100.0, 10.0, radar=RadarTrack(gap_m=20.0, rel_speed_mps=0.0)))
    r = guard.filter(obs(0.2, 102.0, 10.0, radar=RadarTrack(gap_m=-1.0, rel_speed_mps=math.nan))).radar
    assert r.gap_m == pytest.approx(20.0) and r.rel_speed_mps == 0.0


# -- SPaT that never arrives (closed loop) -------------------------------------------------------
def _red_at_start_scenario():
    """One signal 40 m ahead, red from t = -5 s to 25 s (cycle 60 s: green, 3 s yellow, 30 s red)."""

    sc = load_scenario("arcadia")
    sig = SignalConfig(position_m=40.0, cycle_s=60.0, red_s=30.0, yellow_s=3.0, offset_s=-35.0)
    return sc.replace(road=RoadConfig(length_m=200.0, speed_limit_mps=15.0), signals=(sig,)).with_eco(
        max_travel_time_s=120.0)


@pytest.mark.parametrize("controller", ["acc-only", "eco-acc"])
def test_spat_outage_from_the_start_holds_the_line(controller):
    """No message during the first 10 s: the signal is red within stopping reach from t = 0, also
    for a car standing just before the line; the car crosses after the outage, on green."""
    from ecoacc.reliability.episode import run_faulty_episode
    from ecoacc.reliability.faults import FaultSpec
    from ecoacc.sim.loop import LoopOptions

    sc = _red_at_start_scenario()
    ep = run_faulty_episode(sc, seed=0, faults=FaultSpec(spat_outage_s=10.0), traffic="none",
                            loop_options=LoopOptions(controller=controller))
    s = ep.result.summary
    assert s.red_light_violations == 0, s.red_light_violation_events
    assert s.completed
    tr = ep.result.trace
    t, pos = tr.array("t_s"), tr.array("s_m")
    assert pos[t < 10.0].max() < 40.0  # never past the line while blind
    crossed = t[np.argmax(pos >= 40.0)]
    assert crossed >= 25.0 - 0.2  # the red lasts until 25 s: crossed on the next green


@pytest.mark.parametrize("controller", ["acc-only", "eco-acc"])
def test_spat_never_received_is_a_red_of_unknown_end(controller):
    """Every message lost from the start: the car stops before the line and stays there (it never
    learns the green); no red crossed, and the episode ends at its time limit, not past the line."""
    from ecoacc.reliability.episode import run_faulty_episode
    from ecoacc.reliability.faults import FaultSpec
    from ecoacc.sim.loop import LoopOptions

    sc = _red_at_start_scenario()
    ep = run_faulty_episode(sc, seed=0, faults=FaultSpec(spat_loss_prob=1.0), traffic="none",
                            loop_options=LoopOptions(controller=controller))
    s = ep.result.summary
    assert s.red_light_violations == 0 and not s.completed
    assert ep.result.trace.array("s_m").max() < 40.0
    assert ep.result.trace.array("v_mps")[-50:].max() < 0.1  # standing, not creeping


# -- each rule of the guard at its boundary (direct inputs, exact numbers) ------------------------
# Three stop lines at 200, 300 and 400 m; arcadia's numbers: dt 0.2 s, horizon 40 steps (a red of
# unknown end lasts 40 x 0.2 + 1 = 9 s), yellow deceleration 3.5 m/s^2 (stopping reach
# v^2 <= 7 d), d_min 3 m, lead braking assumption 6 m/s^2; holds of 1 s, phantom 2 s.
LINES_M = (200.0, 300.0, 400.0)


def _guard3(**options):
    from ecoacc.control.guard import GuardOptions

    sc = load_scenario("arcadia")
    sigs = tuple(SignalConfig(position_m=p, cycle_s=90.0, red_s=30.0, yellow_s=4.0) for p in LINES_M)
    g = ObservationGuard(sc.replace(road=RoadConfig(length_m=500.0, speed_limit_mps=15.0), signals=sigs),
                         GuardOptions(**options) if options else None)
    assert (g.dt_s, g.reach_decel_mps2, g.d_min_m, g.lead_decel_max_mps2) == (0.2, 3.5, 3.0, 6.0)
    return g


def sensor_counts(g):
    """The guard's counts of its sensor and radar rules (the SPaT ones left out)."""
    return {k: n for k, n in g.counts.items() if "spat" not in k and "red" not in k}


def msg(i, t, *, phase=Phase.GREEN, ttc=30.0, pos=None):
    return SpatMessage(signal_index=i, position_m=LINES_M[i] if pos is None else pos, phase=phase,
                       time_to_change_s=ttc, timestamp_s=t)


def synthetic_red(i, t):
    return SpatMessage(signal_index=i, position_m=LINES_M[i], phase=Phase.RED, time_to_change_s=9.0,
                       timestamp_s=t, synthetic=True)


def test_the_guard_options_are_checked_by_name():
    from ecoacc.config.schema import ConfigError
    from ecoacc.control.guard import GuardOptions

    with pytest.raises(ConfigError, match=r"guard\.spat_max_age_s"):
        GuardOptions(spat_max_age_s=0.0)


def test_an_invalid_time_is_the_last_one_plus_a_step():
    g = _guard3()
    assert g.filter(obs(math.nan, 100.0, 10.0)).t_s == 0.0  # no time yet: 0
    assert g.filter(obs(3.0, 100.0, 10.0)).t_s == 3.0
    assert g.filter(obs(math.inf, 102.0, 10.0)).t_s == pytest.approx(3.2, abs=1e-12)
    assert g.filter(obs(math.nan, 104.0, 10.0)).t_s == pytest.approx(3.4, abs=1e-12)


def test_the_speed_hold_ends_exactly_sensor_hold_s_after_the_last_valid_value():
    g = _guard3()
    g.filter(obs(5.0, 100.0, 10.0))
    assert g.filter(obs(5.5, 105.0, math.nan)).v_mps == 10.0
    assert g.filter(obs(6.0, 110.0, -1.0)).v_mps == 10.0  # exactly 1 s after: still held
    assert sensor_counts(g) == {"held_v_mps": 2}
    assert g.filter(obs(6.25, 112.5, -1.0)).v_mps == -1.0  # beyond: passed on (the ACC stops)
    assert sensor_counts(g) == {"held_v_mps": 2}


def test_the_position_hold_dead_reckons_from_the_last_valid_fix():
    g = _guard3()
    g.filter(obs(5.0, 100.0, 10.0))
    assert g.filter(obs(5.5, -1.0, 10.0)).s_m == pytest.approx(105.0, abs=1e-12)  # negative: invalid
    assert g.filter(obs(6.0, math.nan, 8.0)).s_m == pytest.approx(108.0, abs=1e-12)  # 1 s at the speed now
    assert sensor_counts(g) == {"held_s_m": 2}
    assert math.isnan(g.filter(obs(6.25, math.nan, 8.0)).s_m)


def test_nothing_is_held_before_a_first_valid_value():
    g = _guard3()
    o = g.filter(obs(0.0, math.nan, math.nan))
    assert math.isnan(o.s_m) and math.isnan(o.v_mps) and sensor_counts(g) == {}
    o = g.filter(obs(0.2, math.nan, 10.0))  # a valid speed, still no position to reckon from
    assert math.isnan(o.s_m) and o.v_mps == 10.0 and sensor_counts(g) == {}


def test_no_dead_reckoning_without_a_valid_speed():
    g = _guard3()
    g.filter(obs(0.0, 100.0, math.nan))  # a position, never a speed
    o = g.filter(obs(0.2, math.nan, math.nan))
    assert math.isnan(o.s_m) and sensor_counts(g) == {}
    o = g.filter(obs(0.4, math.nan, -1.0))
    assert math.isnan(o.s_m) and sensor_counts(g) == {}


@pytest.mark.parametrize(("s", "v"), [(math.nan, 10.0), (100.0, -1.0), (100.0, math.nan)])
def test_a_track_seen_without_a_valid_ego_state_is_not_remembered(s, v):
    """The lead's position is the ego's plus the gap: without a valid ego state there is no lead
    to coast when the track is then lost."""
    g = _guard3()
    r = RadarTrack(gap_m=20.0, rel_speed_mps=0.0)
    assert g.filter(obs(0.0, s, v, radar=r)).radar == r  # passed on as measured
    assert g.filter(obs(0.2, 102.0, 10.0)).radar is None


def test_a_negative_gap_is_invalid_and_the_track_is_coasted():
    g = _guard3()
    g.filter(obs(0.0, 100.0, 10.0, radar=RadarTrack(gap_m=20.0, rel_speed_mps=-2.0)))
    r = g.filter(obs(0.2, 102.0, 10.0, radar=RadarTrack(gap_m=-0.5, rel_speed_mps=-2.0))).radar
    assert r == RadarTrack(gap_m=pytest.approx(20.0 - 0.4, abs=1e-12), rel_speed_mps=pytest.approx(-2.0, abs=1e-12))
    assert sensor_counts(g) == {"invalid_radar": 1, "coasted_radar": 1}


def test_a_lost_track_is_not_an_invalid_one():
    g = _guard3()
    g.filter(obs(0.0, 100.0, 10.0, radar=RadarTrack(gap_m=50.0, rel_speed_mps=0.0)))
    g.filter(obs(0.2, 102.0, 10.0))
    assert sensor_counts(g) == {"coasted_radar": 1}


def test_a_repeated_radar_frame_does_not_break_the_estimate():
    g = _guard3()
    r = RadarTrack(gap_m=20.0, rel_speed_mps=0.0)
    g.filter(obs(1.0, 100.0, 10.0, radar=r))
    assert g.filter(obs(1.0, 100.0, 10.0, radar=r)).radar == r  # the same time twice


def _lead_braking_estimate(spacing_s, miss_m=2.0, hold_s=0.5):
    """Fixes at t = 0 (lead 20 m ahead at 10 m/s) and t = spacing_s (lead at 8 m/s, ``miss_m``
    short of its prediction); then lost for 0.4 s (within the hold): the coasted relative speed
    tells the acceleration estimate, 8 + a 0.4 - 10."""
    g = _guard3(radar_hold_s=hold_s)
    g.filter(obs(0.0, 0.0, 10.0, radar=RadarTrack(gap_m=20.0, rel_speed_mps=0.0)))
    s1 = 10.0 * spacing_s
    x1 = 20.0 + 10.0 * spacing_s - miss_m
    g.filter(obs(spacing_s, s1, 10.0, radar=RadarTrack(gap_m=x1 - s1, rel_speed_mps=-2.0)))
    r = g.filter(obs(spacing_s + 0.4, s1 + 4.0, 10.0)).radar
    return (r.rel_speed_mps + 2.0) / 0.4


@pytest.mark.parametrize(("spacing_s", "miss_m", "estimate"), [
    (1.0, 2.0, LEAD_ACCEL_SMOOTHING * -2.0),   # fixes 1 s = 2 x hold apart: the same track
    (1.0, 3.0, LEAD_ACCEL_SMOOTHING * -2.0),   # 3 m from the prediction: still the same track
    (1.0, 3.25, 0.0),                          # further: a new vehicle, the estimate restarts
    (1.25, 2.0, 0.0),                          # more than 2 x hold apart: restarts
])
def test_the_lead_acceleration_estimate_restarts_for_a_new_track(spacing_s, miss_m, estimate):
    assert _lead_braking_estimate(spacing_s, miss_m) == pytest.approx(estimate, abs=1e-9)


@pytest.mark.parametrize(("gap_m", "v", "phantom"), [
    (33.0, 10.0, True),    # d_min + 3 s x 10 m/s = 33 m: close (the boundary included)
    (33.25, 10.0, False),
    (25.0, 10.0, True),
    (18.0, 2.0, True),     # slow: d_min + 15 m
    (18.25, 2.0, False),
])
def test_a_lost_track_is_a_phantom_within_the_time_gap_or_15_m(gap_m, v, phantom):
    g = _guard3()
    g.filter(obs(0.0, 20.0, v, radar=RadarTrack(gap_m=gap_m, rel_speed_mps=0.0)))
    assert (g.filter(obs(1.5, 20.0 + 1.5 * v, v)).radar is not None) is phantom


def test_the_coast_lasts_exactly_radar_hold_s():
    g = _guard3()
    g.filter(obs(0.0, 20.0, 10.0, radar=RadarTrack(gap_m=60.0, rel_speed_mps=0.0)))
    assert g.filter(obs(1.0, 30.0, 10.0)).radar is not None
    assert g.filter(obs(1.25, 32.5, 10.0)).radar is None


@pytest.mark.parametrize(("rear_m", "lead_v", "turning"), [
    (195.0, 6.0, True),    # exactly 5 m before the line
    (194.5, 6.0, False),
    (230.0, 6.0, True),    # exactly 30 m past it
    (230.5, 6.0, False),
    (210.0, 1.0, True),    # exactly the junction speed
    (210.0, 0.75, False),
])
def test_the_junction_zone_boundaries(rear_m, lead_v, turning):
    """A turning lead is only coasted (gone after the hold); any other close one is a phantom."""
    g = _guard3()
    ego = rear_m - 12.0
    g.filter(obs(0.0, ego, lead_v, radar=RadarTrack(gap_m=12.0, rel_speed_mps=0.0)))
    assert (g.filter(obs(1.5, ego, 0.0)).radar is None) is turning


def test_braking_to_a_stop_stands_still():
    from ecoacc.control.guard import _braking

    assert _braking(10.0, 4.0, -2.0, 5.0) == (14.0, 0.0)  # stops after 2 s, 4 m on
    assert _braking(10.0, 4.0, 0.0, 5.0) == (30.0, 4.0)
    assert _braking(10.0, 4.0, -2.0, 1.0) == (13.0, 2.0)


# ---- SPaT -------------------------------------------------------------------------------------

@pytest.mark.parametrize("bad", [
    dict(i=3), dict(i=-1), dict(pos=-1.0), dict(pos=math.nan), dict(ttc=-0.5), dict(ttc=math.inf),
    dict(t=math.nan), dict(t=0.5),  # a time stamp after the observation's
])
def test_an_invalid_spat_message_is_dropped_and_counted(bad):
    """Each check on its own: the message is not kept, so the first signal (which has no other
    message, 100 m ahead at 10 m/s: within reach) is a red of unknown end."""
    g = _guard3()
    bad = dict(bad)  # the parameter is shared between runs
    m = msg(0, bad.pop("t", 0.0), **{k: v for k, v in bad.items() if k != "i"})
    if "i" in bad:
        m = dataclasses.replace(m, signal_index=bad["i"])
    o = g.filter(obs(0.0, 100.0, 10.0, spat=[m]))
    assert o.spat == (synthetic_red(0, 0.0),)
    assert g.counts == {"invalid_spat": 1, "stale_spat_red": 1}


def test_a_spat_message_with_a_non_integer_index_is_dropped():
    g = _guard3()
    o = g.filter(obs(0.0, 100.0, 10.0, spat=[dataclasses.replace(msg(0, 0.0), signal_index=0.0)]))
    assert o.spat == (synthetic_red(0, 0.0),) and g.counts["invalid_spat"] == 1


def test_the_newest_message_of_a_signal_wins_and_a_late_one_is_ignored():
    g = _guard3()
    g.filter(obs(1.0, 100.0, 10.0, spat=[msg(0, 1.0, ttc=20.0)]))
    o = g.filter(obs(1.2, 102.0, 10.0, spat=[msg(0, 0.5, ttc=25.0)]))  # delayed, older
    assert o.spat[0] == msg(0, 1.0, ttc=20.0)
    o = g.filter(obs(1.4, 104.0, 10.0, spat=[msg(0, 1.0, ttc=19.0)]))  # same stamp: the latest
    assert o.spat[0] == msg(0, 1.0, ttc=19.0)


def test_without_a_valid_ego_state_the_spat_is_passed_on_as_received():
    assert _guard3().filter(obs(0.0, 100.0, -1.0)).spat == ()
    assert _guard3().filter(obs(0.0, math.nan, 10.0)).spat == ()
    raw = (msg(1, 0.0),)
    assert _guard3().filter(obs(0.0, math.nan, 10.0, spat=raw)).spat == raw


def test_a_line_at_the_front_bumper_is_behind():
    g = _guard3()
    o = g.filter(obs(0.0, 200.0, 0.0, spat=[msg(1, 0.0), msg(2, 0.0)]))
    assert o.spat == (msg(1, 0.0), msg(2, 0.0))


def test_spat_exactly_spat_max_age_s_old_is_fresh():
    g = _guard3()
    g.filter(obs(0.0, 100.0, 10.0, spat=[msg(0, 0.0)]))
    assert g.filter(obs(1.0, 110.0, 10.0)).spat == (msg(0, 0.0),)


def test_signals_beyond_the_first_pass_when_fresh_and_are_left_out_when_stale():
    g = _guard3()
    o = g.filter(obs(0.0, 100.0, 10.0, spat=[msg(0, 0.0), msg(1, 0.0), msg(2, 0.0)]))
    assert o.spat == (msg(0, 0.0), msg(1, 0.0), msg(2, 0.0))
    o = g.filter(obs(1.5, 115.0, 10.0, spat=[msg(0, 1.5), msg(2, 1.5)]))  # signal 1 stale
    assert o.spat == (msg(0, 1.5), msg(2, 1.5))
    o = g.filter(obs(1.7, 117.0, 10.0, spat=[msg(1, 1.7), msg(2, 1.7)]))  # the first one stale now
    assert o.spat == (msg(0, 1.5), msg(1, 1.7), msg(2, 1.7))  # 0.2 s old: fresh still


@pytest.mark.parametrize(("ttc", "age", "expired"), [(0.5, 0.6, True), (0.5, 0.5, True), (0.8, 0.0, False),
                                                     (0.8, 0.6, False)])
def test_a_red_whose_countdown_ran_out_is_a_red_of_unknown_end(ttc, age, expired):
    g = _guard3()
    red = msg(0, 2.0, phase=Phase.RED, ttc=ttc)
    g.filter(obs(2.0, 100.0, 10.0, spat=[red]))
    o = g.filter(obs(2.0 + age, 100.0, 10.0))
    assert o.spat == ((synthetic_red(0, 2.0 + age),) if expired else (red,))
    assert g.counts == ({"expired_red": 1 + (age == 0.0)} if expired else {})


def test_an_expired_red_is_a_red_of_unknown_end_even_when_committed():
    g = _guard3()
    red = msg(0, 2.0, phase=Phase.RED, ttc=0.0)
    o = g.filter(obs(2.0, 199.0, 15.0, spat=[red]))  # 1 m before the line at 15 m/s
    assert o.spat == (synthetic_red(0, 2.0),) and g.counts == {"expired_red": 1}


@pytest.mark.parametrize(("s", "v", "red"), [
    (193.0, 7.0, True),     # v^2 = 49 = 7 x 7 m: exactly within reach
    (193.25, 7.0, False),
    (188.0, 10.0, False),   # 100 > 7 x 12 = 84
    (170.0, 10.0, True),    # 100 <= 7 x 30
    (199.75, 0.0, True),    # standing just before the line
])
def test_stale_spat_is_red_exactly_within_stopping_reach(s, v, red):
    g = _guard3()
    g.filter(obs(0.0, s, v, spat=[msg(0, 0.0)]))
    o = g.filter(obs(1.5, s, v))
    assert o.spat == ((synthetic_red(0, 1.5),) if red else (msg(0, 0.0),))
    assert g.counts == ({"stale_spat_red": 1} if red else {"stale_spat_committed": 1})


def test_an_accelerating_lead_lost_is_coasted_at_its_last_speed_not_faster():
    """Fixes at 10 then 12 m/s (estimate 0.3 x 2 / 0.4 > 0): lost, it is coasted at 12 m/s (a
    lead that sped up is not assumed to go on speeding up: that would open the gap)."""
    g = _guard3()
    g.filter(obs(0.0, 0.0, 10.0, radar=RadarTrack(gap_m=40.0, rel_speed_mps=0.0)))
    g.filter(obs(0.4, 4.0, 10.0, radar=RadarTrack(gap_m=40.0 + 4.4 - 4.0, rel_speed_mps=2.0)))
    r = g.filter(obs(0.8, 8.0, 10.0)).radar
    assert r.rel_speed_mps == pytest.approx(2.0, abs=1e-12)
    assert r.gap_m == pytest.approx(44.4 + 12.0 * 0.4 - 8.0, abs=1e-12)
