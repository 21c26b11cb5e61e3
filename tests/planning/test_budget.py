"""The planner's size is known before it is built; a grid too large is refused in one line."""

from __future__ import annotations

import dataclasses

import pytest

from ecoacc.config.scenario import load_scenario, scenario_from_mapping, scenario_to_mapping
from ecoacc.errors import ConfigError
from ecoacc.planning.budget import planner_size
from ecoacc.planning.dp import EcoPlanner


@pytest.mark.parametrize("changes", [{}, {"ds_m": 20.0}, {"dv_mps": 0.5}, {"dt_s": 0.5}, {"max_travel_time_s": 600.0}])
def test_the_estimate_bounds_what_is_allocated(changes):
    """Oracle: the arrays the planner actually holds (value function + packed tables + the
    per-stage tables of the build, n_v x n_v x 25 B each); the estimate is above, within 3x."""
    sc = load_scenario("arcadia")
    sc = sc.replace(eco=dataclasses.replace(sc.eco, **changes))
    p = EcoPlanner(sc)
    g = p.grid
    n, n_v = g.n_stages, len(g.v_mps)
    held = p._V.nbytes + g.cost.nbytes + g.dt_s.nbytes + n * n_v * n_v * 25
    est = planner_size(sc).bytes
    assert held <= est <= 3 * held


@pytest.mark.parametrize(
    "changes,name",
    [({"ds_m": 0.01}, "eco.ds_m"), ({"dv_mps": 0.001}, "eco.dv_mps"), ({"dt_s": 0.001}, "eco.dt_s"),
     ({"memory_limit_gib": 0.01}, "eco.max_travel_time_s")],
)
def test_a_grid_too_large_is_refused_before_it_is_built(changes, name):
    sc = load_scenario("arcadia")
    sc = sc.replace(eco=dataclasses.replace(sc.eco, **changes))
    with pytest.raises(ConfigError, match=name) as exc:
        EcoPlanner(sc)
    msg = str(exc.value)
    assert "GiB" in msg and "\n" not in msg


def test_a_100_km_road_is_refused_with_the_estimate():
    sc = load_scenario("arcadia")
    sc = sc.replace(road=dataclasses.replace(sc.road, length_m=100_000.0),
                    eco=dataclasses.replace(sc.eco, max_travel_time_s=20_000.0))
    with pytest.raises(ConfigError, match=r"needs about \d+ GiB"):
        EcoPlanner(sc)


@pytest.mark.parametrize(
    "path,value,name",
    [(("eco", "max_travel_time_s"), 1e9, "eco.max_travel_time_s"),
     (("signals", 0, "offset_s"), 1e25, "offset_s"), (("signals", 0, "offset_s"), 1e17, "offset_s")],
)
def test_unbounded_times_are_refused(path, value, name):
    doc = scenario_to_mapping(load_scenario("arcadia"))
    node = doc
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    with pytest.raises(ConfigError, match=name):
        scenario_from_mapping(doc)


def test_a_million_signal_cycles_are_refused():
    """A 0.3 ms cycle over the 400 s deadline would be 1.3 million cycles of one signal."""
    doc = scenario_to_mapping(load_scenario("arcadia"))
    doc["signals"][0].update(cycle_s=0.0003, red_s=0.0001, yellow_s=0.0001,
                             queue_delay_s={"values": [0.0], "probs": [1.0]})
    with pytest.raises(ConfigError, match=r"signals\[0\].cycle_s"):
        scenario_from_mapping(doc)
