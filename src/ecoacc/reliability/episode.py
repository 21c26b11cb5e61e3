"""One closed-loop episode with faults, evaluated on ground truth.

Stack: ``BuiltinCorridorEnv`` (``traffic`` ``builtin`` / ``none``) or
:class:`~ecoacc.envs.sumo.SumoCorridorEnv` (``traffic="sumo"``, closed in ``finally``: libsumo
holds one simulation per process) -> :class:`~ecoacc.reliability.faults.FaultyEnv` (corrupts the
observations, logs the truth) -> the closed loop (:func:`ecoacc.sim.loop.run_episode`) with the
control stack users run: the observation guard (:mod:`ecoacc.control.guard`) in front of the
planner and the ACC, and an ``AccController`` on a :class:`~ecoacc.reliability.faults.FaultyMpc`
(injected solver failures).

Every figure (:func:`evaluate`) is the ground-truth evaluator's
(:func:`ecoacc.evaluation.truth.evaluate_truth`, run by the closed loop on the environment's
true-state log): collisions swept between samples and classified by kinematic avoidability,
SUMO's own ego collision reports added where the gaps do not show them
(:func:`~ecoacc.evaluation.truth.simulator_contacts`), red-light crossings against the true red
intervals, speeding, ``d_min`` breaches and ISO 15622 comfort.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ecoacc.config.scenario import Scenario
from ecoacc.control.controller import AccController
from ecoacc.envs.factory import make_env
from ecoacc.reliability.faults import FaultSpec, FaultyEnv, FaultyMpc
from ecoacc.sim.loop import EpisodeResult, LoopOptions, run_episode


@dataclass(frozen=True)
class FaultyEpisode:
    """An episode and its ground-truth evaluation."""

    result: EpisodeResult
    truth: list  # FaultyEnv.truth rows
    evaluation: dict  # safety / comfort metrics, collisions classified
    scenario: Scenario | None = None  # the scenario the controllers ran on (a replay's learned queue delays included)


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
        diagnostics = dict(base_env.diagnostics())
    finally:
        base_env.close()
    evaluation = evaluate(result)
    evaluation["faults_injected"] = dict(fenv.injected)
    evaluation["faults_injected"]["mpc_failures"] = mpc.injected
    evaluation["mpc_faults_applied"] = True
    evaluation["guard"] = "control stack" if guard else "none"
    if diagnostics:  # the simulator's own counts (SUMO's collision reports, insertion retries)
        evaluation["simulator"] = diagnostics
    return FaultyEpisode(result=result, truth=fenv.truth, evaluation=evaluation, scenario=scenario)


def evaluate(result: EpisodeResult) -> dict:
    """Safety and comfort of an episode: the ground-truth evaluator's figures
    (:attr:`EpisodeResult.evaluation`, :func:`~ecoacc.evaluation.truth.evaluate_truth` on the
    environment's true-state log), as the campaign's record."""
    ev = result.evaluation
    if ev is None:
        raise ValueError("evaluate: the episode has no ground-truth evaluation")
    summ = result.summary
    truth = result.truth
    m = dict(ev.comfort)
    breaches = list(ev.d_min_breaches)
    collisions = list(ev.collisions)
    m.update(
        speed_limit_violations=ev.speed_limit_violations,
        speed_limit_violation_events=list(ev.speed_limit_violation_events),
        max_speed_excess_mps=ev.max_speed_excess_mps,
        d_min_breaches=breaches,
        d_min_violations_avoidable=sum(b["avoidable"] for b in breaches),
        d_min_violations_unavoidable=sum(not b["avoidable"] for b in breaches),
        collisions=collisions,
        collisions_avoidable=sum(c["avoidable"] for c in collisions),
        collisions_unavoidable=sum(not c["avoidable"] for c in collisions),
        red_light_violations=ev.red_light_violations,
        red_light_violation_events=[dataclasses.asdict(e) for e in ev.red_light_crossings],
        stranded=bool(not summ.completed),
        longest_standstill_s=ev.longest_standstill_s,
        fallback_steps=int(summ.fallback_steps),
        control_sources=dict(summ.control_sources),
        completed=bool(summ.completed),
        travel_time_s=float(summ.travel_time_s),
        min_gap_m=ev.min_swept_gap_m,
        final_s_m=float(truth.s_m[-1]) if truth is not None and ev.steps else math.nan,
        final_v_mps=float(truth.v_mps[-1]) if truth is not None and ev.steps else math.nan,
        counter_mismatches=dict(summ.counter_mismatches),
    )
    return m
