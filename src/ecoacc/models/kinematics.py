"""Longitudinal kinematics shared by the controllers and the ground-truth metrics.

Constant-deceleration stopping (the closed forms behind the ACC's stop/go and emergency
decisions, the braking fallback and the evaluation of a trajectory), and the definitions of
what a stop and a braking lead are. One definition each, so that the controller and the
evaluator cannot disagree about what they mean.
"""

from __future__ import annotations

MIN_DISTANCE_M = 0.05  # [m] floor of the distance to a stop point in a required-deceleration quotient
MIN_ROOM_M = 0.1  # [m] floor of the room behind a lead in a required-deceleration quotient
STOP_SPEED_MPS = 0.1  # [m/s] a vehicle below this speed is standing (a stop, a standstill)
LEAD_BRAKING_MPS2 = 0.5  # [m/s^2] a lead decelerating more than this is braking
LEAD_DECEL_WINDOW_S = 0.6  # [s] a lead's deceleration is estimated over this window
NEW_LEAD_JUMP_M = 2.0  # [m] a gap that jumps by more than this (beyond the motion) is a new lead


def required_decel_mps2(v_mps: float, distance_m: float) -> float:
    """``v^2 / (2 d)``: the constant deceleration that stops within ``distance_m`` [m/s^2]."""
    return v_mps * v_mps / (2.0 * max(distance_m, MIN_DISTANCE_M))
