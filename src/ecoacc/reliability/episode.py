"""One closed-loop episode with faults, evaluated on ground truth.

Stack: ``BuiltinCorridorEnv`` (``traffic`` ``builtin`` / ``none``) or
:class:`~ecoacc.envs.sumo.SumoCorridorEnv` (``traffic="sumo"``, closed in ``finally``: libsumo
holds one simulation per process) -> :class:`~ecoacc.reliability.faults.FaultyEnv` (corrupts the
observations, logs the truth) -> the closed loop (:func:`ecoacc.sim.loop.run_episode`) with the
control stack users run: the observation guard (:mod:`ecoacc.control.guard`) in front of the
planner and the ACC, and an ``AccController`` on a :class:`~ecoacc.reliability.faults.FaultyMpc`
(injected solver failures).

Collisions (:func:`evaluate`): a contact is a true gap <= 0 in the ground-truth log, swept
between samples (:func:`~ecoacc.reliability.metrics.swept_gaps`: an ego that passed through the
vehicle ahead within one step has hit it, whatever vehicle the next sample shows), classified
by kinematic avoidability. On SUMO the environment also logs the collisions SUMO reports for the
ego (:attr:`~ecoacc.envs.sumo.SumoCorridorEnv.ego_collisions`); one the truth log does not show
(another vehicle hit the ego: a follower, crossing traffic) is added once per contact: as
unavoidable only when a follower on the ego's lane hit it (a rear-end), otherwise as avoidable
(conservative: crossing traffic hitting an ego still in the junction, or the ego hitting
something its radar gap did not show; the run fails and gets a replay file).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.control.controller import AccController
from ecoacc.envs.factory import make_env
from ecoacc.models.kinematics import STOP_SPEED_MPS
from ecoacc.reliability.faults import FaultSpec, FaultyEnv, FaultyMpc
from ecoacc.reliability.metrics import collision_avoidable, d_min_breaches, episode_metrics, swept_gaps
from ecoacc.sim.loop import EpisodeResult, LoopOptions, run_episode
from ecoacc.sim.summary import speeding

TIME_EPS_S = 1e-6  # [s] float slack when matching step times


@dataclass(frozen=True)
class FaultyEpisode:
    """An episode and its ground-truth evaluation."""

    result: EpisodeResult
    truth: list  # FaultyEnv.truth rows
    evaluation: dict  # safety / comfort metrics, collisions classified


def run_faulty_episode(
    scenario: Scenario,
    *,
    seed: int,
    faults: FaultSpec | None = None,
    env_options=None,
    traffic: str = "builtin",
    loop_options: LoopOptions | None = None,
    guard: bool = True,
) -> FaultyEpisode:
    """Run one episode under ``faults`` and evaluate it on ground truth.

    ``traffic`` ``builtin`` / ``none``: the built-in corridor with ``env_options`` an
    :class:`~ecoacc.envs.builtin.EnvOptions`; ``sumo``:
    :class:`~ecoacc.envs.sumo.env.SumoCorridorEnv` with ``env_options`` a
    :class:`~ecoacc.envs.sumo.corridor.SumoOptions` (the scenario must fit the SUMO network)
    (:func:`~ecoacc.envs.factory.make_env`).
    """
    faults = faults or FaultSpec()
    loop_options = dataclasses.replace(loop_options or LoopOptions(), guard=guard)
    base_env = make_env(scenario, traffic, env_options)
    # the MPC's failure schedule runs on nominal time from the episode's start
    t0_s = float(getattr(env_options, "initial_t_s", 0.0) or 0.0)
    mpc = FaultyMpc(scenario, faults, seed=seed, t0_s=t0_s, enforce_deadline=loop_options.realtime)
    acc = AccController(scenario, mpc=mpc, realtime=loop_options.realtime)
    try:
        fenv = FaultyEnv(base_env, faults)
        result = run_episode(scenario, fenv, seed=seed, options=loop_options, traffic=traffic, acc=acc)
        env_collisions = list(base_env.collision_reports())
        diagnostics = dict(base_env.diagnostics())
    finally:
        base_env.close()
    evaluation = evaluate(scenario, result, fenv.truth, env_collisions=env_collisions)
    evaluation["faults_injected"] = dict(fenv.injected)
    evaluation["faults_injected"]["mpc_failures"] = mpc.injected
    evaluation["mpc_faults_applied"] = True
    evaluation["guard"] = "control stack" if guard else "none"
    if diagnostics:  # the simulator's own counts (SUMO's collision reports, insertion retries)
        evaluation["simulator"] = diagnostics
    return FaultyEpisode(result=result, truth=fenv.truth, evaluation=evaluation)


def _env_contacts(env_collisions: list[dict], gap_hits: list[dict], dt_s: float) -> list[dict]:
    """SUMO's ego collision reports not seen in the truth log, one per contact.

    A report within a step of a gap-based contact is the same contact; consecutive reports
    against the same vehicle (SUMO reports an overlap every step it lasts) are one contact.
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
            continue  # the truth log shows it (classified kinematically)
        collider = rep.get("ego_role") == "collider"
        rear_ended = not collider and bool(rep.get("same_lane"))
        if collider:
            reason = "the ego hit a vehicle the true gap did not show"
        elif rear_ended:
            reason = "a follower on the ego's lane hit the ego"
        else:
            reason = "crossing or merging traffic hit the ego (e.g. still in the junction)"
        out.append({
            "t_s": t,
            "source": "sumo",
            "avoidable": not rear_ended,
            "ego_role": rep.get("ego_role"),
            "type": rep.get("type"),
            "other": other,
            "same_lane": bool(rep.get("same_lane")),
            "s_m": float(rep.get("s_m", math.nan)),
            "v_mps": float(rep.get("v_mps", math.nan)),
            "reason": reason,
        })
    return out


def evaluate(
    scenario: Scenario, result: EpisodeResult, truth: list, *, env_collisions: list[dict] | None = None
) -> dict:
    """Safety and comfort of an episode from the ground-truth log (``truth[k+1]``: after step k).

    ``env_collisions``: the environment's own ego collision reports (SUMO's, see the module
    docstring), added where the truth log does not show them.
    """
    rows = truth[1 : len(result.trace) + 1]
    t = np.array([r.t_s for r in rows])
    s = np.array([r.s_m for r in rows])
    v = np.array([r.v_mps for r in rows])
    a = np.array([r.a_mps2 for r in rows])
    gap, vl = swept_gaps(scenario.acc.dt_s, s, [r.gap_m for r in rows], [r.lead_v_mps for r in rows])
    sources = list(result.trace.columns["source"])[: len(rows)]
    m = episode_metrics(scenario, t, v, a, gap, vl, sources)
    collisions = []
    k_prev_hit = False
    for k in range(len(rows)):
        hit = np.isfinite(gap[k]) and gap[k] <= 0.0
        if hit and not k_prev_hit:
            collisions.append({"t_s": float(t[k]), **collision_avoidable(scenario, t, s, v, gap, vl, k)})
        k_prev_hit = hit
    if env_collisions:
        collisions = sorted(collisions + _env_contacts(env_collisions, collisions, scenario.acc.dt_s),
                            key=lambda c: c["t_s"])
    summ = result.summary
    standing = v < STOP_SPEED_MPS
    longest = 0.0
    run = 0
    for st in standing:
        run = run + 1 if st else 0
        longest = max(longest, run * scenario.acc.dt_s)
    breaches = d_min_breaches(scenario, t, s, v, gap, vl)
    m.update(speeding(scenario, s, v, t))
    m.update(
        d_min_breaches=breaches,
        d_min_violations_avoidable=sum(b["avoidable"] for b in breaches),
        d_min_violations_unavoidable=sum(not b["avoidable"] for b in breaches),
        collisions=collisions,
        collisions_avoidable=sum(c["avoidable"] for c in collisions),
        collisions_unavoidable=sum(not c["avoidable"] for c in collisions),
        red_light_violations=int(summ.red_light_violations),
        red_light_violation_events=[dataclasses.asdict(e) for e in summ.red_light_violation_events],
        stranded=bool(not summ.completed),
        longest_standstill_s=float(longest),
        fallback_steps=int(summ.fallback_steps),
        control_sources=dict(summ.control_sources),
        completed=bool(summ.completed),
        travel_time_s=float(summ.travel_time_s),
        min_gap_m=(float(np.nanmin(gap)) if np.isfinite(gap).any() else None),
        final_s_m=float(s[-1]) if len(s) else math.nan,
        final_v_mps=float(v[-1]) if len(v) else math.nan,
    )
    return m
