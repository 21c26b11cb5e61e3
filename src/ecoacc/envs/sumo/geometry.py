"""Vehicle-body geometry in SUMO's plane: the check behind SUMO's junction-collision reports.

SUMO reports a vehicle by its front-bumper centre ``(x, y)`` and heading (degrees clockwise
from north); its body is the ``length`` x ``width`` rectangle behind that point.
:func:`bodies_overlap` is a separating-axis test on two such rectangles.
"""

from __future__ import annotations

import math

import numpy as np

OVERLAP_TOL_M = 1e-3  # [m] bodies overlapping by no more than this are taken as touching only


def body_corners(x: float, y: float, angle_deg: float, length: float, width: float) -> np.ndarray:
    """Corners (4, 2) of a vehicle body from SUMO's front-bumper centre and heading."""
    a = math.radians(angle_deg)
    fwd = np.array([math.sin(a), math.cos(a)])
    left = np.array([-fwd[1], fwd[0]])
    front = np.array([x, y])
    rear = front - length * fwd
    h = 0.5 * width * left
    return np.array([front + h, front - h, rear - h, rear + h])


def bodies_overlap(a: tuple[float, float, float, float, float],
                   b: tuple[float, float, float, float, float], tol_m: float = OVERLAP_TOL_M) -> bool:
    """Whether two vehicle bodies ``(x, y, angle_deg, length, width)`` (SUMO's front-bumper
    centre and heading) overlap by more than ``tol_m`` [m] (separating-axis test)."""
    ca, cb = body_corners(*a), body_corners(*b)
    for corners in (ca, cb):
        for k in range(2):
            edge = corners[k + 1] - corners[k]
            axis = np.array([-edge[1], edge[0]]) / max(float(np.hypot(*edge)), 1e-12)
            pa, pb = ca @ axis, cb @ axis
            if min(pa.max(), pb.max()) - max(pa.min(), pb.min()) <= tol_m:
                return False  # a separating axis
    return True
