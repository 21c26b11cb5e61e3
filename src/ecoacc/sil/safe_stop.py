"""The vehicle interface's controlled stop: what it commands when the ACC's commands stop.

When the watchdog fires (no valid command frame for :data:`WATCHDOG_S` of simulation time, a
bus-off, a dead ACC) the vehicle interface brings the car to a standstill on its own, with what
it can see itself (ego state, radar, SPaT): :func:`safe_stop_accel` gives the deceleration of
each step.

- **Comfort first.** The target is :data:`COMFORT_DECEL_MPS2`, reached with a jerk of at most
  :data:`COMFORT_JERK_MPS3`: well inside the ISO 15622 limits of :mod:`ecoacc.models.comfort`
  (3.5-5 m/s^2 average deceleration, 2.5-5 m/s^3 jerk).
- **No red light.** When the comfort stop would end past the next stop line, the car either
  goes through (the signal is green or yellow and the car, holding its speed, crosses the line
  :data:`CROSS_MARGIN_S` before red) or stops before the line with the deceleration that takes
  (an emergency when that is above the comfort value, up to the vehicle's braking limit).
- **No collision.** The deceleration is at least what stops the car :data:`STOP_GAP_M` behind a
  lead that would brake to a stop at :data:`LEAD_DECEL_MPS2`.

The decision is per step; ``go`` is latched per signal (a car that decided to go through does
not brake in the junction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

COMFORT_DECEL_MPS2 = 2.0  # [m/s^2] the controlled stop's deceleration
COMFORT_JERK_MPS3 = 2.0  # [m/s^3] the controlled stop's rate of braking build-up
CROSS_MARGIN_S = 0.5  # [s] a "go" crosses the stop line at least this long before red
STOP_LINE_MARGIN_M = 1.0  # [m] a "stop" ends this far before the stop line
STOP_GAP_M = 2.0  # [m] ... or this far behind the stopped lead
LEAD_DECEL_MPS2 = 6.0  # [m/s^2] the lead's assumed hardest braking
STANDSTILL_MPS = 0.05  # [m/s] below this the car is braked to a standstill and held (stop request)


@dataclass(frozen=True)
class StopInput:
    """What the vehicle interface sees at one step of a controlled stop."""

    v_mps: float  # ego speed
    a_prev_mps2: float  # the acceleration commanded at the previous step
    dt_s: float  # the step [s]
    max_decel_mps2: float  # the vehicle's braking limit (positive magnitude)
    stop_line_m: float | None = None  # distance from the front bumper to the next stop line (None: none ahead)
    phase: str | None = None  # its phase: green, yellow, red
    time_to_red_s: float | None = None  # time until red begins (0 when red; None: unknown)
    gap_m: float | None = None  # radar gap to the lead (None: no lead)
    lead_v_mps: float = 0.0


@dataclass(frozen=True)
class StopCommand:
    accel_mps2: float  # the command [m/s^2] (<= 0)
    decision: str  # "comfort", "go", "stop_line", "lead", "hold"
    emergency: bool  # above the comfort deceleration


def _decel_to_stop_within(v_mps: float, d_m: float) -> float:
    """The constant deceleration [m/s^2] that stops from ``v_mps`` within ``d_m``."""
    if v_mps <= 0.0:
        return 0.0
    return v_mps * v_mps / (2.0 * max(d_m, 0.1))


def safe_stop_accel(x: StopInput, *, going: bool = False) -> StopCommand:
    """The controlled stop's command at one step (module docstring); ``going``: a "go" was
    decided at this signal before."""
    v = max(x.v_mps, 0.0)
    if v <= STANDSTILL_MPS:  # hold: brake on to the standstill, and keep it there
        return StopCommand(-COMFORT_DECEL_MPS2, "hold", False)
    # the comfort stop, with the jerk ramp from the previous command: its distance (ramp then constant)
    ramp_s = max(0.0, (COMFORT_DECEL_MPS2 + min(x.a_prev_mps2, 0.0)) / COMFORT_JERK_MPS3)
    d_comfort = v * ramp_s + v * v / (2.0 * COMFORT_DECEL_MPS2)  # the ramp at full speed: an upper bound
    need, decision = COMFORT_DECEL_MPS2, "comfort"
    d_line = x.stop_line_m
    if d_line is not None and d_line >= 0.0 and d_comfort + STOP_LINE_MARGIN_M > d_line:
        can_go = x.phase in ("green", "yellow") and x.time_to_red_s is not None and (
            d_line / v <= x.time_to_red_s - CROSS_MARGIN_S)
        if going or can_go:
            need, decision = 0.0, "go"
        else:
            need, decision = max(COMFORT_DECEL_MPS2, _decel_to_stop_within(v, d_line - STOP_LINE_MARGIN_M)), "stop_line"
    if x.gap_m is not None:
        lead_stop = max(x.lead_v_mps, 0.0) ** 2 / (2.0 * LEAD_DECEL_MPS2)
        a_lead = _decel_to_stop_within(v, x.gap_m + lead_stop - STOP_GAP_M)
        if a_lead > need and (decision != "go" or a_lead > COMFORT_DECEL_MPS2):
            need, decision = a_lead, "lead"
    need = min(need, x.max_decel_mps2)
    emergency = need > COMFORT_DECEL_MPS2 + 1e-9
    target = -need
    if decision == "go":  # hold the speed through the junction (the check above assumed it)
        return StopCommand(0.0, decision, False)
    if not emergency:  # comfort: ramp the braking in at the comfort jerk
        target = max(target, x.a_prev_mps2 - COMFORT_JERK_MPS3 * x.dt_s) if target < x.a_prev_mps2 else target
    if not math.isfinite(target):
        target = -x.max_decel_mps2
    return StopCommand(min(target, 0.0), decision, emergency)
