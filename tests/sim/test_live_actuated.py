"""The eco task on actuated signals heard live: what the SPaT tracker keeps and when it calls
for a re-plan, the planner's time budget following the broadcast both ways, and a closed loop
on the built-in actuated controller that stays legal and plans on what is broadcast.
"""

from __future__ import annotations

import dataclasses

import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.models.actuated import LiveTiming, learn_actuated_history
from ecoacc.models.observation import Observation, SpatMessage
from ecoacc.models.signals import Phase, SignalForecast
from ecoacc.planning.dp import BUDGET_TOL_S, EcoPlanner, PlannerState
from ecoacc.sim.eco_task import LIVE_REPLAN_TOL_S, EcoTask, EcoTaskSettings, SpatTracker
from ecoacc.sim.loop import LoopOptions, run_episode


def _actuated(sc, control="actuated"):
    return dataclasses.replace(sc, signals=tuple(dataclasses.replace(s, control=control) for s in sc.signals))


@pytest.fixture(scope="module")
def corridor():
    sc = load_scenario("arcadia")
    sc = dataclasses.replace(sc, signals=sc.signals[:2], road=dataclasses.replace(sc.road, length_m=600.0))
    return _actuated(sc)


def _obs(t, phase, lo, hi=None, idx=0, pos=42.0):
    msg = SpatMessage(signal_index=idx, position_m=pos, phase=phase, time_to_change_s=lo, timestamp_s=t,
                      min_time_to_change_s=lo, max_time_to_change_s=hi)
    return Observation(t_s=t, s_m=0.0, v_mps=0.0, a_mps2=0.0, radar=None, spat=(msg,), done=False)


def test_the_tracker_calls_for_a_replan_on_news_only(corridor):
    hist = tuple(learn_actuated_history(sg) for sg in corridor.signals)
    tr = SpatTracker(corridor, hist)
    assert tr.update(_obs(0.0, Phase.RED, 5.0, 30.0))  # first broadcast
    fc = tr.forecasts()[0]
    assert fc.live == LiveTiming(0.0, Phase.RED, 5.0, 30.0) and fc.history is hist[0]
    small = 0.5 * LIVE_REPLAN_TOL_S
    assert not tr.update(_obs(1.0, Phase.RED, 4.0 + small, 29.0))  # min moved by less than the tolerance
    assert tr.update(_obs(2.0, Phase.RED, 3.0 + 2.0 * LIVE_REPLAN_TOL_S, 28.0))  # an actuation moved it
    tr.forecasts()
    assert tr.update(_obs(9.0, Phase.GREEN, 3.0))  # the phase changed (and no max: a resting green)
    assert tr.forecasts()[0].live.phase == Phase.GREEN
    assert not tr.update(_obs(15.0, Phase.GREEN, 3.0))  # resting: min only follows the clock
    assert tr.forecasts()[0].live.t_s == 15.0  # but a solve plans on the latest broadcast
    assert tr.update(_obs(16.0, Phase.GREEN, 3.0, 20.0))  # a side call: the max appears


def test_without_a_history_an_actuated_signal_is_planned_on_its_sheet(corridor):
    tr = SpatTracker(corridor)
    tr.update(_obs(0.0, Phase.RED, 5.0, 30.0))
    assert all(fc.live is None for fc in tr.forecasts())
    assert BuiltinCorridorEnv(load_scenario("arcadia"), traffic="none").signal_histories() is None


def test_the_time_budget_follows_a_live_broadcast_both_ways(corridor):
    """A kept deadline (the fixed-time rule) stays at the pessimistic forecast; with a live
    signal it comes back when the broadcast becomes optimistic again."""
    sig = corridor.signals[0]
    hist = learn_actuated_history(sig)
    # the first signal: red for 15 s, then (a later broadcast) green for long
    later = LiveTiming(0.0, Phase.RED, 15.0, 15.0)
    free = LiveTiming(0.0, Phase.GREEN, 200.0, 200.0)
    state = PlannerState(0.0, 10.0, 0.0)
    other = SignalForecast(corridor.signals[1])

    def plan(live, hist_):
        return planner.solve(state, [SignalForecast(sig, live=live, history=hist_), other])

    planner = EcoPlanner(corridor)
    slow = plan(later, hist)
    fast = plan(free, hist)
    assert slow.feasible and fast.feasible
    assert fast.fastest_travel_time_s < slow.fastest_travel_time_s - 10.0
    assert fast.deadline_s == pytest.approx(max(fast.fastest_travel_time_s * (1 + corridor.eco.max_delay_pct / 100),
                                                fast.fastest_travel_time_s + BUDGET_TOL_S), abs=1e-6)


@pytest.mark.parametrize("control, seed", [("actuated", 3), ("coordinated", 1)])
def test_a_closed_loop_on_actuated_signals_plans_on_the_broadcast(control, seed):
    """On 1.2 km of arcadia with its signals actuated: completed, no red crossed, and the first
    signal crossed inside the window of the broadcast the first plan was made on."""
    sc = load_scenario("arcadia")
    sc = _actuated(dataclasses.replace(sc, signals=sc.signals[:4], road=dataclasses.replace(sc.road, length_m=1300.0)),
                   control)
    env = BuiltinCorridorEnv(sc, traffic="none")
    res = run_episode(sc, env, seed=seed, options=LoopOptions(controller="eco-acc"), traffic="none")
    s = res.summary
    assert s.completed and s.red_light_violations == 0 and s.collisions == 0
    # the first plan is made on the broadcast at the start: it crosses the first stop line in
    # the live window, not in the timing sheet's
    env2 = BuiltinCorridorEnv(sc, traffic="none")
    obs = env2.reset(seed)
    task = EcoTask(sc, EcoTaskSettings(signal_histories=env2.signal_histories()))
    first = task.initial(PlannerState(obs.s_m, obs.v_mps, obs.t_s), obs)
    live = task.tracker.forecasts()[0]
    assert live.live is not None and first.feasible
    w = live.crossing_windows(-10.0, 300.0, sc.eco.reliability, sc.eco.yellow_margin_s)
    t_cross = first.crossings[0].time_s
    assert any(a - 1e-6 <= t_cross <= b + 1e-6 for a, b in w)
