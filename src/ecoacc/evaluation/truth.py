"""The one ground-truth evaluator: every count and figure an episode reports, from the
environment's true-state log.

:class:`TruthLog` is what the environment says really happened, step by step (its
:class:`~ecoacc.envs.base.StepInfo`, never what the sensors or the observation guard passed on):
the ego's time, position and speed at the start of the episode and after every step, the wheel
torque each step applied, the true bumper-to-bumper gap and speed of the vehicle ahead after each
step, and which link of the ACC's fallback chain commanded the step. :func:`evaluate_truth`
turns it, with the true red intervals of every signal and the simulator's own collision
reports, into :class:`GroundTruth`:

- **red-light violations**: the front bumper reaches a stop line (position ``p`` with
  ``s_k < p <= s_{k+1}``) at a time inside a true red interval ``[onset, end)``; the time is
  interpolated at the constant acceleration that joins ``(s_k, v_k)`` to ``s_{k+1}`` over the step;
- **collisions**: a true gap ``<= 0``, swept between samples
  (:func:`~ecoacc.evaluation.metrics.swept_gaps`: an ego that passed through the vehicle ahead
  within one step has hit it), one per contact, plus each simulator report the gaps do not show
  (:func:`simulator_contacts`);
- **speeding** (:func:`~ecoacc.evaluation.metrics.speeding`), **d_min breaches**
  (:func:`~ecoacc.evaluation.metrics.d_min_breaches`), **comfort exceedances**
  (:func:`~ecoacc.evaluation.metrics.episode_metrics`), each with its kinematic avoidability;
- **stops**: the speed falling from at least :data:`~ecoacc.models.kinematics.STOP_SPEED_MPS`
  to below it within a step;
- **wheel energy**: ``sum_k max(T_k / R_w (s_{k+1} - s_k), 0)``, the positive work of the applied
  torque (constant over a step).

The closed loop also keeps live counters from the environment's per-step reports
(:class:`~ecoacc.sim.summary.EpisodeMetrics`); every summary is built from this evaluation and
records where the live counters disagree with it (``counter_mismatches``), so a broken counter on
either side shows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.evaluation.metrics import (
    collision_avoidable,
    d_min_breaches,
    episode_metrics,
    speeding,
    swept_gaps,
)
from ecoacc.models.kinematics import STOP_SPEED_MPS

TIME_EPS_S = 1e-6  # [s] float slack when matching step times


@dataclass
class TruthLog:
    """The environment's ground truth of one episode (module docstring).

    Row 0 is the state at the start of the first step, row ``k >= 1`` the state after step ``k``;
    ``torque_nm[k - 1]`` and ``sources[k - 1]`` belong to step ``k``. A NaN gap / lead speed: no
    vehicle ahead (row 0: also unknown).
    """

    dt_s: float
    t_s: list[float] = field(default_factory=list)
    s_m: list[float] = field(default_factory=list)
    v_mps: list[float] = field(default_factory=list)
    gap_m: list[float] = field(default_factory=list)
    lead_v_mps: list[float] = field(default_factory=list)
    torque_nm: list[float] = field(default_factory=list)
    sources: list[str] = field(default_factory=list)

    def start(self, t_s: float, s_m: float, v_mps: float, gap_m: float = math.nan,
              lead_v_mps: float = math.nan) -> None:
        """The true state at the start of the episode (clears the log)."""
        for col in (self.t_s, self.s_m, self.v_mps, self.gap_m, self.lead_v_mps, self.torque_nm, self.sources):
            col.clear()
        self._row(t_s, s_m, v_mps, gap_m, lead_v_mps)

    def add(self, *, t_s: float, s_m: float, v_mps: float, torque_nm: float, gap_m: float | None,
            lead_v_mps: float | None, source: str) -> None:
        """The true state after a step, the torque it applied and who commanded it."""
        if not self.t_s:
            raise ValueError("TruthLog.add before TruthLog.start")
        self._row(t_s, s_m, v_mps, math.nan if gap_m is None else gap_m,
                  math.nan if lead_v_mps is None else lead_v_mps)
        self.torque_nm.append(float(torque_nm))
        self.sources.append(str(source))

    def _row(self, t, s, v, gap, lead) -> None:
        self.t_s.append(float(t))
        self.s_m.append(float(s))
        self.v_mps.append(float(v))
        self.gap_m.append(float(gap))
        self.lead_v_mps.append(float(lead))

    @property
    def steps(self) -> int:
        return len(self.torque_nm)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(getattr(self, k), dtype=float)
                for k in ("t_s", "s_m", "v_mps", "gap_m", "lead_v_mps", "torque_nm")}


@dataclass(frozen=True, kw_only=True)
class RedLightCrossing:
    """The front bumper reached a stop line while that signal was truly red."""

    signal_index: int
    t_s: float  # crossing time [s], interpolated within the step
    v_mps: float  # speed at the crossing [m/s]


@dataclass(frozen=True, kw_only=True)
class GroundTruth:
    """What really happened in an episode (module docstring for each definition)."""

    steps: int
    energy_j: float
    red_light_crossings: tuple[RedLightCrossing, ...]
    collisions: tuple[dict, ...]  # one per contact: t_s, source ("gap" / simulator), avoidability
    stops: int
    speed_limit_violations: int
    max_speed_excess_mps: float
    speed_limit_violation_events: tuple[dict, ...]
    d_min_breaches: tuple[dict, ...]
    min_gap_m: float | None  # smallest sampled true gap (None: never a vehicle ahead)
    min_swept_gap_m: float | None  # the same with contacts between samples made visible
    comfort: dict  # episode_metrics()
    longest_standstill_s: float

    @property
    def red_light_violations(self) -> int:
        return len(self.red_light_crossings)

    @property
    def d_min_violations(self) -> int:
        return len(self.d_min_breaches)


def stop_line_crossings(t_s: np.ndarray, s_m: np.ndarray, v_mps: np.ndarray, stops_m: Sequence[float],
                        dt_s: float) -> list[tuple[int, float, float]]:
    """``(signal index, time, speed)`` of every stop line the front bumper reaches: line ``p``
    with ``s_k < p <= s_{k+1}``, at the constant acceleration that joins ``(s_k, v_k)`` to
    ``s_{k+1}`` within the step (the speed at the crossing from the same motion, >= 0).

    In time order: the lines are given in increasing position and the ego never moves back.
    """
    out = []
    for i, p in enumerate(stops_m):
        for k in np.flatnonzero((s_m[:-1] < p) & (s_m[1:] >= p)):
            v0, ds, d, dt = v_mps[k], s_m[k + 1] - s_m[k], p - s_m[k], dt_s
            acc = 2.0 * (ds - v0 * dt) / (dt * dt)
            if abs(acc) < 1e-9:
                tau = d / max(v0, 1e-9)
            else:
                disc = max(v0 * v0 + 2.0 * acc * d, 0.0)
                tau = (-v0 + math.sqrt(disc)) / acc
            tau = min(max(tau, 0.0), dt)
            out.append((i, float(t_s[k] + tau), float(max(v0 + acc * tau, 0.0))))
    return out


def _in_red(t: float, windows: np.ndarray) -> bool:
    w = np.asarray(windows, dtype=float).reshape(-1, 2)
    return bool(np.any((w[:, 0] <= t) & (t < w[:, 1])))


def simulator_contacts(env_collisions: Sequence[dict], gap_hits: Sequence[dict], dt_s: float) -> list[dict]:
    """The simulator's ego collision reports that the true gaps do not show, one per contact.

    A report within a step of a gap-based contact is the same contact; consecutive reports
    against the same vehicle (SUMO reports an overlap every step it lasts) are one contact. A
    follower on the ego's lane that hit the ego is unavoidable for it; any other report (crossing
    traffic hitting an ego still in the junction, the ego hitting something its gap did not show)
    is counted as avoidable: conservative, the run fails and gets a replay file.
    """
    out = []
    last_seen: dict[str, float] = {}
    for rep in env_collisions:
        t, other = float(rep["t_s"]), str(rep.get("other", ""))
        prev = last_seen.get(other)
        last_seen[other] = t
        if prev is not None and t - prev <= dt_s + TIME_EPS_S:
            continue  # the same contact, still overlapping
        if any(abs(c["t_s"] - t) <= dt_s + TIME_EPS_S for c in gap_hits):
            continue  # the gaps show it (classified kinematically)
        collider = rep.get("ego_role") == "collider"
        rear_ended = not collider and bool(rep.get("same_lane"))
        if collider:
            reason = "the ego hit a vehicle the true gap did not show"
        elif rear_ended:
            reason = "a follower on the ego's lane hit the ego"
        else:
            reason = "crossing or merging traffic hit the ego (e.g. still in the junction)"
        out.append({
            "t_s": t, "source": "simulator", "avoidable": not rear_ended,
            "ego_role": rep.get("ego_role"), "type": rep.get("type"), "other": other,
            "same_lane": bool(rep.get("same_lane")), "s_m": float(rep.get("s_m", math.nan)),
            "v_mps": float(rep.get("v_mps", math.nan)), "reason": reason,
        })
    return out


def evaluate_truth(scenario: Scenario, log: TruthLog, red_windows: Sequence[np.ndarray], *,
                   env_collisions: Sequence[dict] = ()) -> GroundTruth:
    """Every figure of an episode from its true-state log (module docstring).

    ``red_windows[i]``: the true red intervals ``[onset, end)`` of signal ``i`` over the episode
    (:meth:`~ecoacc.envs.base.Environment.red_windows`); ``env_collisions``: the simulator's own
    ego collision reports (:meth:`~ecoacc.envs.base.Environment.collision_reports`).
    """
    if len(red_windows) != len(scenario.signals):
        raise ValueError(f"red_windows: {len(red_windows)} signals, the scenario has {len(scenario.signals)}")
    a = log.arrays()
    t, s, v, torque = a["t_s"], a["s_m"], a["v_mps"], a["torque_nm"]
    n = log.steps
    dt = log.dt_s
    r_w = scenario.vehicle.wheel_radius_m
    energy = float(np.sum(np.maximum(torque / r_w * np.nan_to_num(np.diff(s)), 0.0)))
    stops_m = [sg.position_m for sg in scenario.signals]
    reds = tuple(RedLightCrossing(signal_index=i, t_s=tc, v_mps=vc)
                 for i, tc, vc in stop_line_crossings(t, s, v, stops_m, dt) if _in_red(tc, red_windows[i]))
    # rows after each step (the states the controller produced)
    t1, s1, v1 = t[1:], s[1:], v[1:]
    gap, vl = swept_gaps(dt, s1, a["gap_m"][1:], a["lead_v_mps"][1:])
    a1 = np.diff(v) / dt
    hits = []
    prev_hit = False
    for k in range(n):
        hit = bool(np.isfinite(gap[k]) and gap[k] <= 0.0)
        if hit and not prev_hit:
            hits.append({"t_s": float(t1[k]), "row": k + 1, "source": "gap",
                         **collision_avoidable(scenario, t1, s1, v1, gap, vl, k)})
        prev_hit = hit
    collisions = sorted(hits + simulator_contacts(list(env_collisions), hits, dt), key=lambda c: c["t_s"])
    stops = int(np.sum((v[:-1] >= STOP_SPEED_MPS) & (v[1:] < STOP_SPEED_MPS)))
    spd = speeding(scenario, s1, v1, t1)
    breaches = d_min_breaches(scenario, t1, s1, v1, gap, vl)
    comfort = episode_metrics(scenario, t1, v1, a1, gap, vl, log.sources)
    raw_gap = a["gap_m"][1:]
    standing = v1 < STOP_SPEED_MPS
    longest = run = 0
    for st in standing:
        run = run + 1 if st else 0
        longest = max(longest, run)
    return GroundTruth(
        steps=n, energy_j=energy, red_light_crossings=reds, collisions=tuple(collisions), stops=stops,
        speed_limit_violations=int(spd["speed_limit_violations"]),
        max_speed_excess_mps=float(spd["max_speed_excess_mps"]),
        speed_limit_violation_events=tuple(spd["speed_limit_violation_events"]),
        d_min_breaches=tuple(breaches),
        min_gap_m=float(np.nanmin(raw_gap)) if np.isfinite(raw_gap).any() else None,
        min_swept_gap_m=float(np.nanmin(gap)) if np.isfinite(gap).any() else None,
        comfort=comfort, longest_standstill_s=float(longest * dt),
    )
