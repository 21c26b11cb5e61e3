"""Actuated and coordinated-actuated signals in the built-in environment: the SPaT the ego
receives brackets the true change (read from the environment's own red windows), the timing
is the seed's and the same whichever controller drives, and both controllers cross every stop
line off red without a collision (the ground-truth evaluator's counts)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from ecoacc.config.scenario import RoadConfig, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.errors import ConfigError
from ecoacc.models.signals import Phase
from ecoacc.sim.loop import LoopOptions, run_episode


@functools.cache
def _corridor(control: str, length_m: float | None = None):
    sc = load_scenario("arcadia")
    sc = sc.with_signal_control(control)
    if length_m is not None:  # the first signals of arcadia only
        sc = sc.replace(road=RoadConfig(length_m=length_m, speed_limit_mps=sc.road.speed_limit_mps),
                        signals=tuple(s for s in sc.signals if s.position_m < length_m - 50.0))
    return sc


@pytest.mark.parametrize("control", ["actuated", "coordinated"])
def test_spat_brackets_the_true_end_of_every_red_and_green(control):
    """The ego holds at the start for 400 s (full brake): every message about a signal ahead has
    min <= the true change <= max (when broadcast), the true change from the environment's red
    windows; the bracket is wider than a step somewhere (the timing is really uncertain)."""
    env = BuiltinCorridorEnv(_corridor(control), traffic="none")
    obs = env.reset(5)
    sent = []
    for _ in range(int(400.0 / env.dt_s)):
        sent.extend((obs.t_s, m) for m in obs.spat)
        obs, _ = env.step(env.scenario.vehicle.wheel_torque_min_nm)
    reds = [env.red_windows(i, 0.0, 2000.0) for i in range(len(env.scenario.signals))]
    checked = wide = 0
    for t, m in sent:
        w = reds[m.signal_index]
        if m.phase == Phase.RED:
            (k,) = np.flatnonzero((w[:, 0] <= t + 1e-9) & (w[:, 1] > t))
            change = w[k, 1]
        elif m.phase == Phase.YELLOW:
            change = w[np.flatnonzero(w[:, 0] > t)[0], 0]
        else:
            nxt = np.flatnonzero(w[:, 0] > t)
            if not nxt.size:
                continue
            change = w[nxt[0], 0] - env.scenario.signals[m.signal_index].yellow_s
        assert t + m.min_time_to_change_s <= change + 1e-6, (t, m, change)
        assert m.time_to_change_s == m.min_time_to_change_s
        if m.max_time_to_change_s is not None:
            assert change <= t + m.max_time_to_change_s + 1e-6, (t, m, change)
            wide += m.max_time_to_change_s > m.min_time_to_change_s + env.dt_s
        checked += 1
    assert checked > 10_000 and wide > 500


def test_the_signal_timing_is_the_seeds_whoever_drives():
    """Two episodes of one seed, one standing still and one driving: the same red windows."""
    sc = _corridor("actuated")
    a = BuiltinCorridorEnv(sc, traffic="none")
    a.reset(11)
    b = BuiltinCorridorEnv(sc, traffic="none")
    obs = b.reset(11)
    for _ in range(200):
        obs, _ = b.step(800.0 if obs.v_mps < 10.0 else 0.0)
    for i in range(len(sc.signals)):
        np.testing.assert_array_equal(a.red_windows(i, 0.0, 1500.0), b.red_windows(i, 0.0, 1500.0))
    c = BuiltinCorridorEnv(sc, traffic="none")
    c.reset(12)
    assert not all(np.array_equal(a.red_windows(i, 0.0, 1500.0), c.red_windows(i, 0.0, 1500.0))
                   for i in range(len(sc.signals)))


@pytest.mark.parametrize("controller", ["eco-acc", "acc-only"])
@pytest.mark.parametrize("control", ["actuated", "coordinated"])
def test_both_controllers_cross_off_red_without_a_collision(control, controller):
    """1.2 km of arcadia (3 signals), built-in traffic, seed 3: the trip ends, no red crossed
    and no collision by the evaluator's ground truth, no live counter disagreeing with it."""
    sc = _corridor(control, 1200.0)
    env = BuiltinCorridorEnv(sc, traffic="builtin")
    try:
        res = run_episode(sc, env, seed=3, options=LoopOptions(controller=controller), traffic="builtin")
    finally:
        env.close()
    s = res.summary
    assert s.completed
    assert s.red_light_violations == 0 and s.collisions == 0 and not s.counter_mismatches
    assert s.distance_m == pytest.approx(sc.road.length_m, abs=20.0)


def test_sumo_refuses_a_coordinated_corridor_by_name():
    pytest.importorskip("libsumo")
    from ecoacc.envs.sumo.env import SumoCorridorEnv  # noqa: PLC0415

    with pytest.raises(ConfigError) as e:
        SumoCorridorEnv(_corridor("coordinated"))
    assert e.value.field == "signals[].control" and "built-in environment" in str(e.value)


@pytest.mark.parametrize("control", ["actuated", "coordinated"])
def test_compare_reports_no_clairvoyant_bound_for_actuated_signals(control):
    """The bound knows the sheets' programs, not an actuated controller's timing: without
    traffic, compare gives no gap to it and says why."""
    from ecoacc.experiments.runs import add_bound_gaps

    rows = [{"controller": "acc-only", "gap_to_bound_pct": 1.0, "bound_energy_kwh": 1.0}]
    note = add_bound_gaps(_corridor(control), [], rows)
    assert rows[0]["gap_to_bound_pct"] is None and rows[0]["bound_energy_kwh"] is None
    assert note["note"] == "no clairvoyant bound: the corridor has actuated signals (timing not known in advance)"
