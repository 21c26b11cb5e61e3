"""A planner killed while its plan waits at a standstill: the ACC's last-plan fallback moves off.

The plan a standing car gets may begin with a wait (``eco.max_wait_s``); the ACC follows the
last plan as a speed over position when the planner is gone, and that profile is 0 where the car
stands. The car starts at rest 5 m before a line that turns green at 25 s; the planner is killed
at 5 s, while its plan waits. The trip must still end (crossing on the green, computed from the
ground truth), not stand at the start until the time limit.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("zenoh")
pytest.importorskip("cantools")

from ecoacc.sil.launcher import SilOptions, run_sil  # noqa: E402

sys.path.insert(0, str(Path(__file__).parents[1] / "planning"))
from test_dp_wait import SIGNAL, _standing_start  # noqa: E402


def test_a_planner_killed_during_a_wait_leaves_a_car_that_goes_on_the_green() -> None:
    sc = _standing_start(120.0)
    res = run_sil(sc, SilOptions(time_scale=20.0, clock="lockstep", faults=("kill:planner@5",), max_time_s=120.0))
    assert res.ok, res.message
    s, sil = res.episode.summary, res.sil
    assert len(sil["nodes"]["planner"]["killed_at_s"]) == 1  # killed once, at the first step from 5 s
    assert s.completed and s.red_light_violations == 0 and s.collisions == 0
    assert sil["degradation"]["reference_sources"]["plan"] > 0  # the last plan, followed from 5 s
    t, x = np.asarray(res.episode.truth.t_s), np.asarray(res.episode.truth.s_m)
    t_cross = t[np.argmax(x >= SIGNAL.position_m)]
    assert SIGNAL.offset_s <= t_cross <= SIGNAL.offset_s + 10.0  # on the green, not a cycle later
