"""Comfort limits of automatic longitudinal control: ISO 15622:2018 (FSRA), speed dependent.

The values are the performance limits of full speed range ACC systems as commonly cited from
ISO 15622:2018 (the high-speed values hold at and above 20 m/s, the low-speed values at and
below 5 m/s, linear in between); the averaging windows are the standard's:

- deceleration: 2 s moving average <= 3.5 m/s^2 (v >= 20 m/s) ... 5.0 m/s^2 (v <= 5 m/s);
- acceleration: 2 s moving average <= 2.0 m/s^2 (v >= 20 m/s) ... 4.0 m/s^2 (v <= 5 m/s);
- negative jerk (braking building up): 1 s moving average <= 2.5 m/s^3 (v >= 20 m/s) ...
  5.0 m/s^3 (v <= 5 m/s).

They are used twice: the ACC MPC plans within a fraction of them (soft constraints, see
:mod:`ecoacc.control.mpc`), and the reliability metrics (:mod:`ecoacc.evaluation.metrics`)
check the driven trajectory against them.
"""

from __future__ import annotations

import numpy as np

ISO_LOW_SPEED_MPS = 5.0  # [m/s] the low-speed values hold at and below this speed
ISO_HIGH_SPEED_MPS = 20.0  # [m/s] the high-speed values hold at and above this speed
ISO_DECEL_MPS2 = 3.5  # [m/s^2] max average automatic deceleration (v >= 20 m/s)
ISO_DECEL_LOW_MPS2 = 5.0  # [m/s^2] ... at v <= 5 m/s
ISO_DECEL_WINDOW_S = 2.0  # [s] its averaging window
ISO_ACCEL_MPS2 = 2.0  # [m/s^2] max average acceleration (v >= 20 m/s)
ISO_ACCEL_LOW_MPS2 = 4.0  # [m/s^2] ... at v <= 5 m/s
ISO_ACCEL_WINDOW_S = 2.0  # [s]
ISO_JERK_MPS3 = 2.5  # [m/s^3] max average negative jerk (v >= 20 m/s)
ISO_JERK_LOW_MPS3 = 5.0  # [m/s^3] ... at v <= 5 m/s
ISO_JERK_WINDOW_S = 1.0  # [s]


def _blend(v_mps, low: float, high: float):
    span = ISO_HIGH_SPEED_MPS - ISO_LOW_SPEED_MPS
    w = np.clip((np.asarray(v_mps, dtype=float) - ISO_LOW_SPEED_MPS) / span, 0.0, 1.0)
    return low + w * (high - low)


def decel_limit_mps2(v_mps):
    """ISO 15622 limit of the 2 s average deceleration at speed ``v_mps`` (scalar or array) [m/s^2]."""
    return _blend(v_mps, ISO_DECEL_LOW_MPS2, ISO_DECEL_MPS2)


def accel_limit_mps2(v_mps):
    """ISO 15622 limit of the 2 s average acceleration at speed ``v_mps`` [m/s^2]."""
    return _blend(v_mps, ISO_ACCEL_LOW_MPS2, ISO_ACCEL_MPS2)


def jerk_limit_mps3(v_mps):
    """ISO 15622 limit of the 1 s average negative jerk at speed ``v_mps`` [m/s^3]."""
    return _blend(v_mps, ISO_JERK_LOW_MPS3, ISO_JERK_MPS3)
