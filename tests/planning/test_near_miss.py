"""A plan that misses its windows only by the DP's time cell is followed (``PlanResult.near_miss``).

The corridor: the benchmark's random corridor 9 (``corridor_set(arcadia, 10, seed 7)[9]``: 3.3 km,
5 fixed-time signals, 15.3 m/s) at eta = 0.7. Its first plan crosses the third and the fourth
line 0.03 and 0.15 s outside their windows, less than one time cell of the grid (0.25 s): a
rounding of the DP's time grid that the penalty escalation cannot move. Taken for infeasible it
put ECO-ACC on the cruise reference, which ran into the second signal's red (a stop of 30 s)
and cost 0.3685 kWh, 57 % above the clairvoyant bound; followed, the trip takes no stop.
"""

from __future__ import annotations

import dataclasses

import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.experiments.corridors import corridor_set
from ecoacc.planning.dp import EcoPlanner, PlannerState, Violation
from ecoacc.sim.loop import LoopOptions, run_episode

ETA = 0.7
REALISED_OVER_PLAN_MAX = 0.10  # realised wheel energy at most 10 % above the initial plan's


@pytest.fixture(scope="module")
def corridor():
    base = load_scenario("arcadia")
    base = base.replace(eco=dataclasses.replace(base.eco, reliability=ETA))
    sc = corridor_set(base, 10, 7)[9]
    assert sc.name == "corridor-9" and len(sc.signals) == 5
    return sc


@pytest.fixture(scope="module")
def first_plan(corridor):
    return EcoPlanner(corridor).solve(PlannerState())


def test_the_first_plan_misses_only_within_a_time_cell(first_plan, corridor):
    cell = first_plan.grid_info["dt_s"]
    assert cell == corridor.eco.dt_s == 0.25
    assert not first_plan.feasible
    assert [v.constraint for v in first_plan.violations] == ["window", "window"]
    assert all(0.0 < v.amount <= cell for v in first_plan.violations)
    assert first_plan.near_miss and first_plan.followable


def test_a_real_miss_is_not_followed(first_plan):
    cell = first_plan.grid_info["dt_s"]
    late = Violation("window", 1000.9, "late", cell + 0.01)
    stuck = Violation("no_admissible_control", 500.0, "stuck", 0.0)
    for bad in ((late,), first_plan.violations + (late,), (stuck,)):
        res = dataclasses.replace(first_plan, violations=bad)
        assert not res.near_miss and not res.followable, bad
    deadline = dataclasses.replace(first_plan, violations=(Violation("deadline", 3321.1, "late", cell),))
    assert deadline.near_miss
    # a feasible plan is followed, and is no near miss
    ok = dataclasses.replace(first_plan, feasible=True, violations=())
    assert ok.followable and not ok.near_miss


def test_the_closed_loop_follows_the_near_miss(corridor, first_plan):
    env = BuiltinCorridorEnv(corridor, traffic="none")
    try:
        res = run_episode(corridor, env, seed=0, options=LoopOptions(controller="eco-acc"), traffic="none")
    finally:
        env.close()
    s = res.summary.to_dict()
    assert s["completed"] and s["red_light_violations"] == 0 and s["collisions"] == 0
    assert s["initial_plan_feasible"] is False
    assert s["planner_near_miss_steps"] > 0
    assert s["planner_infeasible_steps"] == 0  # never on the cruise reference
    assert s["stops"] == 0  # the cruise reference stood 30 s at the second signal's red
    # the plan is what the car drives: its realised energy is the plan's, within the closed loop's cost
    realised, planned = s["wheel_energy_kwh_at_equal_final_speed"], first_plan.wheel_energy_kwh
    assert realised <= (1.0 + REALISED_OVER_PLAN_MAX) * planned, (realised, planned)
