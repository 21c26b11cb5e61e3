"""Ground-truth metrics: swept contacts between samples."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecoacc.evaluation.metrics import LEAD_ACCEL_BOUND_MPS2, swept_gaps

DT_S = 0.2


def test_a_car_passed_through_within_a_step_is_a_contact():
    """30 m/s, a stopped car 0.1 m ahead, the next sample shows the car behind it 50 m ahead:
    the swept gap is 0.1 + A dt^2/2 - 6.0 m (the oracle: the ego's travel in the step)."""
    s = np.array([0.0, 6.0, 12.0])
    gap, vl = swept_gaps(DT_S, s, [0.1, 50.0, 44.0], [0.0, 0.0, 0.0])
    assert gap[1] == pytest.approx(0.1 + 0.5 * LEAD_ACCEL_BOUND_MPS2 * DT_S**2 - 6.0)
    assert gap[0] == 0.1 and gap[2] == 44.0  # nothing else changed


@pytest.mark.parametrize(
    "s,gaps,vls",
    [
        ([0.0, 3.0, 6.0], [10.0, 10.0, 10.0], [15.0, 15.0, 15.0]),  # following at the same speed
        ([0.0, 3.0, 6.0], [20.0, 60.0, 60.0], [15.0, 15.0, 15.0]),  # the lead left the lane
        ([0.0, 1.0, 2.0], [2.0, math.nan, math.nan], [0.0, math.nan, math.nan]),  # gone 2 m ahead, ego moved 1 m
    ],
)
def test_no_contact_is_invented(s, gaps, vls):
    gap, _ = swept_gaps(DT_S, np.array(s), gaps, vls)
    np.testing.assert_array_equal(gap, np.array(gaps, dtype=float))


def test_a_standing_car_that_vanished_from_the_samples_was_hit_if_the_ego_passed_it():
    gap, vl = swept_gaps(DT_S, np.array([0.0, 3.0]), [2.0, math.nan], [0.0, math.nan])
    assert gap[1] == pytest.approx(2.0 + 0.5 * LEAD_ACCEL_BOUND_MPS2 * DT_S**2 - 3.0) and vl[1] == 0.0


@pytest.mark.parametrize("n", [1, 3, 20, 21, 40])
def test_metrics_of_a_very_short_episode(n):
    """A 40 m road ends within the 2 s emergency window: the metrics still have n steps
    (np.convolve's 'same' returned the window's length and the comparison failed)."""
    from ecoacc.config.scenario import load_scenario
    from ecoacc.evaluation.metrics import episode_metrics

    sc = load_scenario("arcadia")
    t = np.arange(n) * DT_S
    a = np.full(n, -5.0)  # hard braking from the start: an emergency
    m = episode_metrics(sc, t, 10.0 + a * t, a, np.full(n, np.nan), np.full(n, np.nan), ["braking"] * n)
    assert m["emergency_steps"] == n and not m["comfort_exceedance"]
