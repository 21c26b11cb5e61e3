"""Ground-truth safety and comfort metrics of one episode, and kinematic avoidability (the
building blocks of :func:`ecoacc.evaluation.truth.evaluate_truth`).

Speeding: a stretch of steps above the local limit (speed zones included) by more than
``SPEEDING_TOL_MPS``. A ``d_min`` breach: a stretch of the true gap below
``acc.d_min_m (1 - D_MIN_TOL)``, a collision excluded.

Comfort: the ISO 15622:2018 FSRA limits of :mod:`ecoacc.models.comfort` (2 s average
deceleration and acceleration, 1 s average negative jerk, speed dependent), evaluated at the
speed of each step. The absolute jerk (both signs, against the negative-jerk limit) is reported
too, for information.

``COMFORT_TOL`` absorbs the round-off of a controller that drives exactly at a limit.

An exceedance counts only **outside emergency braking**: steps where the ACC's deterministic
braking fallback acted (``source == "braking"``, logged by the controller), or where the
situation itself required more than ``ISO_DECEL_MPS2`` (ground truth: the deceleration that
keeps ``acc.d_min_m`` behind the lead, ``(v - v_L)^2 / (2 (gap - d_min))`` at the lead's
speed and, while the lead brakes (its true deceleration ``a_L`` over ``LEAD_DECEL_WINDOW_S``
above ``LEAD_BRAKING_MPS2``), ``v^2 / (2 (gap - d_min + v_L^2 / (2 a_L)))`` if it brakes on
to a stop), or hard braking in
the first ``INITIAL_TRANSIENT_S`` (a random initial state), dilated by ``EMERGENCY_WINDOW_PAD_S`` on
either side.

Kinematic avoidability of a collision (:func:`collision_avoidable`): from the moment the
vehicle that was hit became the vehicle ahead, could the ego have avoided it by braking at the
brake limit after one control step (``dt_s``) of reaction, against that vehicle's actual
recorded trajectory (extrapolated at its last speed and deceleration after the impact)?
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.models.comfort import (
    ISO_ACCEL_WINDOW_S,
    ISO_DECEL_MPS2,
    ISO_DECEL_WINDOW_S,
    ISO_JERK_WINDOW_S,
    accel_limit_mps2,
    decel_limit_mps2,
    jerk_limit_mps3,
)
from ecoacc.models.kinematics import LEAD_BRAKING_MPS2, LEAD_DECEL_WINDOW_S, MIN_ROOM_M, NEW_LEAD_JUMP_M

SPEEDING_TOL_MPS = 0.5  # [m/s] driving above the local limit by more than this is speeding
D_MIN_TOL = 0.1  # [-] a true gap below d_min (1 - this) is a d_min breach
COMFORT_TOL = 0.02  # [-] relative tolerance on the comfort limits (round-off at a limit)
EMERGENCY_WINDOW_PAD_S = 2.0  # [s] an emergency window extends this far before and after
TIME_GAP_MIN_SPEED_MPS = 1.0  # [m/s] the time gap is evaluated above this ego speed
INITIAL_TRANSIENT_S = 2.0  # [s] a random initial state (speed drawn apart from the traffic and signals
# ahead) may need hard braking at once: the first seconds count as emergency when they brake


def speeding(scenario: Scenario, s_m: Sequence[float], v_mps: Sequence[float],
             t_s: Sequence[float] | None = None) -> dict:
    """Speeding on ground truth: the speed above the local limit at the front bumper.

    A violation is a stretch of steps whose speed exceeds the limit there (speed zones included)
    by more than ``SPEEDING_TOL_MPS``; ``max_speed_excess_mps`` is the largest excess (0 if the car
    never drove above the limit).
    """
    s, v = np.asarray(s_m, dtype=float), np.asarray(v_mps, dtype=float)
    road = scenario.road
    ok = np.isfinite(s) & np.isfinite(v)
    limit = np.array([road.speed_limit_at(min(max(x, 0.0), road.length_m)) if f else np.inf
                      for x, f in zip(s, ok, strict=True)])
    excess = np.where(ok, v - limit, -np.inf)
    over = excess > SPEEDING_TOL_MPS
    starts = np.flatnonzero(over & ~np.concatenate(([False], over[:-1])))
    events = [{"t_s": float(t_s[k]) if t_s is not None else None, "s_m": float(s[k]),
               "v_mps": float(v[k]), "limit_mps": float(limit[k])} for k in starts]
    return {
        "speed_limit_violations": len(starts),
        "speed_limit_violation_events": events,
        "speeding_steps": int(over.sum()),
        "max_speed_excess_mps": float(max(np.max(excess), 0.0)) if len(excess) else 0.0,
    }


def brake_limit_mps2(scenario: Scenario) -> float:
    """The deceleration the brakes deliver at the wheel-torque limit (resistances ignored)."""
    v = scenario.vehicle
    return -v.wheel_torque_min_nm / (v.mass_kg * v.wheel_radius_m)


def lead_decel_mps2(gap_m: np.ndarray, lead_v_mps: np.ndarray, dt_s: float) -> np.ndarray:
    """Per step, the deceleration (>= 0) of the vehicle ahead over the last ``LEAD_DECEL_WINDOW_S``
    (0 where there is none, or it became the vehicle ahead within the window)."""
    n = max(1, int(round(LEAD_DECEL_WINDOW_S / dt_s)))
    gap, vl = np.asarray(gap_m, dtype=float), np.asarray(lead_v_mps, dtype=float)
    out = np.zeros(len(vl))
    if len(vl) <= n:
        return out
    new = np.ones(len(vl), dtype=bool)  # a new vehicle ahead (or none) at this step
    new[1:] = ~(np.isfinite(gap[1:]) & np.isfinite(gap[:-1]) & (np.abs(np.diff(gap)) <= NEW_LEAD_JUMP_M))
    last_new = np.maximum.accumulate(np.where(new, np.arange(len(vl)), 0))
    k = np.arange(n, len(vl))
    same = (last_new[k] <= k - n) & np.isfinite(vl[k]) & np.isfinite(vl[k - n])
    with np.errstate(invalid="ignore"):
        out[k] = np.where(same, np.maximum(-(vl[k] - vl[k - n]) / (n * dt_s), 0.0), 0.0)
    return out


def _moving_average(x: np.ndarray, n: int) -> np.ndarray:
    if len(x) == 0:
        return x
    n = max(1, min(n, len(x)))
    c = np.cumsum(np.insert(x, 0, 0.0))
    out = np.empty_like(x)
    out[n - 1 :] = (c[n:] - c[:-n]) / n
    for k in range(n - 1):
        out[k] = c[k + 1] / (k + 1)
    return out


def episode_metrics(
    scenario: Scenario,
    t_s: Sequence[float],
    v_mps: Sequence[float],
    a_mps2: Sequence[float],
    gap_m: Sequence[float],
    lead_v_mps: Sequence[float],
    sources: Sequence[str],
) -> dict:
    """Comfort and gap metrics from per-step ground truth (``sources[k]``: the ACC source of step k).

    Arrays are per step (the state after the step); NaN gap / lead speed: no vehicle ahead.
    """
    dt = scenario.acc.dt_s
    t, v, a = (np.asarray(x, dtype=float) for x in (t_s, v_mps, a_mps2))
    gap, vl = np.asarray(gap_m, dtype=float), np.asarray(lead_v_mps, dtype=float)
    n = len(t)
    if n == 0:
        return {
            "comfort_exceedance": False,
            "comfort_exceedance_steps": 0,
            "comfort_detail": {},
            "min_time_gap_s": None,
            "emergency_steps": 0,
            "peak_decel_mps2": 0.0,
            "max_abs_jerk_1s_mps3": 0.0,
        }
    d_min = scenario.acc.d_min_m
    a_lead = lead_decel_mps2(gap, vl, dt)
    with np.errstate(invalid="ignore", divide="ignore"):
        closing = np.where(np.isfinite(gap) & np.isfinite(vl), np.maximum(v - vl, 0.0), 0.0)
        room = np.maximum(np.nan_to_num(gap, nan=np.inf) - d_min, MIN_ROOM_M)
        required = closing**2 / (2.0 * room)
        braking = (a_lead > LEAD_BRAKING_MPS2) & np.isfinite(gap) & np.isfinite(vl)
        lead_stop = np.nan_to_num(vl) ** 2 / (2.0 * np.maximum(a_lead, LEAD_BRAKING_MPS2))
        stop_room = room + np.where(braking, lead_stop, 0.0)
        required = np.maximum(required, np.where(braking, v * v / (2.0 * np.maximum(stop_room, MIN_ROOM_M)), 0.0))
    src = np.asarray(list(sources) + [""] * max(0, n - len(sources)))[:n]
    emergency = (src == "braking") | (required > ISO_DECEL_MPS2)
    initial = (t - t[0]) < INITIAL_TRANSIENT_S
    emergency |= initial & (a < -ISO_DECEL_MPS2)
    hold = int(round(EMERGENCY_WINDOW_PAD_S / dt))
    if emergency.any() and hold > 0:
        # dilation by hold steps each side ("full" then the centre: "same" is max(len) long, and
        # an episode shorter than the window, a 40 m road, got the window's length)
        emergency = np.convolve(emergency.astype(float), np.ones(2 * hold + 1), mode="full")[hold : hold + n] > 0.0
    dec2 = _moving_average(a, int(round(ISO_DECEL_WINDOW_S / dt)))
    acc2 = _moving_average(a, int(round(ISO_ACCEL_WINDOW_S / dt)))
    jerk = np.diff(a, prepend=a[0]) / dt
    jerk1 = _moving_average(jerk, int(round(ISO_JERK_WINDOW_S / dt)))
    abs_jerk1 = _moving_average(np.abs(jerk), int(round(ISO_JERK_WINDOW_S / dt)))
    tol = 1.0 + COMFORT_TOL
    lim_dec = tol * decel_limit_mps2(v)
    lim_acc = tol * accel_limit_mps2(v)
    lim_jerk = tol * jerk_limit_mps3(v)
    flags = {
        "decel": (dec2 < -lim_dec) & ~emergency,
        "accel": (acc2 > lim_acc) & ~emergency,
        "jerk": (jerk1 < -lim_jerk) & ~emergency,
    }
    any_flag = flags["decel"] | flags["accel"] | flags["jerk"]
    detail = {}
    for name, f in flags.items():
        if f.any():
            k = int(np.flatnonzero(f)[0])
            value, lim = {
                "decel": (-dec2[k], lim_dec[k]),
                "accel": (acc2[k], lim_acc[k]),
                "jerk": (-jerk1[k], lim_jerk[k]),
            }[name]
            detail[name] = {
                "steps": int(f.sum()),
                "first_t_s": float(t[k]),
                "value": float(value),
                "limit": float(lim / tol),
                "v_mps": float(v[k]),
            }
    moving = (v > TIME_GAP_MIN_SPEED_MPS) & np.isfinite(gap)
    tg = gap[moving] / v[moving] if moving.any() else np.zeros(0)
    return {
        "comfort_exceedance": bool(any_flag.any()),
        "comfort_exceedance_steps": int(any_flag.sum()),
        "comfort_detail": detail,
        "abs_jerk_exceedance_steps": int(((abs_jerk1 > lim_jerk) & ~emergency).sum()),
        "min_time_gap_s": float(tg.min()) if tg.size else None,
        "emergency_steps": int(emergency.sum()),
        "peak_decel_mps2": float(max(-a.min(), 0.0)),
        "max_abs_jerk_1s_mps3": float(abs_jerk1.max()),
    }


LEAD_ACCEL_BOUND_MPS2 = 4.0  # [m/s^2] no lead gains more than this within a step (swept contacts)


def swept_gaps(dt_s: float, s_m, gap_m, lead_v_mps) -> tuple[np.ndarray, np.ndarray]:
    """The true gaps with contacts *between* samples made visible: where the vehicle ahead at row
    ``k-1`` (gap ``g > 0``, speed ``vl``) cannot have got farther than ``g + vl dt + A dt^2/2`` and
    the ego moved more than that, the ego passed through it within the step; row ``k`` then gets
    that (negative) swept gap and that vehicle's speed, whatever vehicle the sample shows next.

    Returns ``(gap, lead_v)`` as arrays (copies; unchanged where nothing tunnelled).
    """
    s = np.asarray(s_m, dtype=float)
    gap = np.array(gap_m, dtype=float)
    vl = np.array(lead_v_mps, dtype=float)
    for k in range(1, len(gap)):
        g0, v0 = gap[k - 1], vl[k - 1]
        if not (np.isfinite(g0) and g0 > 0.0):
            continue
        reach = g0 + max(v0 if np.isfinite(v0) else 0.0, 0.0) * dt_s + 0.5 * LEAD_ACCEL_BOUND_MPS2 * dt_s**2
        swept = reach - (s[k] - s[k - 1])
        if swept < 0.0 and not (np.isfinite(gap[k]) and gap[k] <= swept + NEW_LEAD_JUMP_M):
            gap[k], vl[k] = swept, v0
    return gap, vl


def d_min_breaches(scenario: Scenario, t_s, s_m, v_mps, gap_m, lead_v_mps) -> list[dict]:
    """Stretches of the true gap below ``d_min (1 - D_MIN_TOL)`` (a collision excluded), each
    classified by kinematic avoidability (:func:`collision_avoidable` with that threshold): could
    braking at the brake limit one step after this lead became the vehicle ahead have kept the
    gap above it?"""
    gap = np.asarray(gap_m, dtype=float)
    floor = scenario.acc.d_min_m * (1.0 - D_MIN_TOL)
    below = np.isfinite(gap) & (gap < floor) & (gap > 0.0)
    out = []
    for k in np.flatnonzero(below & ~np.concatenate(([False], below[:-1]))):
        out.append({"t_s": float(t_s[k]), "gap_m": float(gap[k]), "floor_m": floor,
                    **collision_avoidable(scenario, t_s, s_m, v_mps, gap_m, lead_v_mps, int(k),
                                          threshold_m=floor)})
    return out


def collision_avoidable(
    scenario: Scenario,
    t_s: Sequence[float],
    s_m: Sequence[float],
    v_mps: Sequence[float],
    gap_m: Sequence[float],
    lead_v_mps: Sequence[float],
    k_hit: int,
    *,
    threshold_m: float = 0.0,
) -> dict:
    """Was the collision at row ``k_hit`` (gap <= 0) kinematically avoidable? (module docstring)

    With ``threshold_m`` > 0, whether the gap could have been kept above that (a ``d_min``
    breach). Returns ``{"avoidable", "acquired_t_s", "gap_at_acquisition_m",
    "min_gap_max_braking_m", "impact_speed_mps"}``.
    """
    dt = scenario.acc.dt_s
    t, s, v = (np.asarray(x, dtype=float) for x in (t_s, s_m, v_mps))
    gap, vl = np.asarray(gap_m, dtype=float), np.asarray(lead_v_mps, dtype=float)
    k0 = k_hit
    while (
        k0 > 0
        and np.isfinite(gap[k0 - 1])
        and gap[k0 - 1] - gap[k0] <= NEW_LEAD_JUMP_M + abs(v[k0] - vl[k0]) * dt
        and gap[k0] - gap[k0 - 1] <= NEW_LEAD_JUMP_M
    ):
        k0 -= 1
    x_lead = s[k0 : k_hit + 1] + gap[k0 : k_hit + 1]
    v_lead = vl[k0 : k_hit + 1]
    a_last = (v_lead[-1] - v_lead[-2]) / dt if len(v_lead) > 1 else 0.0
    a_last = min(a_last, 0.0)
    b = brake_limit_mps2(scenario)
    v0, x0 = float(v[k0]), float(s[k0])
    t_stop = dt + v0 / b
    n_total = max(len(x_lead), int(math.ceil(t_stop / dt)) + 2)
    xl, vlx = float(x_lead[-1]), float(max(v_lead[-1], 0.0))
    lead_x = list(x_lead)
    for _ in range(n_total - len(x_lead)):
        v_next = max(vlx + a_last * dt, 0.0)
        # exact at constant deceleration, also in the step it stops in (v^2 / 2|a|, not the
        # trapezoid, which would let it travel on for the rest of the step)
        xl += vlx * vlx / (-2.0 * a_last) if v_next == 0.0 and a_last < 0.0 else 0.5 * (vlx + v_next) * dt
        vlx = v_next
        lead_x.append(xl)
    tau = np.arange(n_total) * dt
    braking_t = np.maximum(tau - dt, 0.0)
    t_b = np.minimum(braking_t, v0 / b)
    ego_x = x0 + v0 * np.minimum(tau, dt) + v0 * t_b - 0.5 * b * t_b**2
    min_gap = float(np.min(np.asarray(lead_x) - ego_x))
    impact = float(max(v[k_hit] - (vl[k_hit] if np.isfinite(vl[k_hit]) else 0.0), 0.0))
    return {
        "avoidable": bool(min_gap > threshold_m),
        "acquired_t_s": float(t[k0]),
        "gap_at_acquisition_m": float(gap[k0]),
        "min_gap_max_braking_m": min_gap,
        "impact_speed_mps": impact,
    }


def stop_or_clear(
    v_mps: float,
    distance_m: float,
    yellow_s: float,
    *,
    brake_mps2: float,
    reaction_s: float,
    accel_mps2: float,
    v_max_mps: float,
) -> dict:
    """At a yellow onset ``distance_m`` before the line at ``v_mps``: can the ego stop before the
    line (brake limit after ``reaction_s``), or cross it before red (accelerating at
    ``accel_mps2`` up to ``v_max_mps``)? A red-light violation is avoidable if either holds."""
    stop_d = v_mps * reaction_s + v_mps**2 / (2.0 * brake_mps2)
    t_acc = max(v_max_mps - v_mps, 0.0) / accel_mps2
    if t_acc >= yellow_s:
        reach = v_mps * yellow_s + 0.5 * accel_mps2 * yellow_s**2
    else:
        reach = v_mps * t_acc + 0.5 * accel_mps2 * t_acc**2 + v_max_mps * (yellow_s - t_acc)
    return {
        "can_stop": bool(stop_d <= distance_m),
        "can_clear": bool(reach > distance_m),
        "stopping_distance_m": stop_d,
        "clear_reach_m": reach,
    }


def lead_profile_avoidable(
    *,
    ego_v_mps: float,
    gap_m: float,
    lead_v_mps: float,
    lead_decel_mps2: float,
    brake_mps2: float,
    reaction_s: float,
    horizon_s: float = 60.0,
    dt_s: float = 0.01,
) -> dict:
    """A priori: ego at ``ego_v_mps``, ``gap_m`` behind a lead at ``lead_v_mps`` that brakes at
    ``lead_decel_mps2`` (0: constant speed) from now to a stop; the ego brakes at ``brake_mps2``
    after ``reaction_s``. ``{"avoidable", "min_gap_m", "impact_speed_mps"}``."""
    n = int(horizon_s / dt_s)
    tau = np.arange(n) * dt_s
    if lead_decel_mps2 > 0.0:
        tl = np.minimum(tau, lead_v_mps / lead_decel_mps2)
        xl = gap_m + lead_v_mps * tl - 0.5 * lead_decel_mps2 * tl**2
        vlt = np.maximum(lead_v_mps - lead_decel_mps2 * tau, 0.0)
    else:
        xl = gap_m + lead_v_mps * tau
        vlt = np.full(n, lead_v_mps)
    tb = np.clip(tau - reaction_s, 0.0, ego_v_mps / brake_mps2)
    xe = ego_v_mps * np.minimum(tau, reaction_s) + ego_v_mps * tb - 0.5 * brake_mps2 * tb**2
    ve = np.where(tau < reaction_s, ego_v_mps, np.maximum(ego_v_mps - brake_mps2 * (tau - reaction_s), 0.0))
    g = xl - xe
    hit = np.flatnonzero(g <= 0.0)
    impact = float(max(ve[hit[0]] - vlt[hit[0]], 0.0)) if hit.size else 0.0
    return {"avoidable": bool(not hit.size), "min_gap_m": float(g.min()), "impact_speed_mps": impact}
