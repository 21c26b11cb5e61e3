"""The closed loop's own paths (``ecoacc.sim.loop``): when an episode ends, what the controllers
see, what a bad first observation does, what the summary records of the options.

Each test drives a short road (100-300 m) with recording stand-ins for the parts the loop calls:
a guard that counts its calls, an ACC that records the references it is handed, a progress
callback that records its calls; the assertions are the loop's contract, counted by hand.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ecoacc.config.scenario import RoadConfig, SignalConfig, load_scenario
from ecoacc.control.controller import AccController
from ecoacc.control.guard import ObservationGuard
from ecoacc.envs.builtin import BuiltinCorridorEnv, EnvOptions
from ecoacc.models.observation import Observation
from ecoacc.sim.loop import PROGRESS_PERIOD_S, EpisodeClock, LoopOptions, run_episode


@pytest.fixture(scope="module")
def road():
    """120 m, no signal, 15 m/s: acc-only from 10 m/s arrives within about 10 s."""
    return load_scenario("arcadia").replace(road=RoadConfig(length_m=120.0, speed_limit_mps=15.0), signals=())


def _env(sc, v0=10.0):
    return BuiltinCorridorEnv(sc, traffic="none", options=EnvOptions(initial_v_mps=v0))


def _o(t, *, done=False, s=0.0):
    return Observation(t_s=t, s_m=s, v_mps=10.0, a_mps2=0.0, radar=None, spat=(), done=done)


# ---- EpisodeClock -----------------------------------------------------------------------------

def test_the_episode_ends_at_the_time_limit_not_completed():
    c = EpisodeClock(100.0, 30.0, 500.0, None)
    assert not c.over(_o(129.8))
    assert c.over(_o(130.0))  # exactly t0 + max_time_s: over
    assert c.completed is False


def test_the_road_end_within_the_limit_is_completed_the_limit_itself_included():
    c = EpisodeClock(100.0, 30.0, 500.0, None)
    assert c.over(_o(130.0, done=True)) and c.completed is True
    late = EpisodeClock(100.0, 30.0, 500.0, None)
    assert late.over(_o(130.25, done=True)) and late.completed is False


def test_progress_is_reported_at_the_first_step_and_every_period_after():
    calls = []
    c = EpisodeClock(5.0, 100.0, 500.0, lambda s, n: calls.append((s, n)))
    t = 5.0
    for k in range(int(25.0 / 0.25) + 1):  # steps beginning at 5.0 .. 30.0 s
        t = 5.0 + 0.25 * k
        c.stepped(t, _o(t + 0.25, s=t))
    assert PROGRESS_PERIOD_S == 10.0
    assert calls == [(5.0, 500.0), (15.0, 500.0), (25.0, 500.0)]


# ---- what the controllers see -----------------------------------------------------------------

class CountingGuard(ObservationGuard):
    def __init__(self, scenario, *, fail=False):
        super().__init__(scenario)
        self.calls, self.fail = 0, fail

    def filter(self, obs):
        self.calls += 1
        if self.fail:
            raise RuntimeError("guard down")
        return dataclasses.replace(super().filter(obs), a_mps2=-99.0)  # a mark the ACC will see


class RecordingAcc(AccController):
    def __init__(self, scenario):
        super().__init__(scenario, realtime=False)
        self.seen: list[tuple[Observation, np.ndarray]] = []
        self.planned: list[bool] = []  # what the loop told of each reference

    def step(self, obs, v_ref_mps, *, planned=False):
        self.seen.append((obs, np.array(v_ref_mps, dtype=float)))
        self.planned.append(planned)
        return super().step(obs, v_ref_mps, planned=planned)


def test_every_observation_passes_the_guard_and_the_acc_acts_on_its_output(road):
    guard, acc = CountingGuard(road), RecordingAcc(road)
    res = run_episode(road, _env(road), seed=0, guard=guard, acc=acc, options=LoopOptions(controller="acc-only"))
    assert res.summary.completed
    steps = len(res.trace)
    assert guard.calls == steps + 1  # the first observation and one per step
    assert len(acc.seen) == steps and all(o.a_mps2 == -99.0 for o, _ in acc.seen)


def test_without_the_guard_the_acc_gets_the_raw_observation(road):
    guard, acc = CountingGuard(road), RecordingAcc(road)
    res = run_episode(road, _env(road), seed=0, guard=guard, acc=acc,
                      options=LoopOptions(controller="acc-only", guard=False))
    assert res.summary.completed and guard.calls == 0
    assert all(o.a_mps2 != -99.0 and isinstance(o, Observation) for o, _ in acc.seen)


def test_a_guard_that_fails_never_stops_the_loop(road):
    guard, acc = CountingGuard(road, fail=True), RecordingAcc(road)
    res = run_episode(road, _env(road), seed=0, guard=guard, acc=acc, options=LoopOptions(controller="acc-only"))
    assert res.summary.completed and guard.calls == len(res.trace) + 1
    assert all(isinstance(o, Observation) for o, _ in acc.seen)  # the raw observation went on


class BadStartEnv(BuiltinCorridorEnv):
    """The first ``bad_steps`` observations report a NaN speed (no valid value before it, so
    the guard has nothing to hold)."""

    bad_steps = 3

    def reset(self, seed):
        self._n = 0
        return self._spoil(super().reset(seed))

    def step(self, torque_nm):
        obs, info = super().step(torque_nm)
        self._n += 1
        return self._spoil(obs), info

    def _spoil(self, obs):
        return dataclasses.replace(obs, v_mps=math.nan) if self._n < self.bad_steps else obs


@pytest.mark.parametrize("controller", ["acc-only", "eco-acc"])
def test_an_invalid_first_state_holds_still_then_the_planner_starts(road, controller):
    """While the ego state is invalid the ACC is handed a standstill reference (there is no
    earlier one) and the planner is not started; on the first valid state it starts, and the
    trip completes."""
    acc = RecordingAcc(road)
    env = BadStartEnv(road, traffic="none", options=EnvOptions(initial_v_mps=10.0))
    res = run_episode(road, env, seed=0, acc=acc, options=LoopOptions(controller=controller))
    assert res.summary.completed
    for o, ref in acc.seen[:3]:
        assert math.isnan(o.v_mps)
        assert ref.shape == (road.acc.horizon_steps + 1,) and np.all(ref == 0.0)
    assert not math.isnan(acc.seen[3][0].v_mps) and np.any(acc.seen[3][1] > 0.0)
    if controller == "eco-acc":
        assert res.initial_plan is not None and res.initial_plan.feasible


# ---- what the summary records -----------------------------------------------------------------

def test_the_options_in_effect_reach_the_planner_and_the_summary():
    sc = load_scenario("arcadia").replace(
        road=RoadConfig(length_m=300.0, speed_limit_mps=15.0),
        signals=(SignalConfig(position_m=200.0, cycle_s=60.0, red_s=30.0, yellow_s=3.0),))
    res = run_episode(sc, _env(sc), seed=4, traffic="mine",
                      options=LoopOptions(controller="eco-acc", lam=7.0, reliability=0.7))
    s = res.summary
    assert (s.controller, s.traffic, s.seed, s.lam, s.reliability) == ("eco-acc", "mine", 4, 7.0, 0.7)
    assert (res.initial_plan.lam, res.initial_plan.reliability) == (7.0, 0.7)
    assert s.deadline_misses is None  # not paced by the wall clock: no deadline to miss
    d = run_episode(sc, _env(sc), seed=4, options=LoopOptions(controller="eco-acc"))
    assert (d.summary.traffic, d.summary.lam, d.summary.reliability) == ("unknown", sc.eco.lam, sc.eco.reliability)
    assert (d.initial_plan.lam, d.initial_plan.reliability) == (sc.eco.lam, sc.eco.reliability)
    assert sc.eco.lam != 7.0 and sc.eco.reliability != 0.7


def test_progress_reaches_the_caller_with_the_road_length(road):
    calls = []
    res = run_episode(road, _env(road), seed=0, options=LoopOptions(controller="acc-only"),
                      progress=lambda s, n: calls.append((s, n)))
    assert calls and calls[0][1] == 120.0 and all(n == 120.0 for _, n in calls)
    assert len(calls) == 1 + int(res.summary.travel_time_s // PROGRESS_PERIOD_S)


@pytest.mark.parametrize(("controller", "planned"), [("acc-only", False), ("eco-acc", True), ("eco-offline", True)])
def test_the_acc_is_told_whether_its_reference_is_a_plan(road, controller, planned):
    """A feasible plan's reference is handed on as planned (the stop line's envelope may give
    way to it, ``AccController.step``), the cruise reference never."""
    acc = RecordingAcc(road)
    res = run_episode(road, _env(road), seed=0, acc=acc, options=LoopOptions(controller=controller))
    assert res.summary.completed and len(acc.planned) == len(res.trace)
    assert set(acc.planned) == {planned}


def test_an_infeasible_plan_hands_on_the_cruise_reference_not_as_planned(road, monkeypatch):
    """From the first step on, the eco task's plan is marked infeasible: ECO-ACC follows the
    cruise reference (the speed limit), and tells the ACC it is not a plan."""
    import dataclasses

    from ecoacc.sim.eco_task import EcoTask

    on_step = EcoTask.on_step

    def infeasible(self, obs):
        out = on_step(self, obs)
        self.result = dataclasses.replace(self.result, feasible=False)
        return out

    monkeypatch.setattr(EcoTask, "on_step", infeasible)
    acc = RecordingAcc(road)
    res = run_episode(road, _env(road), seed=0, acc=acc, options=LoopOptions(controller="eco-acc"))
    assert acc.planned and not any(acc.planned)
    assert all(np.all(v == road.road.speed_limit_mps) for _, v in acc.seen)
    assert res.summary.to_dict()["planner_infeasible_steps"] == len(res.trace)


class ResultRecordingAcc(RecordingAcc):
    def __init__(self, scenario):
        super().__init__(scenario)
        self.results = []

    def step(self, obs, v_ref_mps, *, planned=False):
        res = super().step(obs, v_ref_mps, planned=planned)
        self.results.append(res)
        return res


@pytest.mark.parametrize("controller", ["acc-only", "eco-acc"])
def test_the_trace_records_what_each_step_was_handed_and_did(controller):
    """Row k of the trace: the reference's next speed the ACC was handed, the SPaT message it
    acted on, its source and status, the planner's version; the MPC's solve times reach the
    summary."""
    sc = load_scenario("arcadia").replace(
        road=RoadConfig(length_m=300.0, speed_limit_mps=15.0),
        signals=(SignalConfig(position_m=200.0, cycle_s=60.0, red_s=30.0, yellow_s=3.0, offset_s=-40.0),))
    acc = ResultRecordingAcc(sc)
    res = run_episode(sc, _env(sc), seed=0, acc=acc, options=LoopOptions(controller=controller))
    cols = res.trace.columns
    assert len(acc.seen) == len(res.trace) == len(cols["v_ref_mps"])
    for k, ((o, ref), r) in enumerate(zip(acc.seen, acc.results, strict=True)):
        assert cols["v_ref_mps"][k] == ref[1]
        m = o.spat[0] if o.spat else None
        assert cols["next_signal_m"][k] == (m.position_m if m else None) or (m is None and math.isnan(
            cols["next_signal_m"][k]))
        assert cols["next_signal_state"][k] == (int(m.phase) if m else -1)
        assert (cols["source"][k], cols["mpc_status"][k]) == (r.source, r.status)
    assert any(o.spat for o, _ in acc.seen) and any(not o.spat for o, _ in acc.seen)
    if controller == "eco-acc":
        assert len(set(np.round(cols["v_ref_mps"], 9))) > 10  # a reference that changes along the trip
    versions = cols["planner_version"]
    assert versions[0] == (1 if controller == "eco-acc" else 0) and versions == sorted(versions)
    times_ms = [1000.0 * r.solve_time_s for r in acc.results if r.solve_time_s > 0]
    assert times_ms and res.summary.mpc_solve_ms.max == pytest.approx(max(times_ms), rel=1e-12)
    assert res.summary.mpc_solve_ms.median == pytest.approx(float(np.median(times_ms)), rel=1e-12)


class MidwayBadEnv(BadStartEnv):
    """Steps 5, 6 and 7 report a NaN speed (the guard is off: the loop sees them)."""

    def _spoil(self, obs):
        return dataclasses.replace(obs, v_mps=math.nan) if 5 <= self._n <= 7 else obs


def test_an_invalid_state_midway_keeps_the_last_reference(road):
    acc = RecordingAcc(road)
    env = MidwayBadEnv(road, traffic="none", options=EnvOptions(initial_v_mps=10.0))
    res = run_episode(road, env, seed=0, acc=acc, options=LoopOptions(controller="eco-acc", guard=False))
    assert res.summary.completed
    assert all(math.isnan(acc.seen[k][0].v_mps) for k in (5, 6, 7))
    for k in (5, 6, 7):
        assert np.array_equal(acc.seen[k][1], acc.seen[4][1])
    assert not np.array_equal(acc.seen[8][1], acc.seen[4][1])  # re-planned once valid again


def test_the_deterministic_loop_never_enforces_a_wall_clock_deadline(road, monkeypatch):
    """The ACC and the eco-driving task are built without a deadline unless realtime: a slow
    host must not change an outcome."""
    import ecoacc.sim.loop as loop

    built = {}

    class Acc(AccController):
        def __init__(self, scenario, **kw):
            built["acc_realtime"] = kw.get("realtime", "default")
            super().__init__(scenario, **kw)

    real_make = loop.make_controller

    def make(name, scenario, settings):
        built["task_realtime"] = settings.realtime
        return real_make(name, scenario, settings)

    monkeypatch.setattr(loop, "AccController", Acc)
    monkeypatch.setattr(loop, "make_controller", make)
    run_episode(road, _env(road), seed=0, options=LoopOptions(controller="acc-only"))
    assert built == {"acc_realtime": False, "task_realtime": False}
    run_episode(road, _env(road), seed=0, options=LoopOptions(controller="acc-only", realtime=True, time_scale=50.0))
    assert built == {"acc_realtime": True, "task_realtime": True}


class SlowAcc(AccController):
    """Takes 10 ms of wall clock per step (the realtime period at time_scale 50 is 4 ms)."""

    def step(self, obs, v_ref_mps, *, planned=False):
        import time

        time.sleep(0.010)
        return super().step(obs, v_ref_mps, planned=planned)


def test_realtime_counts_every_missed_step(road):
    res = run_episode(road, _env(road), seed=0, acc=SlowAcc(road, realtime=False),
                      options=LoopOptions(controller="acc-only", realtime=True, time_scale=50.0))
    assert res.summary.completed and res.summary.deadline_misses == len(res.trace)


# ---- options and results ----------------------------------------------------------------------

@pytest.mark.parametrize(("kwargs", "message"), [
    ({"controller": "cruise"}, "controller: got 'cruise'; allowed: one of eco-acc, acc-only, eco-offline"),
    ({"lam": -0.5}, "lambda: got -0.5; allowed: a number in [0, 1000]"),
    ({"lam": 1000.5}, "lambda: got 1000.5; allowed: a number in [0, 1000]"),
    ({"reliability": 1.5}, "reliability: got 1.5; allowed: a number in [0, 1]"),
    ({"reliability": -0.25}, "reliability: got -0.25; allowed: a number in [0, 1]"),
    ({"time_scale": 0.0}, "time_scale: got 0.0; allowed: a number > 0"),
    ({"time_scale": math.inf}, "time_scale: got inf; allowed: a number > 0"),
])
def test_a_bad_loop_option_names_the_field_the_value_and_what_is_allowed(kwargs, message):
    from ecoacc.choices import CONTROLLERS
    from ecoacc.errors import ConfigError

    with pytest.raises(ConfigError) as err:
        LoopOptions(**kwargs)
    expected = message.replace("eco-acc, acc-only, eco-offline", ", ".join(CONTROLLERS))
    assert str(err.value) == expected


@pytest.mark.parametrize("kwargs", [{"lam": 0.0}, {"lam": 1000.0}, {"reliability": 0.0}, {"reliability": 1.0}])
def test_the_loop_option_bounds_are_allowed(kwargs):
    LoopOptions(**kwargs)


class ReportingEnv(BuiltinCorridorEnv):
    """Reports one contact of its own (as a simulator such as SUMO does)."""

    def collision_reports(self):
        return [{"t_s": 1.0, "other": "veh7"}]


def test_the_result_carries_the_true_red_windows_the_truth_and_the_simulators_reports(road):
    import time

    sc = road.replace(signals=(SignalConfig(position_m=60.0, cycle_s=30.0, red_s=10.0, yellow_s=3.0),))
    env = ReportingEnv(sc, traffic="none", options=EnvOptions(initial_v_mps=10.0))
    w0 = time.perf_counter()
    res = run_episode(sc, env, seed=0, options=LoopOptions(controller="acc-only"))
    elapsed = time.perf_counter() - w0
    t_end = res.truth.t_s[-1]
    assert res.truth is not None and len(res.truth.t_s) == len(res.trace) + 1
    expected = env.red_windows(0, 0.0, t_end + 1.0)
    assert len(res.red_windows) == 1 and np.array_equal(res.red_windows[0], expected)
    assert res.summary.collisions == 1  # the simulator's report, counted by the evaluator
    assert 0.0 < res.summary.wall_time_s <= elapsed


def test_a_realtime_loop_fast_enough_misses_no_deadline(road):
    """At time_scale 1 a step has 200 ms of wall clock; the built-in corridor and the ACC take a
    few ms: 5 steps, no miss."""
    res = run_episode(road, _env(road), seed=0,
                      options=LoopOptions(controller="acc-only", realtime=True, time_scale=1.0, max_time_s=1.0))
    assert len(res.trace) == 5 and res.summary.deadline_misses == 0
    assert res.summary.wall_time_s >= 5 * 0.2 - 0.01  # paced: each step waits for its 200 ms


def test_the_red_windows_reach_one_second_past_the_end():
    """The episode ends at 5 s (the time limit, the road far from done): a red that starts at
    5.5 s is in the result, one that starts at 6.5 s is not (cycle 60 s: green 37, yellow 3, red 20)."""
    sc = load_scenario("arcadia").replace(
        road=RoadConfig(length_m=2000.0, speed_limit_mps=15.0),
        signals=(SignalConfig(position_m=1000.0, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=-34.5),
                 SignalConfig(position_m=1100.0, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=-33.5)))
    res = run_episode(sc, _env(sc), seed=0, options=LoopOptions(controller="acc-only", max_time_s=5.0))
    assert res.truth.t_s[-1] == pytest.approx(5.0, abs=1e-9)
    first, second = res.red_windows
    np.testing.assert_allclose(first, [[5.5, 25.5]], atol=1e-9)
    assert second.shape == (0, 2)
