"""``ecoacc compare`` on a pool of workers gives the results of one process, to the last bit,
and an option error raised in a worker reaches the caller as the same ConfigError."""

from __future__ import annotations

import json

import pytest
from small_scenario import small_scenario

from ecoacc.errors import ConfigError
from ecoacc.experiments.runs import compare

TIMING_WORDS = ("wall", "elapsed", "_ms", "solve_time")  # wall-clock figures: not results


def _results(obj):
    """``obj`` without its wall-clock figures."""
    if isinstance(obj, dict):
        return {k: _results(v) for k, v in obj.items() if not any(w in k for w in TIMING_WORDS)}
    if isinstance(obj, list):
        return [_results(v) for v in obj]
    return obj


def test_two_workers_give_the_results_of_one_process(tmp_path):
    sc = small_scenario()
    notes = {1: [], 2: []}
    for workers in (1, 2):
        compare(sc, traffic="builtin", seeds=[0, 1], out_dir=tmp_path / f"w{workers}", workers=workers,
                progress=lambda done, total, note, w=workers: notes[w].append((done, total)))
    one, two = (json.loads((tmp_path / f"w{w}" / "compare.json").read_text()) for w in (1, 2))
    assert len(one["runs"]) == 6 and one["table"]
    assert _results(two) == _results(one)
    for run in ("eco-acc_seed0", "acc-only_seed1"):  # each run's trace, as written by the worker
        assert (tmp_path / "w2" / run / "trace.csv").read_bytes() == (tmp_path / "w1" / run / "trace.csv").read_bytes()
    assert (tmp_path / "w2" / "compare.png").read_bytes() == (tmp_path / "w1" / "compare.png").read_bytes()
    assert [d for d, _ in notes[2]] == [1, 2, 3, 4, 5, 6] and {t for _, t in notes[2]} == {6}


def test_an_option_error_in_a_worker_is_the_callers_config_error():
    with pytest.raises(ConfigError) as info:
        compare(small_scenario(), traffic="builtin", seeds=[0, 1], controllers=("glosa",), workers=2)
    assert info.value.field == "--controller" and "--traffic sumo" in info.value.allowed


def test_workers_below_one_is_a_config_error():
    with pytest.raises(ConfigError, match="workers"):
        compare(small_scenario(), traffic="none", seeds=[0], controllers=("acc-only",), workers=0)
