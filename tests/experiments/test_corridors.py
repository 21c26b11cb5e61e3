"""The corridor benchmark's pieces: the random corridors stay inside the ranges the benchmark
claims, its statistics are the plain ones, and no controller beats the clairvoyant bound."""

from __future__ import annotations

import numpy as np
import pytest
from small_scenario import small_scenario

from ecoacc.config.scenario import load_scenario
from ecoacc.experiments import corridors as cor
from ecoacc.experiments.runs import compare

GRID_TOL_PCT = 0.5  # [%] the bound's grid error on these roads is < 0.05 % (bound tests); margin x10


@pytest.fixture(scope="module")
def base():
    return load_scenario("arcadia")


def test_corridors_stay_inside_the_stated_ranges(base):
    scs = cor.corridor_set(base, 40, seed=3)
    for sc in scs:
        assert cor.LENGTH_M[0] <= sc.road.length_m <= cor.LENGTH_M[1]
        n = len(sc.signals)
        assert cor.SIGNALS[0] <= n <= cor.SIGNALS[1]
        assert cor.SPEED_LIMIT_MPS[0] <= sc.road.speed_limit_mps <= cor.SPEED_LIMIT_MPS[1]
        pos = [0.0, *(s.position_m for s in sc.signals), sc.road.length_m]
        assert min(np.diff(pos)) >= cor.MIN_SPACING_M - 0.1
        for sg in sc.signals:
            assert not sg.adaptive  # fixed-time: the bound knows the exact program
            assert sg.green_s >= sg.queue_delay_s.max + 5.0 - 1e-9
            assert cor.YELLOW_S[0] <= sg.yellow_s <= cor.YELLOW_S[1]
            assert sum(sg.queue_delay_s.probs) == pytest.approx(1.0, abs=1e-9)
    # the draws reach every part of the schema the benchmark claims
    assert any(sc.road.grade is not None for sc in scs) and any(sc.road.speed_zones for sc in scs)
    assert len({len(sc.signals) for sc in scs}) >= 5
    # a prefix of a larger set is the smaller set (reproducible by index)
    assert [c.name for c in cor.corridor_set(base, 5, seed=3)] == [c.name for c in scs[:5]]
    assert cor.corridor_set(base, 5, seed=3)[4] == scs[4]


def test_summary_statistics_are_the_plain_ones():
    def row(name, e_eco, t_eco, e_acc, t_acc):
        trip = lambda e, t: {"energy_kwh": e, "travel_time_s": t, "red_light_violations": 0,  # noqa: E731
                             "collisions": 0, "completed": True, "seed": 0}
        return {"status": "ok", "corridor": {"name": name, "grade": False},
                "none": {"eco-acc": trip(e_eco, t_eco), "acc-only": trip(e_acc, t_acc)},
                "builtin": {"eco-acc": [trip(e_eco, t_eco)], "acc-only": [trip(e_acc, t_acc)]},
                "bound": {"eco-acc": {"gap_pct": 1.0, "gap_kwh": 0.01}, "acc-only": {"gap_pct": 50.0, "gap_kwh": 0.5}}}
    recs = [row("a", 0.5, 110.0, 1.0, 100.0), row("b", 0.6, 100.0, 1.0, 100.0), row("c", 0.8, 95.0, 1.0, 100.0)]
    s = cor.summarise(recs)
    assert s["none"]["saving_pct"]["median"] == pytest.approx(40.0)
    assert s["none"]["time_change_pct"]["max"] == pytest.approx(10.0)
    assert s["none"]["worst_time"][0]["corridor"] == "a"
    assert s["trips"] == 12 and s["red_light_violations"] == 0


def test_no_controller_beats_the_clairvoyant_bound():
    res = compare(small_scenario(), traffic="none", seeds=[0], controllers=("eco-acc", "acc-only"))
    for row in res.table:
        assert row["bound_energy_kwh"] is not None and row["bound_energy_kwh"] > 0
        assert row["gap_to_bound_pct"] >= -GRID_TOL_PCT, row
    assert "clairvoyant bound" in res.text
