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
