"""The ECO-ACC closed loop (paper Fig. 1 and §III-B), in one place.

Every ``acc.dt_s`` (200 ms), against one environment:

1. the environment's observation passes the **observation guard**
   (:mod:`ecoacc.control.guard`), the first stage of the control stack of every controller;
2. the **reference controller** (:mod:`ecoacc.sim.controllers`, chosen once by name) gives the
   speed reference over the MPC horizon: for ECO-ACC the eco-driving task
   (:mod:`ecoacc.sim.eco_task`) keeps the DP policy up to date and the reference is that policy
   forward-simulated; for ACC-only it is the speed limit;
3. the **ACC** (:class:`~ecoacc.control.controller.AccController`: MPC + fallbacks) computes the
   wheel torque, which the environment applies;
4. the step is recorded on the environment's ground truth (:mod:`ecoacc.sim.summary`); at the
   end every figure of the summary comes from the ground-truth evaluator
   (:func:`ecoacc.evaluation.truth.evaluate_truth`) on the environment's true-state log.

``LoopOptions(realtime=True)`` runs the eco-driving task in a worker thread (the numba kernels
release the GIL) on its own planner (double-buffered, so a query never waits for a solve), paces
the loop to the wall clock (scaled by ``time_scale``) and counts deadline misses of the 200 ms
task. Otherwise the loop is deterministic in simulated time: fully determined by the scenario,
the environment's options and the seed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ecoacc.choices import CONTROLLERS
from ecoacc.config.scenario import Scenario
from ecoacc.control.controller import AccController
from ecoacc.control.guard import ObservationGuard
from ecoacc.envs.base import Environment, surrounding_vehicles
from ecoacc.errors import ConfigError
from ecoacc.evaluation.truth import GroundTruth, TruthLog
from ecoacc.models.observation import Observation, SpatMessage, ego_state_problem
from ecoacc.planning.dp import PlanResult
from ecoacc.sim.controllers import make_controller
from ecoacc.sim.eco_task import EcoTaskSettings
from ecoacc.sim.summary import EpisodeRecorder, EpisodeSummary, SurroundingTrace, Trace

PROGRESS_PERIOD_S = 10.0  # [s] simulated time between progress calls
TIME_TOL_S = 1e-9  # [s] float slack on the time limit


@dataclass(frozen=True, kw_only=True)
class LoopOptions:
    """How to run one closed-loop episode."""

    controller: str = "eco-acc"  # one of CONTROLLERS
    lam: float | None = None  # overrides eco.lambda
    reliability: float | None = None  # overrides eco.reliability
    realtime: bool = False  # concurrent planner, wall-clock pacing
    time_scale: float = 1.0  # realtime only: simulated seconds per wall second
    max_time_s: float | None = None  # default eco.max_travel_time_s
    guard: bool = True  # the observation guard in front of planner and ACC (off: ablation studies only)
    # the other vehicles on the ego's lane are sampled this often for the figures [s] (None: never)
    surrounding_period_s: float | None = 1.0

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise ConfigError("controller", self.controller, "one of " + ", ".join(CONTROLLERS))
        if self.lam is not None and not (0.0 <= self.lam <= 1000.0):
            raise ConfigError("lambda", self.lam, "a number in [0, 1000]")
        if self.reliability is not None and not (0.0 <= self.reliability <= 1.0):
            raise ConfigError("reliability", self.reliability, "a number in [0, 1]")
        if not (self.time_scale > 0.0 and math.isfinite(self.time_scale)):
            raise ConfigError("time_scale", self.time_scale, "a number > 0")
        p = self.surrounding_period_s
        if p is not None and not (p > 0.0 and math.isfinite(p)):
            raise ConfigError("surrounding_period_s", p, "a number > 0 [s], or None")


@dataclass(frozen=True)
class EpisodeResult:
    """Outcome of :func:`run_episode`: the summary (summary.json), the trace and the plans."""

    summary: EpisodeSummary
    trace: Trace
    initial_plan: PlanResult | None
    red_windows: tuple[np.ndarray, ...]  # true red periods per signal over the episode
    truth: TruthLog | None = None  # the environment's true-state log
    evaluation: GroundTruth | None = None  # every ground-truth figure (evaluate_truth on truth)
    # what the ego's radio received, before the guard: (t_s, messages) per step (spat.jsonl)
    spat: tuple[tuple[float, tuple[SpatMessage, ...]], ...] = ()
    # the other vehicles on the ego's lane over the episode (None: not sampled)
    surrounding: SurroundingTrace | None = None


class EpisodeClock:
    """When an episode ends (the road end reached, or the time limit) and when to report progress
    (about every ``PROGRESS_PERIOD_S`` of simulated time): the one definition for every driver."""

    def __init__(self, t0_s: float, max_time_s: float, length_m: float,
                 progress: Callable[[float, float], None] | None) -> None:
        self.t0_s, self.max_time_s, self.length_m, self.progress = t0_s, max_time_s, length_m, progress
        self.completed = False
        self._next_progress_s = t0_s

    def over(self, obs: Observation) -> bool:
        """The episode ends at ``obs``; ``completed`` says whether the road end was reached in time."""
        elapsed = obs.t_s - self.t0_s
        if obs.done:
            self.completed = elapsed <= self.max_time_s + TIME_TOL_S
            return True
        return elapsed >= self.max_time_s

    def stepped(self, t_s: float, obs: Observation) -> None:
        """The step that began at ``t_s`` ended at ``obs``: report progress when it is due."""
        if self.progress is not None and t_s >= self._next_progress_s:
            self.progress(obs.s_m, self.length_m)
            self._next_progress_s = t_s + PROGRESS_PERIOD_S


def _guarded(guard: ObservationGuard) -> Callable[[Observation], Observation]:
    """``guard.filter`` that never stops the loop: if the guard itself fails, the raw observation
    goes on to the ACC, whose own checks and fallback chain handle it."""
    def see(obs: Observation) -> Observation:
        try:
            return guard.filter(obs)
        except Exception:  # noqa: BLE001 - the control loop must keep running
            return obs

    return see


def run_episode(scenario: Scenario, env: Environment, *, seed: int, options: LoopOptions | None = None,
                traffic: str = "unknown", progress: Callable[[float, float], None] | None = None,
                acc: AccController | None = None, guard: ObservationGuard | None = None) -> EpisodeResult:
    """Drive one episode of ``env`` with the chosen controller; never raises for solver trouble.

    The control stack: every observation passes through the observation guard
    (:class:`~ecoacc.control.guard.ObservationGuard`: stale or missing SPaT, invalid sensor
    values) before the reference controller and the ACC see it, unless ``options.guard`` is
    false. ``progress(s_m, length_m)`` is called about every 10 simulated seconds. ``acc``
    replaces the default ``AccController`` (e.g. one whose MPC injects failures, for fault
    campaigns) and ``guard`` the default ``ObservationGuard(scenario)``. While the ego state is
    invalid after the guard (NaN, inf, negative speed or position) the last reference is kept
    (before any, a standstill) and the ACC's fallback chain handles the observation.
    """
    options = options or LoopOptions()
    acc_cfg = scenario.acc
    dt, n_h = acc_cfg.dt_s, acc_cfg.horizon_steps
    max_t = options.max_time_s if options.max_time_s is not None else scenario.eco.max_travel_time_s
    length = scenario.road.length_m
    acc = acc if acc is not None else AccController(scenario, realtime=options.realtime)
    guard = guard if guard is not None else ObservationGuard(scenario)
    guard.reset()
    see = _guarded(guard) if options.guard else (lambda o: o)  # what the controllers get
    controller = make_controller(options.controller, scenario, EcoTaskSettings(
        lam=options.lam, reliability=options.reliability, realtime=options.realtime,
        signal_histories=getattr(env, "signal_histories", None),  # asked for by a planning controller
        queue_view=getattr(env, "queue_view", None)))
    recorder = EpisodeRecorder(
        scenario, controller=options.controller, traffic=traffic, seed=seed,
        lam=options.lam if options.lam is not None else scenario.eco.lam,
        reliability=options.reliability if options.reliability is not None else scenario.eco.reliability)
    raw0 = env.reset(seed)
    recorder.begin(raw0)
    period = options.surrounding_period_s
    others = SurroundingTrace(period_s=period) if period is not None else None
    every = max(1, round(period / dt)) if period is not None else 0  # steps between samples
    if others is not None:
        others.add(raw0.t_s, surrounding_vehicles(env))
    spat_log = [(raw0.t_s, raw0.spat)]
    obs = see(raw0)
    t0 = obs.t_s
    if not ego_state_problem(obs):
        controller.start(obs)  # the initial plan, before the clock of the 200 ms task starts
    clock = EpisodeClock(t0, max_t, length, progress)
    deadline_misses = 0
    wall0 = time.perf_counter()
    step_wall_s = dt / options.time_scale
    last_v_ref: np.ndarray | None = None
    last_planned = False
    try:
        while not clock.over(obs):
            t = obs.t_s
            step_start = time.perf_counter()
            valid = not ego_state_problem(obs)
            if valid and not controller.started:
                controller.start(obs)
            if valid and controller.started:
                v_ref = controller.reference(obs, dt, n_h)
                planned = bool(getattr(controller, "reference_planned", False))
            else:  # the planner cannot use this state: keep the last reference (or hold still)
                v_ref = last_v_ref if last_v_ref is not None else np.zeros(n_h + 1)
                planned = last_planned
            last_v_ref, last_planned = v_ref, planned
            res = acc.step(obs, v_ref, planned=planned)
            nxt = obs.next_signal()
            raw, info = env.step(res.torque_nm)
            spat_log.append((raw.t_s, raw.spat))
            obs_new = see(raw)
            recorder.step(obs_new, info, t_s=t, v_ref_mps=float(v_ref[1]), next_signal=nxt,
                          source=res.source, mpc_status=res.status, planner_version=controller.planner_version,
                          solve_time_s=res.solve_time_s)
            obs = obs_new
            if others is not None and len(recorder.trace) % every == 0:
                others.add(obs.t_s, surrounding_vehicles(env))
            clock.stepped(t, obs)
            if options.realtime:
                busy = time.perf_counter() - step_start
                if busy > step_wall_s:
                    deadline_misses += 1
                target = wall0 + len(recorder.trace) * step_wall_s
                pause = target - time.perf_counter()
                if pause > 0:
                    time.sleep(pause)
    finally:
        controller.close()
    wall_s = time.perf_counter() - wall0
    reds = tuple(env.red_windows(i, t0, obs.t_s + 1.0) for i in range(len(scenario.signals)))
    summary = recorder.summary(t0_s=t0, completed=clock.completed, wall_time_s=wall_s,
                               red_windows=reds, env_collisions=env.collision_reports(),
                               planner=controller.planner_stats(), realtime=options.realtime,
                               deadline_misses=deadline_misses)
    return EpisodeResult(summary=summary, trace=recorder.trace, initial_plan=controller.initial_plan,
                         red_windows=reds, truth=recorder.truth, evaluation=recorder.evaluation,
                         spat=tuple(spat_log), surrounding=others)
