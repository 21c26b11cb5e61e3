"""Queues the ego can see, in the closed loop: with an empty lane in radar range the planner may
cross a stop line in the first seconds of a green that the learned queue delay keeps shut.

One signal 400 m down an 800 m road, red when the car could first reach it; its learned queue
delay is 10 s (every cycle), so the chance constraint opens each green 10 s after its onset.
There is no traffic: the lane is empty, which a 500 m radar shows from the start, so the first
plan and the time budget's fastest pass already know it. Seeing it, the car crosses inside the
10 s that were shut (``eco.see_queues`` "shorter" or "all"); with ``"off"``, never. Both runs obey the light. (With a
150 m radar the lane is seen only after the time budget has set the deadline on the shut
window; a fixed-time corridor keeps that deadline, and the later crossing costs no more energy,
so the plan need not move.)
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ecoacc.config.scenario import Pmf, SignalConfig, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv, EnvOptions
from ecoacc.models.signals import SignalTimeline
from ecoacc.sim.loop import LoopOptions, run_episode

QUEUE_S = 10.0


def _scenario(mode: str):
    sc = load_scenario("arcadia")
    sig = SignalConfig(position_m=400.0, cycle_s=60.0, red_s=30.0, yellow_s=4.0, offset_s=-34.0,
                       queue_delay_s=Pmf(values=(QUEUE_S,), probs=(1.0,)))  # red [0, 26), green from 26
    return dataclasses.replace(sc, road=dataclasses.replace(sc.road, length_m=800.0), signals=(sig,),
                               eco=dataclasses.replace(sc.eco, see_queues=mode))


def _crossing(mode: str):
    sc = _scenario(mode)
    env = BuiltinCorridorEnv(sc, traffic="none", options=EnvOptions(radar_range_m=500.0))
    try:
        res = run_episode(sc, env, seed=0, options=LoopOptions(controller="eco-acc", surrounding_period_s=None))
    finally:
        env.close()
    t, s = res.trace.array("t_s"), res.trace.array("s_m")
    k = int(np.searchsorted(s, sc.signals[0].position_m))
    tl = SignalTimeline(sc.signals[0])
    onset = tl.green_onset_s(tl.cycle_index(t[k]))
    return res.summary, t[k], onset


@pytest.mark.parametrize("mode", ["shorter", "all", "off"])
def test_an_empty_lane_in_radar_range_opens_the_first_seconds_of_the_green(mode):
    summary, t_cross, onset = _crossing(mode)
    assert summary.completed and summary.red_light_violations == 0
    assert onset == pytest.approx(26.0)  # the green after the first red
    if mode != "off":
        assert t_cross < onset + QUEUE_S - 2.0, (t_cross, onset)
    else:
        assert t_cross >= onset + QUEUE_S - 0.5, (t_cross, onset)  # the plan's window, tracked within 0.5 s
