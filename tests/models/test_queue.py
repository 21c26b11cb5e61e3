"""Queues the ego can see (``ecoacc.models.queue``): what the radar shows of the queue at the
next stop line, the windows the planner plans on with it, and the tracker that keeps it.

- the reading of one observation, case by case (empty lane, beyond range, the lead past the
  stop line, a standing queue of n, a moving lead);
- the built-in traffic's discharge (``discharge_of``) against queues of real built-in episodes
  it never saw: every standing vehicle's position is read from its rear exactly, and its
  crossing delay is within a step of the table;
- the windows against hand-computed ones for each signal model (fixed, adaptive, stretch, live),
  the seen delay at the green it concerns only;
- the tracker: news, the standing queue kept while it discharges, dropped at the next red.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ecoacc.config.scenario import Pmf, SignalConfig, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.envs.traffic import discharge_of
from ecoacc.models.actuated import ActuatedHistory, LiveTiming, live_crossing_windows
from ecoacc.models.observation import Observation, RadarTrack, SpatMessage
from ecoacc.models.queue import QueueDischarge, QueueView, seen_queue_delay_s
from ecoacc.models.signals import Phase, SignalForecast, SignalTimeline
from ecoacc.sim.eco_task import QUEUE_REPLAN_TOL_S, SpatTracker

TABLE = QueueDischarge(clear_s=(1.0, 4.0, 6.0, 8.0), first_rear_m=5.0, jam_spacing_m=7.0, headway_s=2.0)
VIEW = QueueView(150.0, TABLE)
STOP_M = 500.0


def _obs(s_m, *, radar=None, v=10.0, phase=Phase.RED, t=0.0, synthetic=False):
    msg = SpatMessage(signal_index=0, position_m=STOP_M, phase=phase, time_to_change_s=10.0, timestamp_s=t,
                      synthetic=synthetic)
    return Observation(t_s=t, s_m=s_m, v_mps=v, a_mps2=0.0, radar=radar, spat=(msg,), done=False)


def _standing(gap_m, v=10.0):
    return RadarTrack(gap_m=gap_m, rel_speed_mps=-v)  # a lead at 0 m/s


# -- one observation ---------------------------------------------------------------------------
def test_an_empty_lane_within_range_has_no_queue_delay_and_beyond_range_nothing_is_known():
    assert seen_queue_delay_s(_obs(STOP_M - 150.0), VIEW) == 0.0
    assert seen_queue_delay_s(_obs(STOP_M - 150.5), VIEW) is None
    assert seen_queue_delay_s(_obs(STOP_M - 100.0, radar=_standing(100.5)), VIEW) == 0.0  # past the line
    assert seen_queue_delay_s(_obs(STOP_M - 100.0, synthetic=True), VIEW) is None  # a guard's red


def test_a_standing_queue_gives_the_delay_of_the_position_behind_it():
    """The lead's rear ``d`` from the stop line: ``n = 1 + round((d - 5) / 7)`` standing, and the
    ego's delay is the ``n + 1``-th vehicle's, ``clear_s[n]``; beyond the table, ``headway_s``
    per vehicle."""
    for rear, n in ((5.0, 1), (8.4, 1), (12.0, 2), (19.0, 3), (33.0, 5), (40.0, 6)):
        ego = STOP_M - 120.0
        got = seen_queue_delay_s(_obs(ego, radar=_standing(120.0 - rear)), VIEW)
        assert got == pytest.approx({1: 4.0, 2: 6.0, 3: 8.0, 5: 12.0, 6: 14.0}[n]), (rear, n)
        assert TABLE.vehicles_ahead(rear) == n


def test_an_invalid_radar_track_shows_nothing():
    """A NaN gap or relative speed (an invalid-value fault the ACC rejects) is no information,
    not an error (campaign run 307 of seed 2019 raised here)."""
    for track in (RadarTrack(gap_m=math.nan, rel_speed_mps=-10.0), RadarTrack(gap_m=40.0, rel_speed_mps=math.nan),
                  RadarTrack(gap_m=math.inf, rel_speed_mps=-10.0)):
        assert seen_queue_delay_s(_obs(STOP_M - 100.0, radar=track), VIEW) is None
    assert seen_queue_delay_s(_obs(STOP_M - 100.0, radar=_standing(40.0), v=math.nan), VIEW) is None


def test_a_moving_lead_hides_the_queue():
    obs = _obs(STOP_M - 100.0, radar=RadarTrack(gap_m=40.0, rel_speed_mps=-9.0))  # lead at 1 m/s
    assert seen_queue_delay_s(obs, VIEW) is None
    slow = _obs(STOP_M - 100.0, radar=RadarTrack(gap_m=40.0, rel_speed_mps=-9.6))  # 0.4 m/s: standing
    assert seen_queue_delay_s(slow, VIEW) == pytest.approx(TABLE.delay_s(TABLE.vehicles_ahead(60.0)))


def test_a_discharge_table_must_be_a_non_decreasing_delay_per_position():
    for bad in ((1.0,), (2.0, 1.0), (1.0, float("nan")), (-1.0, 2.0)):
        with pytest.raises(ValueError, match="clear_s"):
            QueueDischarge(clear_s=bad, first_rear_m=5.0, jam_spacing_m=7.0, headway_s=2.0)
    with pytest.raises(ValueError, match="jam_spacing_m"):
        QueueDischarge(clear_s=(1.0, 2.0), first_rear_m=5.0, jam_spacing_m=0.0, headway_s=2.0)
    with pytest.raises(ValueError, match="headway_s"):
        QueueDischarge(clear_s=(1.0, 2.0), first_rear_m=5.0, jam_spacing_m=7.0, headway_s=0.0)


# -- the built-in traffic's discharge against its own episodes ---------------------------------
def _builtin_discharges(seed: int, duration_s: float):
    """(position, rear [m], crossing delay [s]) of every vehicle standing in a queue at a green
    onset of arcadia's built-in traffic, the ego standing still at the start of the road."""
    sc = load_scenario("arcadia")
    env = BuiltinCorridorEnv(sc, options=dataclasses.replace(_env_options(), signal_horizon_s=duration_s + 60.0))
    length = sc.traffic.vehicle_length_m
    stops = [sig.position_m for sig in sc.signals]
    try:
        env.reset(seed)
        onsets = [env.red_windows(i, 0.0, duration_s)[:, 1] for i in range(len(stops))]
        rows, waiting = [], {}
        prev_t = 0.0
        for _ in range(int(duration_s / env.dt_s)):
            obs, _ = env.step(sc.vehicle.wheel_torque_min_nm)
            t = obs.t_s
            cars = env.surrounding_vehicles()
            pos = dict(zip(cars.vehicle_id, cars.s_m, strict=True))
            for i, stop in enumerate(stops):
                if not np.any((onsets[i] > prev_t) & (onsets[i] <= t)):
                    continue
                onset = float(onsets[i][(onsets[i] > prev_t) & (onsets[i] <= t)][0])
                ahead = np.argsort(-cars.s_m)
                last_rear, k = stop, 0
                for j in ahead:
                    front = cars.s_m[j]
                    if front >= stop:
                        continue
                    if cars.v_mps[j] >= 0.5 or last_rear - front > 6.0:
                        break
                    k += 1
                    waiting[cars.vehicle_id[j]] = (onset, k, stop - (front - length), stop)
                    last_rear = front - length
            for vid, (onset, k, rear, stop) in list(waiting.items()):
                if vid not in pos or pos[vid] >= stop:
                    rows.append((k, rear, t - onset))
                    del waiting[vid]
            prev_t = t
    finally:
        env.close()
    return np.asarray(rows)


def _env_options():
    from ecoacc.envs.builtin import EnvOptions

    return EnvOptions()


def test_the_builtin_discharge_table_holds_on_episodes_it_never_saw():
    """``discharge_of`` drives one idealised queue (mean desired speed, no entries, no turns).
    On 15 minutes of arcadia's built-in traffic (random desired speeds, side entries, turns,
    arcadia's signals) every standing vehicle's position is read from its rear exactly, and each
    crosses at most a step after the table's delay for its position (the chance constraint
    holds) and at most two steps before it (the table is not loose): the faster ones had
    higher desired speeds (measured: 0.4 s early 9 times, 0.2 s 18 times, late 0.2 s once,
    142 exact, of 170)."""
    sc = load_scenario("arcadia")
    table = discharge_of(sc.traffic, sc.acc.dt_s)
    rows = _builtin_discharges(seed=5, duration_s=900.0)
    assert len(rows) > 100 and rows[:, 0].max() >= 6
    k, rear, delay = rows[:, 0].astype(int), rows[:, 1], rows[:, 2]
    assert all(table.vehicles_ahead(r) == kk for kk, r in zip(k, rear, strict=True))
    late = delay - np.array([table.clear_s[kk - 1] for kk in k])
    assert late.max() <= sc.acc.dt_s + 1e-9 and late.min() >= -2.0 * sc.acc.dt_s - 1e-9, (late.min(), late.max())


def test_the_builtin_view_measures_its_discharge_only_when_a_standing_queue_is_seen(monkeypatch):
    """``BuiltinCorridorEnv.queue_view()`` hands out the table as a function: an empty lane and
    a moving lead never need it, so a trip that sees no standing queue (every ``traffic="none"``
    trip) never simulates the discharge; the first standing queue measures it, the same table
    ``discharge_of`` gives."""
    import ecoacc.envs.traffic as traffic

    sc = load_scenario("arcadia")
    calls = []
    measure = traffic.discharge_of
    monkeypatch.setattr(traffic, "discharge_of", lambda *a: calls.append(a) or measure(*a))
    view = BuiltinCorridorEnv(sc, traffic="none").queue_view()
    assert view.range_m == _env_options().radar_range_m
    assert seen_queue_delay_s(_obs(STOP_M - 100.0), view) == 0.0  # an empty lane
    assert seen_queue_delay_s(_obs(STOP_M - 100.0, radar=RadarTrack(gap_m=40.0, rel_speed_mps=-5.0)), view) is None
    assert calls == []
    table = discharge_of(sc.traffic, sc.acc.dt_s)
    got = seen_queue_delay_s(_obs(STOP_M - 100.0, radar=_standing(100.0 - table.first_rear_m)), view)
    assert len(calls) == 1 and got == table.clear_s[1]
    assert view.table() == table and VIEW.table() is TABLE


# -- windows -----------------------------------------------------------------------------------
SIG = SignalConfig(position_m=STOP_M, cycle_s=60.0, red_s=25.0, yellow_s=5.0, offset_s=0.0,
                   queue_delay_s=Pmf(values=(10.0,), probs=(1.0,)))  # green [60 n, 60 n + 30), yellow to 35


def test_the_seen_delay_replaces_the_learned_one_at_the_green_it_concerns_only():
    """Seen in a red (t = 40): the next green (60) opens at 60 + seen, the others at onset + 10.
    Seen in a green (t = 15): the current one (0). Seen in a yellow (t = 32): the next one."""
    base = SignalForecast(SIG).crossing_windows(0.0, 200.0, 0.9)
    assert np.allclose(base, [[10.0, 30.0], [70.0, 90.0], [130.0, 150.0], [190.0, 210.0]])
    for seen_at, changed in ((40.0, 1), (15.0, 0), (32.0, 1)):
        w = SignalForecast(SIG, seen_queue_s=2.0, seen_at_s=seen_at).crossing_windows(0.0, 200.0, 0.9)
        want = base[:, 0].copy()
        want[changed] = 60.0 * changed + 2.0
        assert np.allclose(w[:, 0], want), (seen_at, w)
        assert np.allclose(w[:, 1], base[:, 1])


def test_no_window_opens_before_the_acc_would_cross():
    """``hold_s`` (the ACC's hold of a red line, ``AccConfig.green_hold_s``) floors every window's
    delay after its onset, the learned one and the seen one; a longer delay stays."""
    hold = load_scenario("arcadia").acc.green_hold_s
    assert hold == pytest.approx(2.2)
    w = SignalForecast(SIG).crossing_windows(0.0, 200.0, 0.9, hold_s=12.0)
    assert np.allclose(w[:, 0], [12.0, 72.0, 132.0, 192.0])
    w = SignalForecast(SIG).crossing_windows(0.0, 200.0, 0.9, hold_s=hold)
    assert np.allclose(w[:, 0], [10.0, 70.0, 130.0, 190.0])  # the learned 10 s is longer
    seen = SignalForecast(SIG, seen_queue_s=0.0, seen_at_s=40.0).crossing_windows(0.0, 200.0, 0.9, hold_s=hold)
    assert np.allclose(seen[:, 0], [10.0, 60.0 + hold, 130.0, 190.0])


def test_the_seen_delay_of_an_adaptive_signal_keeps_its_unheard_extension():
    ext = Pmf(values=(0.0, 4.0), probs=(0.5, 0.5))
    sig = dataclasses.replace(SIG, adaptive=True, red_extension_s=ext)
    w = SignalForecast(sig, seen_queue_s=3.0, seen_at_s=10.0).crossing_windows(0.0, 100.0, 0.9)
    assert w[0, 0] == pytest.approx(0.0 + 4.0 + 3.0)  # the extension's 0.9 quantile, then the queue
    assert w[1, 0] == pytest.approx(60.0 + 14.0)  # the next cycle: alpha's quantile (10 + 4)
    known = SignalForecast(sig, ((0, 2.0),), seen_queue_s=3.0, seen_at_s=10.0).crossing_windows(0.0, 100.0, 0.9)
    assert known[0, 0] == pytest.approx(2.0 + 3.0)  # the onset heard: the queue alone


def test_the_seen_delay_of_a_stretching_signal_applies_to_its_coming_green():
    """Known onsets 2 and 66; seen at 40, after the first green (to 32): the green from 66 opens
    at 67; the forecast one from 66 + 60 at 126 + alpha's quantile (10 + 6)."""
    sig = dataclasses.replace(SIG, adaptive=True, red_extension_model="stretch",
                              red_extension_s=Pmf(values=(0.0, 6.0), probs=(0.5, 0.5)))
    known = ((0, 2.0), (1, 66.0))
    w = SignalForecast(sig, known, seen_queue_s=1.0, seen_at_s=40.0).crossing_windows(0.0, 300.0, 0.9)
    assert np.allclose(w[:3, 0], [2.0 + 10.0, 66.0 + 1.0, 126.0 + 16.0])
    plain = SignalForecast(sig, known).crossing_windows(0.0, 300.0, 0.9)
    assert np.allclose(np.delete(w, 1, axis=0), np.delete(plain, 1, axis=0))


def test_the_seen_delay_of_a_live_signal_applies_at_its_next_onset_after_a_red():
    h = ActuatedHistory(green_s=np.array([30.0, 30.0]), red_s=np.array([25.0, 30.0]),
                        excess_green_resting_s=np.zeros(0), excess_green_called_s=np.zeros(0),
                        excess_red_s=np.array([0.0, 2.0]), seed=0, horizon_s=3600.0)
    red = LiveTiming(t_s=10.0, phase=Phase.RED, min_end_s=20.0, max_end_s=30.0)
    plain = live_crossing_windows(SIG, h, red, 0.0, 300.0, 0.9, 10.0, 0.0)
    seen = live_crossing_windows(SIG, h, red, 0.0, 300.0, 0.9, 10.0, 0.0, q_next_s=0.0)
    assert seen[0, 0] == pytest.approx(plain[0, 0] - 10.0)
    assert np.allclose(seen[1:], plain[1:]) and np.allclose(seen[:, 1], plain[:, 1])
    green = LiveTiming(t_s=10.0, phase=Phase.GREEN, min_end_s=20.0, max_end_s=20.0)
    assert np.allclose(live_crossing_windows(SIG, h, green, 0.0, 300.0, 0.9, 10.0, 0.0, q_next_s=0.0),
                       live_crossing_windows(SIG, h, green, 0.0, 300.0, 0.9, 10.0, 0.0))


# -- the tracker -------------------------------------------------------------------------------
def _tracker(mode="shorter"):
    sc = load_scenario("arcadia")
    sig = dataclasses.replace(SIG, position_m=sc.signals[0].position_m)
    sc = dataclasses.replace(sc, signals=(sig,), eco=dataclasses.replace(sc.eco, see_queues=mode))
    return SpatTracker(sc, queue_view=VIEW), sig.position_m


def test_the_tracker_keeps_a_standing_queue_while_it_discharges_and_drops_it_at_the_next_red():
    """SPaT as programmed (green [60 n, 60 n + 30), red from 35): only the queue is news."""
    tr, stop = _tracker()
    timeline = SignalTimeline(dataclasses.replace(SIG, position_m=stop))

    def see(s, radar, t):
        msg = SpatMessage(signal_index=0, position_m=stop, phase=timeline.phase_at(t),
                          time_to_change_s=timeline.time_to_change_s(t), timestamp_s=t)
        news = tr.update(Observation(t_s=t, s_m=s, v_mps=0.0 if radar else 10.0, a_mps2=0.0, radar=radar,
                                     spat=(msg,), done=False))
        return news, tr.forecasts()[0].seen_queue_s

    ego = stop - 100.0
    assert see(stop - 200.0, None, 40.0) == (False, None)  # beyond range: unknown
    assert see(ego, RadarTrack(gap_m=100.0 - 19.0, rel_speed_mps=0.0), 41.0) == (True, 8.0)  # 3 standing
    small = RadarTrack(gap_m=100.0 - 19.0 - 0.5 * QUEUE_REPLAN_TOL_S, rel_speed_mps=0.0)
    assert see(ego, small, 42.0) == (False, 8.0)  # the same queue
    assert see(ego, RadarTrack(gap_m=75.0, rel_speed_mps=3.0), 65.0) == (False, 8.0)  # green: discharging
    assert see(ego + 10.0, RadarTrack(gap_m=60.0, rel_speed_mps=3.0), 92.0) == (False, 8.0)  # yellow
    assert see(ego + 12.0, RadarTrack(gap_m=60.0, rel_speed_mps=3.0), 96.0) == (True, None)  # the next red
    assert see(ego + 14.0, None, 97.0) == (True, 0.0)  # the lane empty again


def test_an_empty_lane_is_forgotten_as_soon_as_a_moving_vehicle_is_ahead():
    tr, stop = _tracker()
    msg = SpatMessage(signal_index=0, position_m=stop, phase=Phase.RED, time_to_change_s=5.0, timestamp_s=0.0)
    assert tr.update(Observation(t_s=0.0, s_m=stop - 100.0, v_mps=10.0, a_mps2=0.0, radar=None, spat=(msg,),
                                 done=False))
    tr.forecasts()
    cut_in = RadarTrack(gap_m=20.0, rel_speed_mps=-2.0)
    assert tr.update(Observation(t_s=0.2, s_m=stop - 98.0, v_mps=10.0, a_mps2=0.0, radar=cut_in, spat=(msg,),
                                 done=False))
    assert tr.forecasts()[0].seen_queue_s is None


def _seen_behind_standing_leads(mode, steps):
    """The tracked delay after each ``(t, rear)``: the ego standing 100 m before the line, its
    radar's lead standing with its rear ``rear`` from it, SPaT as programmed."""
    tr, stop = _tracker(mode)
    timeline = SignalTimeline(dataclasses.replace(SIG, position_m=stop))
    seen = []
    for t, rear in steps:
        msg = SpatMessage(signal_index=0, position_m=stop, phase=timeline.phase_at(t),
                          time_to_change_s=timeline.time_to_change_s(t), timestamp_s=t)
        tr.update(Observation(t_s=t, s_m=stop - 100.0, v_mps=0.0, a_mps2=0.0,
                              radar=RadarTrack(gap_m=100.0 - rear, rel_speed_mps=0.0), spat=(msg,), done=False))
        seen.append(tr.forecasts()[0].seen_queue_s)
    return seen


@pytest.mark.parametrize("mode", ["shorter", "all", "off"])
def test_a_queue_longer_than_the_learned_delay_counts_only_when_all_are_asked_for(mode):
    """The learned delay is 10 s. Five standing (rear 33 m): 12 s, later than it: kept with
    ``"all"`` only; two standing (6 s): kept with ``"shorter"`` and ``"all"``; ``"off"``: none."""
    seen = _seen_behind_standing_leads(mode, ((40.0, 33.0), (41.0, 12.0)))
    assert seen == {"shorter": [None, 6.0], "all": [12.0, 6.0], "off": [None, None]}[mode]


def test_a_queue_that_grows_past_the_learned_delay_is_dropped_not_kept():
    """``"shorter"``: two standing (6 s, kept), then the radar's lead is a later arrival standing
    further back (five: 12 s, past the learned 10 s): the learned delay again, not the 6 s."""
    seen = _seen_behind_standing_leads("shorter", ((40.0, 12.0), (41.0, 33.0)))
    assert seen == [6.0, None]
