"""The built-in ``arcadia_sumo``: arcadia with queue delays learned from SUMO history."""

from __future__ import annotations

import dataclasses
from importlib import resources

from ecoacc.config.scenario import load_scenario


def test_arcadia_sumo_is_arcadia_with_learned_delays():
    base, learned = load_scenario("arcadia"), load_scenario("arcadia_sumo")
    assert learned.name == "arcadia_sumo"
    assert learned.road == base.road and learned.vehicle == base.vehicle
    assert learned.eco == base.eco and learned.acc == base.acc
    for a, b in zip(base.signals, learned.signals, strict=True):
        same = ("position_m", "cycle_s", "red_s", "yellow_s", "offset_s", "name")
        assert all(getattr(a, f) == getattr(b, f) for f in same), b.name
        assert b.queue_delay_s != a.queue_delay_s and b.queue_delay_s.max < b.green_s
        assert "learned from" in b.source
    assert dataclasses.replace(learned, name=base.name, signals=base.signals,
                               description=base.description) == base


def test_arcadia_sumo_records_how_it_was_made():
    text = resources.files("ecoacc.data.scenarios").joinpath("arcadia_sumo.toml").read_text()
    assert "# Learned from SUMO signal history by: ecoacc history arcadia --hours" in text
    assert "--seed 0" in text and "date 20" in text
