"""What a campaign draws covers the whole scenario schema, and every draw is a valid scenario."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from ecoacc.config.scenario import load_scenario, scenario_from_mapping
from ecoacc.reliability.campaign import campaign_specs


@pytest.fixture(scope="module")
def drawn():
    specs = campaign_specs(load_scenario("arcadia"), runs=400, seed=2019)
    return specs, [scenario_from_mapping(tomllib.loads(sp["scenario_toml"])) for sp in specs]


def test_the_draws_span_the_schema(drawn):
    specs, scs = drawn
    limits = [sc.road.speed_limit_mps for sc in scs]
    assert min(limits) < 9.0 and max(limits) > 29.0
    grades = [g for sc in scs if sc.road.grade for g in sc.road.grade.grade_percent]
    assert min(grades) < -9.0 and max(grades) > 9.0
    zone_ratios = [z.limit_mps / sc.road.speed_limit_mps for sc in scs for z in sc.road.speed_zones]
    assert min(zone_ratios) < 0.6 and max(zone_ratios) > 1.2  # lower and higher zones
    spacings = [b.position_m - a.position_m for sc in scs for a, b in zip(sc.signals, sc.signals[1:], strict=False)]
    assert min(spacings) < 20.0 and any(15.0 <= x <= 60.0 for x in spacings) and max(spacings) > 300.0
    yellows = [s.yellow_s for sc in scs for s in sc.signals]
    assert min(yellows) < 2.7 and max(yellows) > 5.8
    models = {(s.adaptive, s.red_extension_model) for sc in scs for s in sc.signals}
    assert {(False, "fixed-cycle"), (True, "fixed-cycle"), (True, "stretch")} <= models
    assert {len(sc.signals) for sc in scs} == {1, 2, 3, 4}
    cut_in_speeds = [e.speed_mps for sc in scs for e in sc.traffic.events if e.kind == "cut_in"]
    assert min(cut_in_speeds) < 2.0 and max(cut_in_speeds) > 20.0
    outages_from_start = [sp for sp in specs if "spat_outage" in sp["fault_families"]
                          and sp["faults"]["spat_outage_start_s"] == 0.0]
    assert len(outages_from_start) >= 5
    assert {sp["controller"] for sp in specs} == {"acc-only", "eco-acc"}


def test_every_run_starts_where_the_first_red_can_be_stopped_for(drawn):
    specs, scs = drawn
    for sp, sc in zip(specs, scs, strict=True):
        v0 = sp["env_options"]["initial_v_mps"]
        assert v0 <= sc.road.speed_limit_at(0.0) + 1e-9
        room = sc.signals[0].position_m - sc.acc.stop_margin_m
        assert v0 * v0 / (2.0 * sc.acc.brake_decel_mps2) <= room + 1e-6


def test_the_time_limit_covers_the_zones(drawn):
    specs, scs = drawn
    for sp, sc in zip(specs, scs, strict=True):
        edges = np.unique([0.0, sc.road.length_m, *sc.road.speed_limit_changes()])
        free = sum((b - a) / sc.road.speed_limit_at(0.5 * (a + b)) for a, b in zip(edges, edges[1:], strict=False))
        assert sp["max_time_s"] >= free + sum(s.red_s + s.yellow_s for s in sc.signals)
        assert math.isfinite(sc.eco.max_travel_time_s)
