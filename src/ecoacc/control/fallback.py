"""Fallback chain of the ACC: shifted previous plan, then a deterministic braking profile.

When a solve fails, is infeasible or late (wall clock above ``AccConfig.max_solve_ms``), the
controller (``ecoacc.control.controller``) tries, in order:

1. :func:`shifted_plan_torque`: the last successful plan, advanced by the steps since it was
   computed, if it still has steps left and is *consistent*: the same stop-line context
   (signal and decision), the same lead presence, and the measured speed, lead gap and stop-line
   distance within ``plan_v_tol_mps`` / ``plan_gap_tol_m`` of what it predicted;
2. :func:`braking_torque_nm`: coast while nothing needs braking; brake at
   ``AccConfig.brake_decel_mps2`` once an obstacle is within that deceleration's stopping
   distance (plus one step of travel); harder when the required deceleration ``v^2 / (2 d)`` is
   higher, saturated at the brake limit (eq. 15). The obstacles: the stop line (when the
   decision is to stop, i.e. red, or yellow and stoppable) and the lead's worst-case stopping
   point less ``d_min`` (the virtual obstacle of ``C_f``), so the ego stays ``d_min`` behind a
   lead that brakes at up to ``lead_decel_max_mps2``.

:class:`RateLimitedLog` logs each fallback status at most once per ``log_period_s`` of sim time.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from ecoacc.config.scenario import AccConfig
from ecoacc.models.kinematics import MIN_DISTANCE_M
from ecoacc.models.vehicle import VehicleModel

REQUIRED_MARGIN = 1.1  # [-] brake this much harder than the bare required deceleration
SPEED_RECOVERY_S = 1.0  # [s] above the local limit, the braking fallback removes the excess this fast


@dataclass(frozen=True)
class StoredPlan:
    """A successful MPC plan, kept for the shifted-plan fallback."""

    t_s: float
    torque_nm: np.ndarray  # (N,)
    v_mps: np.ndarray  # (N+1,)
    d_tl_m: np.ndarray  # (N+1,)
    d_f_m: np.ndarray  # (N+1,)
    context: tuple  # (signal index, decision, lead present)


def shifted_plan_torque(
    plan: StoredPlan | None,
    *,
    t_s: float,
    dt_s: float,
    v_mps: float,
    d_tl_m: float,
    gap_m: float | None,
    context: tuple,
    acc: AccConfig,
    red_now: bool = False,
) -> tuple[float, np.ndarray, np.ndarray] | None:
    """``(torque, predicted v, predicted torque)`` of the shifted plan, or ``None`` if unusable.

    With ``red_now`` (the light ahead is red at this moment) a plan that crosses the stop line
    during the coming step is unusable: it was made for a green that has not come (actuated
    timing running late), and the braking profile takes over. So is a plan with the lead closer
    than ``d_min`` now or after the coming step (a campaign run kept comfort braking on a shifted
    plan for 3 steps after a cut-in 3.6 m ahead and fell to 2.62 m).
    """
    if plan is None:
        return None
    k = int(round((t_s - plan.t_s) / dt_s))
    if k < 1 or k >= len(plan.torque_nm) or plan.context != context:
        return None
    if not abs(v_mps - plan.v_mps[k]) <= acc.plan_v_tol_mps:
        return None
    if context[0] is not None and not abs(d_tl_m - plan.d_tl_m[k]) <= acc.plan_gap_tol_m:
        return None
    if gap_m is not None and not abs(gap_m - plan.d_f_m[k]) <= acc.plan_gap_tol_m:
        return None
    if red_now and context[0] is not None and k + 1 < len(plan.d_tl_m) and plan.d_tl_m[k + 1] < 0.0:
        return None
    if gap_m is not None and (gap_m < acc.d_min_m or (k + 1 < len(plan.d_f_m) and plan.d_f_m[k + 1] < acc.d_min_m)):
        return None  # closer than d_min (a cut-in): the braking profile restores the gap, not a comfort plan
    return float(plan.torque_nm[k]), plan.v_mps[k:].copy(), plan.torque_nm[k:].copy()


def braking_decel_mps2(
    v_mps: float,
    *,
    acc: AccConfig,
    brake_limit_mps2: float,
    stop_distance_m: float | None,
    gap_m: float | None,
    lead_speed_mps: float | None,
    speed_targets: tuple[tuple[float, float], ...] = (),
) -> float:
    """Deceleration (>= 0) of the deterministic braking profile [m/s^2].

    ``stop_distance_m``: distance to the stop line to stop before (``None``: no stop line);
    ``gap_m`` / ``lead_speed_mps``: the lead (``None``: no lead); ``speed_targets``: ``(distance,
    speed)`` of speed limits to be down to at that distance (``(0, limit here)`` included: above
    the limit, it brakes the excess off within ``SPEED_RECOVERY_S``).
    """
    v = max(v_mps, 0.0)
    overshoot = 0.5 * acc.dt_s * v  # travel of the last, partial step of a stop
    distances = []
    if stop_distance_m is not None:
        distances.append(stop_distance_m - overshoot)
    if gap_m is not None:
        vl = max(lead_speed_mps or 0.0, 0.0)
        distances.append(gap_m - acc.d_min_m + vl * vl / (2.0 * acc.lead_decel_max_mps2) - overshoot)
    limit_decel = 0.0  # what the speed limits ask for
    for d_z, v_z in speed_targets:
        if v <= v_z:
            continue
        if d_z <= MIN_DISTANCE_M:
            limit_decel = max(limit_decel, (v - v_z) / SPEED_RECOVERY_S)
        else:
            need = REQUIRED_MARGIN * (v * v - v_z * v_z) / (2.0 * d_z)
            if d_z <= (v * v - v_z * v_z) / (2.0 * acc.brake_decel_mps2) + v * acc.dt_s:
                limit_decel = max(limit_decel, need)
    limit_decel = min(limit_decel, brake_limit_mps2)
    if not distances or v <= 0.0:
        return brake_limit_mps2 if distances and v <= 0.0 else limit_decel
    d = min(distances)
    if d <= MIN_DISTANCE_M:
        return brake_limit_mps2
    required = REQUIRED_MARGIN * v * v / (2.0 * d)
    trigger = v * v / (2.0 * acc.brake_decel_mps2) + v * acc.dt_s
    if d > trigger and required < acc.brake_decel_mps2:
        return limit_decel  # coast (or hold the limit): no obstacle needs braking yet
    return float(max(min(max(required, acc.brake_decel_mps2), brake_limit_mps2), limit_decel))


def braking_torque_nm(vehicle: VehicleModel, v_mps: float, decel_mps2: float, grade_rad: float = 0.0) -> float:
    """Wheel torque [N*m] for ``-decel_mps2`` at ``v_mps`` on ``grade_rad`` (0 torque to coast),
    within ``[T_w^min, 0]`` (downhill, the same deceleration takes more brake torque)."""
    if decel_mps2 <= 0.0:
        return 0.0
    t = float(vehicle.torque_for_accel_nm(-decel_mps2, max(v_mps, 0.0), grade_rad))
    return float(np.clip(t, vehicle.config.wheel_torque_min_nm, 0.0))


class RateLimitedLog:
    """Log a line per status at most once per ``period_s`` of simulation time."""

    def __init__(self, logger: logging.Logger, period_s: float) -> None:
        self.logger = logger
        self.period_s = period_s
        self._last: dict[str, float] = {}
        self.suppressed = 0

    def reset(self) -> None:
        self._last.clear()

    def warning(self, status: str, t_s: float, msg: str, *args: object) -> bool:
        t = t_s if math.isfinite(t_s) else self._last.get(status, -math.inf) + self.period_s
        last = self._last.get(status)
        if last is not None and t - last < self.period_s:
            self.suppressed += 1
            return False
        self._last[status] = t
        self.logger.warning(msg, *args)
        return True
