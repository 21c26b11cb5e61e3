"""A terminal speed out of reach (``ecoacc.planning.dp``, module docstring: Terminal speed).

The corridor: 300 m at 16.6 m/s with a 9 m/s zone from 110 m to 260 m and a signal at 100 m
(every 10 m a stage boundary of the planner, so the zone ends on one).
The plan must end at the limit at the road end, 16.6 m/s, but from 9 m/s at 260 m no car that
accelerates at most at ``vehicle.accel_max_mps2`` gets faster than
``v* = sqrt(9^2 + 2 a_max 40)`` (15.52 m/s at 2 m/s^2) by 300 m: no exact plan exists. The
planner must then give the relaxed plan, which ends as fast as the grid allows (within a speed
step of v*, never above it), and the closed loop must follow it instead of the cruise fallback.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from ecoacc.config.scenario import Pmf, RoadConfig, SignalConfig, SpeedZone, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.models.vehicle import VehicleModel
from ecoacc.planning.dp import EcoPlanner, PlannerState
from ecoacc.sim.loop import LoopOptions, run_episode

ZONE_END_M, LENGTH_M, V_ZONE_MPS, LIMIT_MPS = 260.0, 300.0, 9.0, 16.6


@pytest.fixture(scope="module")
def corridor():
    base = load_scenario("arcadia")
    sig = SignalConfig(position_m=100.0, cycle_s=86.5, red_s=28.6, yellow_s=4.4, offset_s=12.4,
                       queue_delay_s=Pmf(values=(0.0, 2.0, 4.0), probs=(0.5, 0.3, 0.2)))
    road = RoadConfig(length_m=LENGTH_M, speed_limit_mps=LIMIT_MPS,
                      speed_zones=(SpeedZone(start_m=110.0, end_m=ZONE_END_M, limit_mps=V_ZONE_MPS),))
    sc = base.replace(name="zone-near-the-end", road=road, signals=(sig,),
                      eco=dataclasses.replace(base.eco, max_travel_time_s=150.0, final_speed_mps=None))
    assert sc.eco.ds_m == 10.0  # the stage boundaries above
    return sc


def fastest_end_speed_mps(sc) -> float:
    """v* above: the zone's limit at its end, then the acceleration bound to the road end."""
    return math.sqrt(V_ZONE_MPS**2 + 2.0 * sc.vehicle.accel_max_mps2 * (LENGTH_M - ZONE_END_M))


def fastest_grid_end_speed_mps(sc, s_m: float, v_mps: float) -> float:
    """The fastest end speed of a plan of the grid from (s, v): every move ends on a boundary
    (every 10 m) at a grid speed (``eco.dv_mps`` apart), so each stage's end speed is the
    acceleration bound's rounded down to the grid, and at most the zone's limit inside it
    (the torque and power limits do not bind below 17 m/s for this car, checked below)."""
    dv, a = sc.eco.dv_mps, sc.vehicle.accel_max_mps2
    s, v = s_m, v_mps
    for b in (x for x in range(10, int(LENGTH_M) + 1, 10) if x > s_m + 1e-9):
        v_b = math.floor(math.sqrt(v * v + 2.0 * a * (b - s)) / dv + 1e-9) * dv
        if b <= ZONE_END_M:
            v_b = min(v_b, V_ZONE_MPS)
        s, v = float(b), v_b
    return v


def test_the_terminal_speed_is_out_of_reach_on_this_corridor(corridor):
    assert corridor.final_speed_mps == pytest.approx(LIMIT_MPS)
    assert fastest_end_speed_mps(corridor) < LIMIT_MPS - 1.0
    veh = corridor.vehicle  # the acceleration bound, not torque or power, limits the car below 17 m/s
    model = VehicleModel(veh)
    for v in (9.0, 12.0, 15.0, 17.0):
        need = veh.wheel_radius_m * (veh.mass_kg * veh.accel_max_mps2 + model.resistance_force_n(v))
        assert need <= float(model.torque_max_nm(v))


@pytest.mark.parametrize("state", [PlannerState(), PlannerState(s_m=150.0, v_mps=9.0, t_s=40.0),
                                   PlannerState(s_m=285.0, v_mps=12.0, t_s=60.0)])
def test_an_unreachable_terminal_speed_gives_a_plan_that_ends_as_fast_as_it_can(corridor, state):
    """From the start, inside the zone and 15 m before the end: a feasible plan (it crosses the
    signal in a window) that says it is relaxed and ends at the fastest end speed of the grid
    from that state (from the zone's end at its limit when the state is before it), below v*."""
    res = EcoPlanner(corridor).solve(state)
    assert res.feasible, res.message
    assert res.terminal == "relaxed"
    assert res.target_final_speed_mps == pytest.approx(LIMIT_MPS)
    v_star = fastest_end_speed_mps(corridor)
    assert res.final_speed_mps <= v_star + 1e-9
    v_grid = fastest_grid_end_speed_mps(corridor, max(state.s_m, ZONE_END_M) if state.s_m < ZONE_END_M else state.s_m,
                                        V_ZONE_MPS if state.s_m < ZONE_END_M else state.v_mps)
    assert res.final_speed_mps == pytest.approx(v_grid, abs=1e-9)
    assert res.trajectory.s_m[-1] == pytest.approx(LENGTH_M)
    assert "short of the terminal speed" in res.message


def test_the_exact_terminal_is_kept_whenever_it_is_reachable():
    """arcadia's plan ends at its terminal speed, exactly, with the exact terminal."""
    sc = load_scenario("arcadia")
    res = EcoPlanner(sc).solve()
    assert res.feasible and res.terminal == "exact"
    assert res.final_speed_mps == pytest.approx(sc.final_speed_mps, abs=1e-9)


def test_the_closed_loop_follows_the_relaxed_plan_not_the_cruise_fallback(corridor):
    """eco-acc without traffic: every plan it publishes is relaxed (no state of this trip can
    reach 16.6 m/s by the end, see v*), none is infeasible, so no step drives the cruise
    reference; 0 red-light violations, and less wheel energy than ACC-only at equal final speed
    (the relaxed plan is followed; without it eco-acc drove ACC-only's reference all the way)."""
    out = {}
    for controller in ("eco-acc", "acc-only"):
        env = BuiltinCorridorEnv(corridor, traffic="none")
        try:
            out[controller] = run_episode(corridor, env, seed=0, traffic="none",
                                          options=LoopOptions(controller=controller)).summary
        finally:
            env.close()
    eco, acc = out["eco-acc"], out["acc-only"]
    assert eco.completed and acc.completed
    assert eco.planner_infeasible_steps == 0
    assert eco.planner_solves > 1
    assert eco.planner_relaxed_terminal_plans == eco.planner_solves
    assert acc.planner_relaxed_terminal_plans == 0
    assert eco.red_light_violations == 0
    assert eco.wheel_energy_kwh_at_equal_final_speed < 0.9 * acc.wheel_energy_kwh_at_equal_final_speed
