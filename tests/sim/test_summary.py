"""The typed episode summary: one definition of summary.json for every driver."""

from __future__ import annotations

import dataclasses
import json

import pytest

from ecoacc.config.scenario import RoadConfig, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.io import to_json
from ecoacc.sim.loop import LoopOptions, run_episode
from ecoacc.sim.summary import SUMMARY_SCHEMA_VERSION, EpisodeSummary, FuelSummary

SHORT_ROAD_M = 300.0  # [m]


@pytest.fixture(scope="module")
def result():
    sc = load_scenario("arcadia").replace(road=RoadConfig(length_m=SHORT_ROAD_M, speed_limit_mps=15.0), signals=())
    env = BuiltinCorridorEnv(sc, traffic="none")
    try:
        return run_episode(sc, env, seed=0, options=LoopOptions(controller="acc-only"), traffic="none")
    finally:
        env.close()


def test_summary_is_typed_and_versioned(result):
    s = result.summary
    assert isinstance(s, EpisodeSummary)
    d = s.to_dict()
    assert d["schema_version"] == SUMMARY_SCHEMA_VERSION and d["ecoacc_version"]
    assert d["lambda"] == s.lam and "lam" not in d
    assert d["mpc_solve_ms"].keys() == {"median", "p99", "max"}
    # every field of the dataclass is in the JSON (the fuel fields flattened)
    fuel_keys = {f.name for f in dataclasses.fields(FuelSummary)}
    keys = {("lambda" if f.name == "lam" else f.name) for f in dataclasses.fields(EpisodeSummary)} - {"fuel"}
    assert set(d) == keys | fuel_keys
    assert json.loads(to_json(d)) == json.loads(json.dumps(d))  # strict JSON as is


def test_summary_counts_what_happened(result):
    """300 m from rest with nothing ahead: completed, no stop, no violation, energy >= kinetic."""
    s = result.summary
    sc_mass = load_scenario("arcadia").vehicle.mass_kg
    assert s.completed and s.stops == 0 and s.red_light_violations == 0 and s.collisions == 0
    assert s.distance_m == pytest.approx(SHORT_ROAD_M, abs=s.final_speed_mps * 0.2 + 1e-9)
    assert s.steps == len(result.trace)
    assert s.wheel_energy_kwh * 3.6e6 > 0.5 * sc_mass * s.final_speed_mps**2  # work >= kinetic energy
    assert s.planner_solves == 0 and s.initial_plan_feasible is None  # acc-only plans nothing
    assert sum(s.control_sources.values()) == s.steps


def test_fuel_is_attached_without_touching_the_rest(result):
    s = result.summary
    fueled = s.with_fuel(FuelSummary(fuel_equiv_g=12.5, fuel_status="ok"))
    assert fueled.to_dict()["fuel_equiv_g"] == 12.5 and fueled.to_dict()["fuel_status"] == "ok"
    assert dataclasses.replace(fueled, fuel=s.fuel) == s


def _runs(mask) -> int:
    """Number of maximal runs of True in ``mask`` (the oracle for event counters)."""
    count, prev = 0, False
    for m in mask:
        count += bool(m) and not prev
        prev = bool(m)
    return count


def test_speeding_is_counted_against_the_zone_limits():
    """An ego that starts at 20 m/s on a 15 m/s road with a 8 m/s zone right ahead: both are
    speeding stretches, counted as the trace shows them (oracle: the limits of the scenario)."""
    import numpy as np

    from ecoacc.config.scenario import SpeedZone
    from ecoacc.envs.builtin import EnvOptions
    from ecoacc.evaluation.metrics import SPEEDING_TOL_MPS

    road = RoadConfig(length_m=500.0, speed_limit_mps=15.0,
                      speed_zones=(SpeedZone(start_m=10.0, end_m=60.0, limit_mps=8.0),))
    sc = load_scenario("arcadia").replace(road=road, signals=())
    env = BuiltinCorridorEnv(sc, traffic="none", options=EnvOptions(initial_v_mps=20.0))
    res = run_episode(sc, env, seed=0, options=LoopOptions(controller="acc-only"), traffic="none")
    s, v = res.trace.array("s_m"), res.trace.array("v_mps")
    limit = np.where((s >= 10.0) & (s < 60.0), 8.0, 15.0)
    over = v - limit > SPEEDING_TOL_MPS
    assert over.any()
    assert res.summary.speed_limit_violations == _runs(over) >= 1
    assert res.summary.max_speed_excess_mps == pytest.approx(float(np.max(v - limit)), abs=0.3)
    assert res.summary.max_speed_excess_mps >= 5.0 - 1e-6  # the start: 20 m/s on a 15 m/s road
    assert res.summary.counter_mismatches == {}  # the live counter agrees with the evaluator


def test_d_min_breaches_are_counted():
    """A car cutting in 1.5 m ahead at the ego's speed: the gap is below d_min until the ACC
    has opened it; one breach, as the trace shows (oracle: gap < d_min * (1 - tol))."""
    import numpy as np

    from ecoacc.config.scenario import TrafficEvent
    from ecoacc.envs.builtin import EnvOptions
    from ecoacc.evaluation.metrics import D_MIN_TOL

    sc = load_scenario("arcadia").replace(road=RoadConfig(length_m=600.0, speed_limit_mps=15.0), signals=())
    ev = TrafficEvent(kind="cut_in", t_s=4.0, gap_m=1.5, speed_mps=12.0)
    env = BuiltinCorridorEnv(sc, options=EnvOptions(initial_v_mps=12.0, density_veh_per_km=0.0, events=(ev,)))
    res = run_episode(sc, env, seed=0, options=LoopOptions(controller="acc-only", max_time_s=30.0))
    gap = res.trace.array("gap_m")
    below = np.isfinite(gap) & (gap > 0.0) & (gap < sc.acc.d_min_m * (1.0 - D_MIN_TOL))
    assert below.any() and res.summary.collisions == 0
    assert res.summary.d_min_violations == _runs(below) == 1
    assert res.summary.counter_mismatches == {}


def test_trace_rows_are_taken_at_the_start_of_their_step():
    """gap_m / lead_v_mps of row k are the truth at t_k, like s_m and v_mps (they were the
    truth after the step). Oracle: a lead at constant speed 10 m/s cut in at 20 m; the gap at
    row k+1 is the gap at row k plus (v_L - v_k) dt - a_k dt^2 / 2."""
    import numpy as np

    from ecoacc.config.scenario import TrafficEvent
    from ecoacc.envs.builtin import EnvOptions

    sc = load_scenario("arcadia").replace(road=RoadConfig(length_m=400.0, speed_limit_mps=15.0), signals=())
    ev = TrafficEvent(kind="slow_vehicle", t_s=1.0, gap_m=20.0, speed_mps=10.0)
    env = BuiltinCorridorEnv(sc, options=EnvOptions(initial_v_mps=10.0, density_veh_per_km=0.0, events=(ev,)))
    res = run_episode(sc, env, seed=0, options=LoopOptions(controller="acc-only", max_time_s=20.0))
    t, s, gap, vl = (res.trace.array(k) for k in ("t_s", "s_m", "gap_m", "lead_v_mps"))
    seen = np.flatnonzero(np.isfinite(gap))
    # the event fires at the end of the step that ends at 1.0 s: the lead exists from t = 1.0 on,
    # so row 1.0 is the first to show it (the row of 0.8 s did, when rows held the step's end)
    assert t[seen[0]] == pytest.approx(1.0)
    lead_x = s[seen] + gap[seen]  # the lead's rear at each row's time
    dt = sc.acc.dt_s
    moved = np.diff(lead_x)
    assert np.allclose(moved, vl[seen][:-1] * dt, atol=0.05)  # the lead moved at its speed *in* the step
