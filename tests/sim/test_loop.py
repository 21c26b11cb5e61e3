"""The closed loop itself: SPaT tracking, re-solve reuse, realtime mode, option errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ecoacc.config.scenario import Pmf, RoadConfig, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.errors import ConfigError
from ecoacc.models.observation import Observation, SpatMessage
from ecoacc.models.signals import Phase, SignalTimeline
from ecoacc.sim.eco_task import SpatTracker
from ecoacc.sim.loop import LoopOptions, run_episode


@pytest.fixture(scope="module")
def arcadia():
    return load_scenario("arcadia")


def short_corridor(arcadia, *, adaptive: bool = False):
    sig = dataclasses.replace(arcadia.signals[1], position_m=200.0, offset_s=10.0, adaptive=adaptive,
                              red_extension_s=Pmf(values=(0.0, 4.0, 8.0), probs=(0.4, 0.4, 0.2)))
    road = RoadConfig(length_m=400.0, speed_limit_mps=15.0)
    return arcadia.replace(road=road, signals=(sig,)).with_eco(max_travel_time_s=120.0)


def _msg(phase, ttc_s, t_s, **kw):
    """A SPaT message of the short corridor's one signal (stop line at 200 m)."""
    return SpatMessage(signal_index=0, position_m=200.0, phase=phase, time_to_change_s=ttc_s, timestamp_s=t_s, **kw)


def _obs(t, msgs):
    return Observation(t_s=t, s_m=0.0, v_mps=0.0, a_mps2=0.0, radar=None, spat=tuple(msgs), done=False)


def test_spat_tracker_ignores_programmed_onsets_and_records_extensions(arcadia):
    sc = short_corridor(arcadia, adaptive=True)
    tracker = SpatTracker(sc)
    tl = SignalTimeline(sc.signals[0])
    n = 1
    onset = tl.green_onset_s(n)
    t = onset - 5.0
    as_programmed = _msg(Phase.RED, 5.0, t)
    assert tracker.update(_obs(t, [as_programmed])) is False
    assert tracker.forecasts()[0].known_onsets_s == ()
    late = _msg(Phase.RED, 9.0, t)
    assert tracker.update(_obs(t, [late])) is True
    assert tracker.forecasts()[0].known_onsets_s == ((n, onset + 4.0),)
    # the same news again is not news
    again = dataclasses.replace(late, time_to_change_s=8.8, timestamp_s=t + 0.2)
    assert tracker.update(_obs(t + 0.2, [again])) is False


def _stretch_corridor(arcadia, ext: Pmf):
    sc = short_corridor(arcadia, adaptive=True)
    sig = dataclasses.replace(sc.signals[0], red_extension_s=ext, red_extension_model="stretch")
    return sc.replace(signals=(sig,))


def _feed(tracker, tl, t0, t1, dt=0.2):
    for t in np.arange(t0, t1, dt):
        msg = _msg(tl.phase_at(t), tl.time_to_change_s(t), float(t))
        tracker.update(_obs(float(t), [msg]))


def test_spat_tracker_follows_a_signal_that_drifts_off_its_grid(arcadia):
    """An uncoordinated actuated signal: every red is extended by 10 s, so after 5 cycles the
    schedule is 50 s (more than half a cycle) off the program. The tracker keys the onsets it
    sees in order, and every crossing window it forecasts (observed cycle and the next two)
    lies inside a true green, which the fixed-cycle forecast of the same messages does not."""
    ext = Pmf(values=(10.0,), probs=(1.0,))
    sc = _stretch_corridor(arcadia, ext)
    cfg = sc.signals[0]
    tl = SignalTimeline(cfg, {n: 10.0 for n in range(-2, 40)})
    tracker = SpatTracker(sc)
    eta = sc.eco.reliability
    for n in range(1, 9):  # observe the signal up to just after the green onset of cycle n
        _feed(tracker, tl, tl.green_onset_s(n) - cfg.red_s, tl.green_onset_s(n) + 1.0)
        fc = tracker.forecasts()[0]
        known = dict(fc.known_onsets_s)
        assert known[max(known)] == pytest.approx(tl.green_onset_s(n), abs=1e-9)
        w = fc.crossing_windows(tl.green_onset_s(n), tl.green_onset_s(n + 2) + cfg.green_s, eta)
        greens = tl.green_windows(tl.green_onset_s(n) - 1.0, tl.green_onset_s(n + 3))
        assert len(w) == 3
        for a, b in w:
            assert any(g0 - 1e-9 <= a < b <= g1 + 1e-9 for g0, g1 in greens), (n, a, b, greens)
    drift = tl.green_onset_s(8) - SignalTimeline(cfg).green_onset_s(8)
    assert drift > 0.5 * cfg.cycle_s
    # the same messages under the paper's fixed-cycle model: a forecast window now lies in a red
    fixed = SpatTracker(sc.replace(signals=(dataclasses.replace(cfg, red_extension_model="fixed-cycle"),)))
    _feed(fixed, tl, tl.green_onset_s(8) - 3 * cfg.cycle_s, tl.green_onset_s(8) + 1.0)
    w = fixed.forecasts()[0].crossing_windows(tl.green_onset_s(8), tl.green_onset_s(10), eta)
    greens = tl.green_windows(tl.green_onset_s(8) - 1.0, tl.green_onset_s(11))
    assert not all(any(g0 <= a < b <= g1 for g0, g1 in greens) for a, b in w)


def test_spat_tracker_anchors_a_stretch_signal_first_heard_on_green(arcadia):
    sc = _stretch_corridor(arcadia, Pmf(values=(0.0, 10.0), probs=(0.5, 0.5)))
    cfg = sc.signals[0]
    tracker = SpatTracker(sc)
    onset = 733.3  # off the grid
    t = onset + 7.0
    msg = _msg(Phase.GREEN, cfg.green_s - 7.0, t)
    assert tracker.update(_obs(t, [msg])) is True
    (_, got), = tracker.forecasts()[0].known_onsets_s
    assert got == pytest.approx(onset, abs=1e-9)
    # later green and yellow messages of the same cycle that agree are not news
    t = onset + cfg.green_s + cfg.yellow_s - 1.0
    y = _msg(Phase.YELLOW, 1.0, t)
    assert tracker.update(_obs(t, [y])) is False
    g = dataclasses.replace(msg, time_to_change_s=cfg.green_s - 9.0, timestamp_s=onset + 9.0)
    assert tracker.update(_obs(g.timestamp_s, [g])) is False
    assert len(tracker.forecasts()[0].known_onsets_s) == 1


def test_spat_tracker_corrects_a_wrong_red_onset_of_a_stretch_signal_from_its_green(arcadia):
    """A red message whose onset is wrong (its end was lost while the red was still being
    extended, or a timing error) is corrected by the next green message: end - G is exact."""
    sc = _stretch_corridor(arcadia, Pmf(values=(0.0, 10.0), probs=(0.5, 0.5)))
    cfg = sc.signals[0]
    tracker = SpatTracker(sc)
    true_onset, t = 500.0, 480.0
    wrong = _msg(Phase.RED, 30.0, t)
    assert tracker.update(_obs(t, [wrong]))
    t = true_onset + 5.0
    green = _msg(Phase.GREEN, cfg.green_s - 5.0, t)
    assert tracker.update(_obs(t, [green])) is True
    (_, got), = tracker.forecasts()[0].known_onsets_s
    assert got == pytest.approx(true_onset, abs=1e-9)
    w = tracker.forecasts()[0].crossing_windows(t, t + 1.0, sc.eco.reliability)
    assert w[0, 1] == pytest.approx(true_onset + cfg.green_s, abs=1e-9)  # not the wrong onset + G


@pytest.mark.parametrize("adaptive, model", [(True, "stretch"), (True, "fixed-cycle"), (False, "fixed-cycle")])
def test_spat_tracker_learns_nothing_from_a_guards_synthetic_red(arcadia, adaptive, model):
    sc = short_corridor(arcadia, adaptive=adaptive)
    sc = sc.replace(signals=(dataclasses.replace(sc.signals[0], red_extension_model=model),))
    tracker = SpatTracker(sc)
    for k in range(20):
        t = 33.3 + 0.2 * k
        assert tracker.update(_obs(t, [_msg(Phase.RED, 9.0, t, synthetic=True)])) is False
    assert tracker.forecasts()[0].known_onsets_s == ()


def test_resolves_reuse_the_value_function(arcadia):
    env = BuiltinCorridorEnv(arcadia, traffic="none")
    res = run_episode(arcadia, env, seed=0, options=LoopOptions(controller="eco-acc"), traffic="none")
    s = res.summary.to_dict()
    assert s["completed"] and s["planner_solves"] > 10
    # fixed-time signals: periodic re-solves find no window changed; all of them together
    # recompute fewer stages than one full solve (only where the time range grew)
    n_stages = len(res.initial_plan.trajectory.s_m) - 1
    assert s["planner_recomputed_stages"] < n_stages


def test_adaptive_signal_triggers_a_resolve_and_is_obeyed(arcadia):
    sc = short_corridor(arcadia, adaptive=True)
    for seed in range(3):
        env = BuiltinCorridorEnv(sc, traffic="none")
        res = run_episode(sc, env, seed=seed, options=LoopOptions(controller="eco-acc"), traffic="none")
        assert res.summary.completed
        assert res.summary.red_light_violations == 0


def test_realtime_mode_runs_the_planner_concurrently(arcadia):
    sc = short_corridor(arcadia)
    env = BuiltinCorridorEnv(sc, traffic="none")
    opts = LoopOptions(controller="eco-acc", realtime=True, time_scale=20.0)
    res = run_episode(sc, env, seed=0, options=opts, traffic="none")
    s = res.summary.to_dict()
    assert s["completed"] and s["red_light_violations"] == 0
    assert s["realtime"] is True and isinstance(s["deadline_misses"], int)
    assert s["planner_solves"] >= 2
    # paced to the wall clock: at 20x, a trip of T simulated seconds takes at least T / 20
    assert s["wall_time_s"] >= 0.9 * s["travel_time_s"] / 20.0


def test_deterministic_loop_ignores_wall_clock(arcadia):
    sc = short_corridor(arcadia)
    runs = []
    for _ in range(2):
        env = BuiltinCorridorEnv(sc, traffic="builtin")
        runs.append(run_episode(sc, env, seed=4, options=LoopOptions(controller="eco-acc"), traffic="builtin"))
    for col in ("s_m", "v_mps", "wheel_torque_nm", "v_ref_mps"):
        np.testing.assert_array_equal(runs[0].trace.array(col), runs[1].trace.array(col))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"controller": "cruise"}, "controller"), ({"lam": -1.0}, "lambda"), ({"reliability": 2.0}, "reliability"),
     ({"time_scale": 0.0}, "time_scale")],
)
def test_bad_loop_options(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        LoopOptions(**kwargs)
