"""The plane check behind SUMO junction-collision reports (``ecoacc.envs.sumo.geometry.bodies_overlap``).

Bodies are ``(x, y, angle_deg, length, width)``: SUMO's front-bumper centre and heading in
degrees clockwise from north (90 = driving east).
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ecoacc.envs.sumo.geometry import bodies_overlap

CAR = (4.86, 1.8)  # [m] length, width
LANE_WIDTH_M = 3.2


def east(x_front: float, y: float = 0.0) -> tuple[float, float, float, float, float]:
    return (x_front, y, 90.0, *CAR)


def test_campaign_run_72_report_is_two_cars_one_lane_apart():
    """SUMO reported a junction collision of the ego (front at x 1207.8) and a follower whose
    front was at 1194.64 on the parallel lane, 3.2 m over: 8.3 m and a lane apart."""
    assert not bodies_overlap((1207.8, -4.8, 90.0, 4.86, 1.8), (1194.64, -1.6, 90.0, 4.5, 1.8))


@pytest.mark.parametrize("overlap_m, hit", [(0.5, True), (0.01, True), (-0.01, False), (-3.0, False)])
def test_rear_end_overlap_along_the_lane(overlap_m: float, hit: bool):
    lead = east(100.0)
    follower = east(100.0 - CAR[0] + overlap_m)  # its front overlap_m into the lead's rear
    assert bodies_overlap(lead, follower) is hit
    assert bodies_overlap(follower, lead) is hit


@pytest.mark.parametrize("dy_m, hit", [(LANE_WIDTH_M, False), (CAR[1] + 0.01, False), (CAR[1] - 0.1, True)])
def test_side_by_side(dy_m: float, hit: bool):
    assert bodies_overlap(east(50.0), east(50.0, dy_m)) is hit


def test_crossing_car_in_the_junction():
    ego = east(10.0)  # occupies x in [5.14, 10], y in [-0.9, 0.9]
    north_in_box = (7.0, 2.0, 0.0, *CAR)  # driving north, front at y 2: body y in [-2.86, 2]
    north_waiting = (7.0, -1.2, 0.0, *CAR)  # front 0.3 m short of the ego's side
    assert bodies_overlap(ego, north_in_box)
    assert not bodies_overlap(ego, north_waiting)


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-1e3, 1e3), y=st.floats(-1e3, 1e3), ang=st.floats(0.0, 360.0),
       dx=st.floats(-20.0, 20.0), dy=st.floats(-20.0, 20.0), ang2=st.floats(0.0, 360.0))
def test_symmetric_and_far_apart_bodies_never_overlap(x, y, ang, dx, dy, ang2):
    a, b = (x, y, ang, *CAR), (x + dx, y + dy, ang2, *CAR)
    assert bodies_overlap(a, b) == bodies_overlap(b, a)
    if (dx * dx + dy * dy) ** 0.5 > 2 * (CAR[0] ** 2 + CAR[1] ** 2) ** 0.5:
        assert not bodies_overlap(a, b)
    assert bodies_overlap(a, a)
