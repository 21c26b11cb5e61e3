"""A plan that takes a yellow is driven through it: the ACC's yellow rule agrees with the
planner's window (eco.yellow_margin_s), so the car neither brakes for it nor crosses on red.

The line at 300 m turns yellow at 22.5 s and red at 26.5 s; from rest at 2 m/s^2 up to 15 m/s
it is reached at about 23.8 s at the earliest. The crossing time and phase are computed here
from the trace and the program by hand, not from the project's counters.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ecoacc.config.scenario import Pmf, RoadConfig, SignalConfig, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.sim.loop import LoopOptions, run_episode

SIGNAL = SignalConfig(position_m=300.0, cycle_s=60.0, red_s=33.5, yellow_s=4.0, offset_s=0.0,
                      queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))
YELLOW_ONSET_S, RED_ONSET_S = 22.5, 26.5


def _scenario(margin_s: float):
    base = load_scenario("arcadia")
    return base.replace(road=RoadConfig(length_m=600.0, speed_limit_mps=15.0), signals=(SIGNAL,),
                        eco=dataclasses.replace(base.eco, yellow_margin_s=margin_s, max_travel_time_s=150.0))


def _crossing(res):
    t, s, v = res.trace.array("t_s"), res.trace.array("s_m"), res.trace.array("v_mps")
    k = int(np.argmax(s >= SIGNAL.position_m))
    tc = t[k - 1] + (t[k] - t[k - 1]) * (SIGNAL.position_m - s[k - 1]) / (s[k] - s[k - 1])
    return tc, t, v, res.trace.array("a_mps2")


@pytest.mark.parametrize("controller", ["eco-acc", "acc-only"])
def test_the_car_goes_through_the_yellow_its_plan_takes(controller):
    sc = _scenario(1.0)
    res = run_episode(sc, BuiltinCorridorEnv(sc, traffic="none"), seed=0,
                      options=LoopOptions(controller=controller, max_time_s=120.0))
    tc, t, v, a = _crossing(res)
    assert YELLOW_ONSET_S <= tc <= RED_ONSET_S - 0.5 * sc.eco.yellow_margin_s  # on yellow, with margin
    near = (t >= tc - 6.0) & (t <= tc)
    assert a[near].min() >= -0.3  # [m/s^2] no braking for it in the last 6 s
    assert v[near][-1] >= 14.0
    assert res.summary.red_light_violations == 0
    assert res.summary.travel_time_s < 60.0  # not a cycle later


def test_without_usable_yellow_the_eco_plan_waits_for_the_next_green():
    sc = _scenario(SIGNAL.yellow_s)
    res = run_episode(sc, BuiltinCorridorEnv(sc, traffic="none"), seed=0,
                      options=LoopOptions(controller="eco-acc", max_time_s=150.0))
    tc, *_ = _crossing(res)
    assert tc >= 60.0  # the next green
    assert res.summary.red_light_violations == 0
