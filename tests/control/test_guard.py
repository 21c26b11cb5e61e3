"""The observation guard: stale SPaT is red within stopping reach, plausibility holds, radar coasting."""

from __future__ import annotations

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


def obs(t, s, v, *, spat=(), radar=None):
    return Observation(t_s=t, s_m=s, v_mps=v, a_mps2=0.0, radar=radar, spat=tuple(spat), done=False)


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
