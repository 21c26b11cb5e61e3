"""A queue the roadside unit broadcasts (``v2i.queue_length``, J2735 ``queueLength``).

- the queue length at each stop line from vehicle positions, against hand-built queues;
- the discharge table's inverse (``vehicles_cleared``), the Poisson quantile against scipy, the
  approach density a history implies, worked by hand;
- the vehicles ahead a broadcast and the radar give (the model ``bench_queue_broadcast.py``
  measures; the planner does not use it yet), case by case, by hand;
- the environments: the built-in one broadcasts the queue the ego stands in to the metre, and
  the J2735 form and the SIL wire carry it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import stats

from ecoacc.config.scenario import Pmf
from ecoacc.errors import ConfigError
from ecoacc.models.observation import Observation, RadarTrack, SpatMessage
from ecoacc.models.queue import (
    QueueDischarge,
    QueueView,
    approach_density_veh_per_m,
    broadcast_queue_delay_s,
    poisson_quantile,
    standing_queue_lengths_m,
)
from ecoacc.models.signals import Phase
from ecoacc.v2i.j2735 import UtcClock, spat_from_j2735, spat_to_j2735

TABLE = QueueDischarge(clear_s=(1.0, 4.0, 6.0, 8.0), first_rear_m=5.0, jam_spacing_m=7.0, headway_s=2.0)
VIEW = QueueView(150.0, TABLE)
STOP_M = 500.0


def _obs(s_m, queue_m, *, radar=None, v=10.0, phase=Phase.RED):
    msg = SpatMessage(signal_index=0, position_m=STOP_M, phase=phase, time_to_change_s=10.0, timestamp_s=0.0,
                      queue_length_m=queue_m)
    return Observation(t_s=0.0, s_m=s_m, v_mps=v, a_mps2=0.0, radar=radar, spat=(msg,), done=False)


# -- the queue length from positions --------------------------------------------------------------
def test_the_queue_length_runs_from_the_stop_line_to_the_last_standing_rear():
    """Stop lines at 100 and 300 m, 5 m vehicles. At 100: fronts 99 and 92 standing (gaps 1 and
    2 m: in the queue), 80 standing but 7 m behind the rear at 87 (not in it): 100 - 87 = 13 m.
    At 300: the closest vehicle at 298 moves, so no queue, and a vehicle standing 50 m before the
    line is no queue either."""
    front = [92.0, 99.0, 80.0, 298.0, 250.0]
    got = standing_queue_lengths_m([100.0, 300.0], front, [5.0] * 5, [0.0, 0.0, 0.0, 3.0, 0.0])
    assert got == pytest.approx([13.0, 0.0], abs=1e-12)
    # the one at 298 standing too: 300 - 293 = 7 m; the queue at 100 unchanged
    got = standing_queue_lengths_m([100.0, 300.0], front, [5.0] * 5, [0.0, 0.0, 0.0, 0.4, 0.0])
    assert got == pytest.approx([13.0, 7.0], abs=1e-12)


def test_a_queue_is_cut_at_the_previous_stop_line():
    """A queue at 60 m that spills back over the line at 40 m counts only its 20 m approach."""
    front = [59.0, 53.0, 47.0, 41.0, 35.0]  # each 1 m behind the one ahead's rear
    got = standing_queue_lengths_m([40.0, 60.0], front, [5.0] * 5, [0.0] * 5)
    assert got[1] == pytest.approx(20.0)
    assert got[0] == pytest.approx(10.0)  # 41 is past 40; from 35 back: 40 - 30


# -- the pieces of the estimate ----------------------------------------------------------------
def test_vehicles_cleared_inverts_the_position_delays():
    """``delay_s(n)`` is the delay of the vehicle behind ``n`` standing ones, i.e. of the
    ``n + 1``-th: a queue that clears then held ``n + 1`` (beyond the table too)."""
    for n in range(0, 12):
        assert TABLE.vehicles_cleared(TABLE.delay_s(n)) == (n + 1 if n else 0)
    assert TABLE.vehicles_cleared(0.99) == 0 and TABLE.vehicles_cleared(5.0) == 2


@pytest.mark.parametrize("mean", [0.0, 0.3, 1.0, 2.7, 9.5, 40.0])
@pytest.mark.parametrize("eta", [0.5, 0.7, 0.9, 0.99])
def test_the_poisson_quantile_is_scipys(mean, eta):
    want = 0 if mean == 0.0 else int(stats.poisson.ppf(eta, mean))
    assert poisson_quantile(mean, eta) == want


def test_the_approach_density_is_the_mean_queue_over_a_red_at_the_limit():
    """Delays 0 s (p 0.5) and 6 s (p 0.5, a queue of 3): mean queue 1.5 vehicles over a 30 s red
    at 10 m/s, 1.5 / 300 veh/m."""
    pmf = Pmf(values=(0.0, 6.0), probs=(0.5, 0.5))
    assert approach_density_veh_per_m(pmf, TABLE, 30.0, 10.0) == pytest.approx(1.5 / 300.0)


# -- the delay from a broadcast ----------------------------------------------------------------
def test_a_broadcast_queue_with_the_stretch_to_it_seen_empty_gives_its_own_discharge():
    """Ego 160 m before the line, radar 150 m, queue 19 m (3 standing): the radar sees up to
    150 m, the tail is at 141 m, nothing is hidden: alpha = clear_s[3] = 8 s, whatever the density."""
    assert broadcast_queue_delay_s(_obs(STOP_M - 160.0, 19.0), VIEW, 0.05, 0.9) == pytest.approx(8.0)
    # no queue: at 150 m nothing is hidden; at 160 m 10 m are, Poisson(0.5) has 0.9 quantile 1: clear_s[1]
    assert broadcast_queue_delay_s(_obs(STOP_M - 150.0, 0.0), VIEW, 0.05, 0.9) == 0.0
    assert broadcast_queue_delay_s(_obs(STOP_M - 160.0, 0.0), VIEW, 0.05, 0.9) == pytest.approx(4.0)


def test_the_hidden_stretch_adds_the_eta_quantile_of_its_poisson_count():
    """Ego 400 m before the line, queue 12 m (2 standing), radar 150 m: 238 m hidden at
    0.01 veh/m, Poisson(2.38) whose 0.9 quantile is 4: 6 ahead, clear_s[3] + 3 * 2 s = 14 s."""
    assert poisson_quantile(2.38, 0.9) == 4
    got = broadcast_queue_delay_s(_obs(STOP_M - 400.0, 12.0), VIEW, 0.01, 0.9)
    assert got == pytest.approx(14.0)
    assert broadcast_queue_delay_s(_obs(STOP_M - 400.0, 12.0), VIEW, 0.0, 0.9) == pytest.approx(6.0)


def test_a_moving_lead_joins_the_queue_and_hides_the_stretch_behind_it():
    """Ego 300 m before the line, queue 12 m, a lead 50 m ahead at 8 m/s: 2 + 1 ahead, and from
    its front (50 + 7 m) to the tail (288 m) 231 m hidden: at 0.01 veh/m Poisson(2.31), 0.9
    quantile 4: 7 ahead, 8 + 4 * 2 = 16 s."""
    lead = RadarTrack(gap_m=50.0, rel_speed_mps=-2.0)
    got = broadcast_queue_delay_s(_obs(STOP_M - 300.0, 12.0, radar=lead), VIEW, 0.01, 0.9)
    assert got == pytest.approx(16.0)


def test_no_estimate_in_green_without_a_broadcast_or_on_an_invalid_track():
    assert broadcast_queue_delay_s(_obs(STOP_M - 300.0, 12.0, phase=Phase.GREEN), VIEW, 0.01, 0.9) is None
    assert broadcast_queue_delay_s(_obs(STOP_M - 300.0, None), VIEW, 0.01, 0.9) is None
    bad = RadarTrack(gap_m=math.nan, rel_speed_mps=0.0)
    assert broadcast_queue_delay_s(_obs(STOP_M - 300.0, 12.0, radar=bad), VIEW, 0.01, 0.9) is None


def test_a_queue_reaching_back_past_the_ego_counts_only_those_ahead_of_it():
    """The ego 30 m before the line inside a broadcast 60 m queue, its lead moving off (a radar
    track that is not standing): the queue ahead is capped at the ego's 30 m: 1 + round(25 / 7)
    = 5 standing, plus the lead: 6 ahead, 8 + 3 * 2 = 14 s."""
    lead = RadarTrack(gap_m=2.0, rel_speed_mps=1.0)
    got = broadcast_queue_delay_s(_obs(STOP_M - 30.0, 60.0, radar=lead, v=0.0), VIEW, 0.0, 0.9)
    assert got == pytest.approx(14.0)


# -- the boundary: J2735 and the SIL wire ------------------------------------------------------
def test_the_j2735_form_carries_the_queue_rounded_up_to_the_metre():
    clock = UtcClock(1_767_225_600.0)
    m = SpatMessage(signal_index=0, position_m=STOP_M, phase=Phase.RED, time_to_change_s=10.0,
                    timestamp_s=5.0, queue_length_m=12.2)
    doc = spat_to_j2735((m, dataclasses.replace(m, signal_index=1, position_m=900.0, queue_length_m=None)), 5.0, clock)
    states = [ist["states"][0] for ist in doc["intersections"]]
    assert states[0]["maneuverAssistList"] == [{"connectionID": 1, "queueLength": 13}]
    assert "maneuverAssistList" not in states[1]
    back = spat_from_j2735(doc, 5.0, clock, (STOP_M, 900.0))
    assert [b.queue_length_m for b in back] == [13.0, None]


def test_a_queue_length_outside_zone_length_names_the_field():
    clock = UtcClock(1_767_225_600.0)
    m = SpatMessage(signal_index=0, position_m=STOP_M, phase=Phase.RED, time_to_change_s=10.0,
                    timestamp_s=5.0, queue_length_m=3.0)
    doc = spat_to_j2735((m,), 5.0, clock)
    doc["intersections"][0]["states"][0]["maneuverAssistList"][0]["queueLength"] = 10001
    with pytest.raises(ConfigError, match=r"maneuverAssistList\[0\]\.queueLength"):
        spat_from_j2735(doc, 5.0, clock, (STOP_M,))


def test_the_sil_signal_timing_carries_the_queue_length():
    from ecoacc.sil.messages import SignalTiming

    m = SpatMessage(signal_index=0, position_m=STOP_M, phase=Phase.RED, time_to_change_s=10.0,
                    timestamp_s=5.0, queue_length_m=17.0)
    assert SignalTiming.from_observation(m).to_observation().queue_length_m == 17.0
    with pytest.raises(ConfigError, match="SignalTiming.queue_length_m"):
        SignalTiming(signal_index=0, position_m=STOP_M, phase="red", timestamp_s=0.0, queue_length_m=-1.0)


# -- the built-in environment ------------------------------------------------------------------
def _acc_only_trip(scenario):
    from ecoacc.envs.builtin import BuiltinCorridorEnv
    from ecoacc.sim.loop import LoopOptions, run_episode

    env = BuiltinCorridorEnv(scenario, traffic="none")
    try:
        res = run_episode(scenario, env, seed=0, options=LoopOptions(controller="acc-only", surrounding_period_s=None))
    finally:
        env.close()
    tr = res.trace
    state = dict(zip(np.round(tr.array("t_s"), 6), zip(tr.array("s_m"), tr.array("v_mps"), strict=True), strict=True))
    return [(state[round(t, 6)], msgs) for t, msgs in res.spat if round(t, 6) in state]


def test_the_builtin_environment_broadcasts_the_queue_the_ego_stands_in():
    """arcadia without traffic, ``v2i.queue_length`` on: ACC-only stops at a red; standing there
    the ego is the whole queue, so the broadcast length is the stop line to its rear (it stands
    within the first vehicle's 6 m), and 0 at every other line and while it drives. Off, nothing
    is broadcast."""
    from ecoacc.config.scenario import V2iConfig, load_scenario

    sc = load_scenario("arcadia")
    rows = _acc_only_trip(sc.replace(v2i=V2iConfig(queue_length=True)))
    standing = [((s, v), msgs) for (s, v), msgs in rows
                if v < 0.1 and msgs and msgs[0].phase == Phase.RED and msgs[0].position_m - s <= 6.0]
    assert len(standing) > 20, "the trip never stood at a red line"
    for (s, _), msgs in standing:
        assert msgs[0].queue_length_m == pytest.approx(msgs[0].position_m - s + sc.vehicle.length_m, abs=1e-9)
        assert all(m.queue_length_m == 0.0 for m in msgs[1:])
    moving = [msgs for (_, v), msgs in rows if v > 1.0 and msgs]
    assert moving and all(m.queue_length_m == 0.0 for msgs in moving for m in msgs)
    assert all(m.queue_length_m is None for _, msgs in _acc_only_trip(sc)[:100] for m in msgs)

