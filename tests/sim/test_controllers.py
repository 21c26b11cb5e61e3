"""Controllers as objects: one per name, chosen once; what each hands the ACC."""

from __future__ import annotations

import numpy as np
import pytest

from ecoacc.choices import CONTROLLERS
from ecoacc.config.scenario import RoadConfig, SpeedZone, load_scenario
from ecoacc.errors import ConfigError
from ecoacc.models.observation import Observation
from ecoacc.sim.controllers import (
    CONTROLLER_TYPES,
    AccOnlyController,
    OfflineEcoController,
    OnlineEcoController,
    ReferenceController,
    make_controller,
)
from ecoacc.sim.eco_task import EcoTaskSettings


def _obs(s_m: float, v_mps: float = 10.0, t_s: float = 0.0) -> Observation:
    return Observation(t_s=t_s, s_m=s_m, v_mps=v_mps, a_mps2=0.0, radar=None, spat=(), done=False)


def test_one_controller_per_name():
    assert tuple(CONTROLLER_TYPES) == CONTROLLERS
    sc = load_scenario("arcadia")
    for name in CONTROLLERS:
        c = make_controller(name, sc, EcoTaskSettings())
        assert isinstance(c, ReferenceController) and c.name == name
        c.close()
    with pytest.raises(ConfigError, match="controller"):
        make_controller("glosa", sc, EcoTaskSettings())


def test_acc_only_tracks_the_local_speed_limit():
    sc = load_scenario("arcadia").replace(
        road=RoadConfig(length_m=1000.0, speed_limit_mps=15.0,
                        speed_zones=(SpeedZone(start_m=400.0, end_m=600.0, limit_mps=10.0),)),
        signals=())
    c = AccOnlyController(sc, EcoTaskSettings())
    assert c.started and c.planner_version == 0 and c.initial_plan is None
    assert np.all(c.reference(_obs(100.0), 0.2, 40) == 15.0)
    assert np.all(c.reference(_obs(450.0), 0.2, 40) == 10.0)
    assert c.reference(_obs(450.0), 0.2, 40).shape == (41,)


@pytest.mark.parametrize("cls", [OnlineEcoController, OfflineEcoController])
def test_eco_controllers_plan_once_started(cls):
    sc = load_scenario("arcadia")
    c = cls(sc, EcoTaskSettings())
    try:
        assert not c.started and c.planner_version == 0
        c.start(_obs(0.0, 0.0))
        assert c.started and c.initial_plan is not None and c.initial_plan.feasible
        ref = c.reference(_obs(0.0, 0.0), 0.2, 40)
        assert ref.shape == (41,) and np.all(ref >= 0.0) and np.all(ref <= sc.road.speed_limit_mps + 1e-9)
        stats = c.planner_stats()
        assert stats.initial_plan_feasible is True and len(stats.solve_times_s) == c.planner_version >= 1
    finally:
        c.close()
