"""The corridor benchmark's pieces: the random corridors stay inside the ranges the benchmark
claims, its statistics are the plain ones, and no controller beats the clairvoyant bound."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from small_scenario import small_scenario

from ecoacc.config.scenario import load_scenario
from ecoacc.experiments import corridors as cor
from ecoacc.experiments.runs import compare
from ecoacc.planning.bound import clairvoyant_curve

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
    # the gap's parts: a distribution over the corridors that have them, and the corridors above 5 %
    recs[0]["bound"]["eco-acc"].update(gap_pct=9.0, rules_pct=4.0, information_pct=3.0, control_pct=1.7)
    recs[1]["bound"]["eco-acc"].update(rules_pct=0.5, information_pct=0.2, control_pct=0.3)
    s = cor.summarise(recs)
    assert s["bound_gap_shares_pct"]["rules"]["n"] == 2
    assert s["bound_gap_shares_pct"]["information"]["median"] == pytest.approx(1.6)
    assert [r["corridor"] for r in s["bound_gap_above"]] == ["a"] and s["bound_gap_above"][0]["control_pct"] == 1.7
    assert "a 9.0 % = rules 4.0 + information 3.0 + control 1.7" in cor.format_summary(s)


def test_no_controller_beats_the_clairvoyant_bound():
    res = compare(small_scenario(), traffic="none", seeds=[0], controllers=("eco-acc", "acc-only"))
    for row in res.table:
        assert row["bound_energy_kwh"] is not None and row["bound_energy_kwh"] > 0
        assert row["gap_to_bound_pct"] >= -GRID_TOL_PCT, row
    assert "clairvoyant bound" in res.text


def _one_red_road(base, queue_delay):
    """400 m, one signal at 200 m, red from the start until 40 s (a car from rest reaches the
    line in about 17 s), then 46 s of green and 4 s of yellow."""
    sg = dataclasses.replace(base.signals[0], position_m=200.0, cycle_s=90.0, red_s=40.0, yellow_s=4.0,
                             offset_s=40.0, queue_delay_s=queue_delay)
    return base.replace(name="one-red", road=dataclasses.replace(base.road, length_m=400.0, grade=None,
                                                                 speed_zones=()), signals=(sg,))


def test_the_planner_reds_are_the_complement_of_its_crossing_windows(base):
    """Per signal, the reds handed to the bound and the planner's crossing windows tile the
    horizon without overlap; every window opens no earlier than the hold (or the queue delay's
    eta quantile) after a green onset and closes yellow_margin_s before a red onset."""
    from ecoacc.models.signals import SignalForecast, SignalTimeline, pmf_quantile

    sc = cor.corridor_set(base, 3, seed=3)[2]
    horizon = 500.0
    t1 = horizon + cor.WINDOW_PAD_S
    for queue_delays in (False, True):
        for sg, reds in zip(sc.signals, cor.planner_reds(sc, horizon, queue_delays=queue_delays), strict=True):
            cfg = sg if queue_delays else dataclasses.replace(sg, queue_delay_s=cor.Pmf())
            wins = SignalForecast(cfg).crossing_windows(0.0, t1, sc.eco.reliability, sc.eco.yellow_margin_s,
                                                        sc.crossing_hold_s)
            pieces = sorted([(a, b, "red") for a, b in reds] + [(a, b, "win") for a, b in wins if b > 0.0])
            assert pieces[0][0] <= 0.0 and pieces[-1][1] >= t1 - 1e-9
            for (_, b, k1), (a, _, k2) in zip(pieces, pieces[1:], strict=False):
                assert a == pytest.approx(b, abs=1e-9) and k1 != k2  # contiguous, alternating
            q = max(pmf_quantile(sg.queue_delay_s, sc.eco.reliability) if queue_delays else 0.0, sc.crossing_hold_s)
            real_reds = SignalTimeline(sg).red_windows(-2.0 * sg.cycle_s, t1)
            for a, b in wins:
                onset = real_reds[np.argmin(np.abs(real_reds[:, 1] - (a - q))), 1]
                assert a == pytest.approx(onset + q, abs=1e-9)
                assert b == pytest.approx(onset + sg.cycle_s - sg.red_s - sc.eco.yellow_margin_s, abs=1e-9)


def test_the_hold_and_the_queue_delay_delay_the_fastest_bound_trip_by_themselves(base):
    """One red binding the fastest trip (it would reach the line long before the onset): the
    bound with the planner's windows of an empty lane arrives at the earliest `crossing_hold_s`
    later, and with the learned delay's 0.9 quantile (3 s) that much later, the same approach
    shifted (oracle: the shift itself, to the bound's time bucket of 0.25 s); the energies at a
    later common arrival order as the windows nest."""
    sc = _one_red_road(base, cor.Pmf(values=(0.0, 3.0), probs=(0.5, 0.5)))
    free = clairvoyant_curve(sc)
    rules = clairvoyant_curve(sc, red_windows=cor.planner_reds(sc, free.horizon_s, queue_delays=False),
                              horizon_s=free.horizon_s)
    info = clairvoyant_curve(sc, red_windows=cor.planner_reds(sc, free.horizon_s), horizon_s=free.horizon_s)
    assert free.fastest_arrival_s > 40.0 + 200.0 / sc.road.speed_limit_mps - 0.5  # the red binds
    bucket = 0.25 + 1e-6
    assert rules.fastest_arrival_s - free.fastest_arrival_s == pytest.approx(sc.crossing_hold_s, abs=bucket)
    assert info.fastest_arrival_s - free.fastest_arrival_s == pytest.approx(3.0, abs=bucket)
    t = info.fastest_arrival_s + 5.0
    shares = cor._gap_shares(sc, free, {"travel_time_s": t, "energy_kwh": 1.1 * cor._bound_at(info, t)})
    assert shares["rules_energy_kwh"] >= cor._bound_at(free, t) * (1 - GRID_TOL_PCT / 100)
    assert shares["information_energy_kwh"] >= shares["rules_energy_kwh"] * (1 - GRID_TOL_PCT / 100)
    assert shares["control_pct"] == pytest.approx(10.0, abs=1e-9)
