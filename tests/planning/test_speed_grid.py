"""The DP's speed grid puts the road's highest limit on the grid (``ecoacc.planning.grid``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecoacc.config.scenario import EcoConfig, Pmf, RoadConfig, SignalConfig, SpeedZone, load_scenario
from ecoacc.planning.dp import EcoPlanner, PlannerState
from ecoacc.planning.grid import build_grid, speed_grid_step_mps


@pytest.fixture(scope="module")
def arcadia():
    return load_scenario("arcadia")


@pytest.mark.parametrize(("limits", "step", "n"), [
    ((15.0,), 0.2, 76),  # a multiple of dv: the grid of dv itself
    ((9.16,), 9.16 / 46, 47),  # 45.8 steps of 0.2: 46 of 0.19913
    ((9.16, 12.3), 12.3 / 62, 63),  # the highest limit (a zone's) is the one on the grid
])
def test_the_speed_grid_ends_exactly_at_the_highest_limit(arcadia, limits, step, n):
    zones = (SpeedZone(start_m=500.0, end_m=900.0, limit_mps=limits[1]),) if len(limits) > 1 else ()
    road = RoadConfig(length_m=arcadia.road.length_m, speed_limit_mps=limits[0], speed_zones=zones)
    sc = arcadia.replace(road=road)
    assert speed_grid_step_mps(sc) == pytest.approx(step, rel=1e-12)
    assert speed_grid_step_mps(sc) <= sc.eco.dv_mps + 1e-12  # never coarser than asked
    v = build_grid(sc).v_mps
    assert len(v) == n and v[-1] == pytest.approx(max(limits), abs=1e-9)
    np.testing.assert_allclose(np.diff(v), step, rtol=1e-9)  # uniform: the kernels index it by v / dv


def test_the_fastest_plan_cruises_at_a_limit_that_is_not_a_multiple_of_the_step(arcadia):
    """600 m at 9.16 m/s from and to the limit, one signal green throughout, time weighted far
    above torque: the plan cruises at the limit, L / v = 65.50 s (within 0.2 %). A grid of
    exactly 0.2 m/s tops out at 9.0 m/s: at least 66.67 s (+1.8 %), a green missed whenever one
    closes between the two arrivals."""
    sig = SignalConfig(position_m=300.0, cycle_s=200.0, red_s=10.0, yellow_s=3.0, offset_s=150.0,
                       queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))
    eco = EcoConfig(lam=1000.0, trade_off="lambda", max_travel_time_s=140.0, energy_weight=0.0)
    sc = arcadia.replace(road=RoadConfig(length_m=600.0, speed_limit_mps=9.16), signals=(sig,), eco=eco)
    res = EcoPlanner(sc).solve(PlannerState(0.0, 9.16, 0.0))
    assert res.feasible, res.message
    assert res.travel_time_s == pytest.approx(600.0 / 9.16, rel=2e-3)
    assert res.travel_time_s < 600.0 / 9.0 - 0.5
    assert float(np.max(res.trajectory.v_mps)) <= 9.16 + 1e-9  # never above the limit
    assert math.isclose(res.final_speed_mps, 9.16, abs_tol=1e-9)
