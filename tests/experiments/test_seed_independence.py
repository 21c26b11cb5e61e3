"""``compare`` runs one seed where every seed gives the same trip (``seed_independent``), and
only there: checked against runs of two seeds."""

from __future__ import annotations

import dataclasses

from small_scenario import small_scenario

from ecoacc.config.scenario import Pmf
from ecoacc.experiments.runs import compare, run_one, seed_independent


def _trip(sc, seed: int) -> tuple:
    s = run_one(sc, controller="acc-only", traffic="none", seed=seed).summary
    return s.travel_time_s, s.wheel_energy_kwh_at_equal_final_speed, s.stops


def _reds(sc, seed: int) -> tuple:
    from ecoacc.envs.builtin import BuiltinCorridorEnv

    env = BuiltinCorridorEnv(sc, traffic="none")
    try:
        env.reset(seed)
        return tuple(tuple(map(tuple, env.red_windows(i, 0.0, 400.0).tolist())) for i in range(len(sc.signals)))
    finally:
        env.close()


def test_the_predicate_holds_exactly_where_the_seeds_give_the_same_trip():
    fixed = small_scenario()
    assert seed_independent(fixed, "none")
    assert _trip(fixed, 0) == _trip(fixed, 7)  # oracle: two seeds, the same trip to the bit
    # a random red extension per cycle: the seed matters, and the predicate says so
    ext = Pmf(values=(0.0, 12.0), probs=(0.5, 0.5))
    adaptive = fixed.replace(signals=tuple(dataclasses.replace(s, adaptive=True, red_extension_s=ext)
                                           for s in fixed.signals))
    assert not seed_independent(adaptive, "none")
    # oracle: the signal timing the environment realises for each seed
    assert len({_reds(fixed, seed) for seed in range(4)}) == 1
    assert len({_reds(adaptive, seed) for seed in range(4)}) > 1
    assert not seed_independent(fixed, "builtin")


def test_compare_runs_one_seed_and_says_so(tmp_path):
    import json

    res = compare(small_scenario(), traffic="none", seeds=[0, 1, 2], controllers=("acc-only",),
                  out_dir=tmp_path)
    assert len(res.runs) == 1 and res.table[0]["runs"] == 1
    assert "one seed run for the 3 asked" in res.text
    doc = json.loads((tmp_path / "compare.json").read_text("utf-8"))
    assert doc["seeds"] == [0] and doc["seeds_asked"] == [0, 1, 2]
