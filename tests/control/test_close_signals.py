"""Close signals (a double intersection): the nearest line that needs a stop binds.

Oracle: the signal programs evaluated by hand (``red_at`` of test_road_limits).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_road_limits import crossings_on_red, episode

from ecoacc.config.scenario import RoadConfig, SignalConfig, load_scenario
from ecoacc.envs.builtin import EnvOptions


def _signal(position_m: float, *, red_from_s: float, red_s: float = 20.0, yellow_s: float = 3.0,
            cycle_s: float = 80.0) -> SignalConfig:
    """A signal whose red starts at ``red_from_s`` (its yellow ``yellow_s`` before)."""
    green = cycle_s - red_s - yellow_s
    return SignalConfig(position_m=position_m, cycle_s=cycle_s, red_s=red_s, yellow_s=yellow_s,
                        offset_s=red_from_s - yellow_s - green)


@pytest.mark.parametrize("controller", ["acc-only", "eco-acc"])
@pytest.mark.parametrize("spacing_m", [15.0, 25.0, 60.0])
@pytest.mark.parametrize("first_red_from_s", [40.0, 2.5])
@pytest.mark.parametrize("v0_mps", [12.0, 20.0])
def test_a_red_behind_a_green_is_stopped_for(controller, spacing_m, first_red_from_s, v0_mps):
    """Line A at 60 m (green for 40 s, or turning red at 2.5 s), line B ``spacing_m`` behind it,
    red from t = 0 for 20 s; the ego starts at ``v0_mps`` (20 m/s: past A, 15-25 m are too
    short to stop in). It never passes either line on red."""
    a = _signal(60.0, red_from_s=first_red_from_s)
    b = _signal(60.0 + spacing_m, red_from_s=-0.5)
    sc, ep = episode(RoadConfig(length_m=400.0, speed_limit_mps=22.0), controller, signals=[a, b],
                     env=EnvOptions(initial_v_mps=v0_mps, density_veh_per_km=0.0), traffic="none")
    tr = ep.result.trace
    t, s, v = tr.array("t_s"), tr.array("s_m"), tr.array("v_mps")
    assert crossings_on_red(a, t, s, v) == [] and crossings_on_red(b, t, s, v) == []
    assert ep.result.summary.red_light_violations == 0
    assert ep.result.summary.completed
    # B is red until 19.5 s: the ego was held before it (the test is not vacuous)
    assert s[t < 19.0].max() < b.position_m
    assert np.all(np.isfinite(v))


@pytest.mark.parametrize("margin_s", [0.0, 2.0, 5.0])
def test_a_red_is_held_until_green_margin_s_after_the_broadcast_green(margin_s):
    """Pinned campaign fix (actuated timing can run late): while red is observed, the stop line is
    a hard constraint at every step whose preceding interval starts before the broadcast green
    onset + acc.green_margin_s, and free after it. Oracle: step k (time k dt) is held iff
    (k - 1) dt < ttc + margin, for k >= 1."""
    from ecoacc.control.mpc import TL_HARD
    from ecoacc.control.signal_logic import SignalLogic
    from ecoacc.models.observation import Observation, SpatMessage
    from ecoacc.models.signals import Phase

    sig = SignalConfig(position_m=100.0, cycle_s=60.0, red_s=30.0, yellow_s=3.0)
    base = load_scenario("arcadia")
    sc = base.replace(road=RoadConfig(length_m=300.0, speed_limit_mps=15.0), signals=(sig,),
                      acc=dataclasses.replace(base.acc, green_margin_s=margin_s))
    logic = SignalLogic(sc)
    ttc = 2.0
    msg = SpatMessage(signal_index=0, position_m=100.0, phase=Phase.RED, time_to_change_s=ttc, timestamp_s=10.0)
    obs = Observation(t_s=10.0, s_m=90.0, v_mps=0.0, a_mps2=0.0, radar=None, spat=(msg,), done=False)
    plan = logic.plan(obs)
    assert plan.decision == "stop"
    dt, n = sc.acc.dt_s, sc.acc.horizon_steps
    k = np.arange(1, n + 1)
    held = (k - 1) * dt < ttc + margin_s - 1e-9
    assert np.array_equal(plan.tl_mode[1:] == TL_HARD, held)
