"""The GLOSA baseline: SUMO's own Green Light Optimal Speed Advisory drives the ego.

The ego is a SUMO vehicle (Krauss car following, driver imperfection 0, the scenario's speed
limit and acceleration limits) equipped with SUMO's GLOSA device (the ego only, range
``SumoOptions.glosa_range_m``): approaching a red it coasts so as to arrive at the switch to
green (not slower than ``glosa_min_speed_mps``), approaching a green that it would miss it may
speed up to ``glosa_max_speedfactor`` times the limit (1: never above it). It drives the same
route through the same SUMO traffic (same network, demand, ``--seed`` from ``seed``, warm-up and
signal programs) as :func:`ecoacc.experiments.runs.run_one` with ``traffic="sumo"``.

Metrics are those of :func:`ecoacc.sim.loop.run_episode`, on the same ground truth: the wheel
torque our :class:`~ecoacc.models.vehicle.VehicleModel` would need for SUMO's motion,
``T_w = R_w (m a + F_res(v))`` (paper eq. 1 inverted), the wheel energy
``E = sum max(T_w / R_w * ds, 0)`` (= integral of ``max(F v, 0) dt``), the energy at equal final
speed, stops, red-light violations from the true phase at the stop-line crossing, collisions
and the minimum gap. The planner and MPC fields are null; ``controller`` is ``"glosa"``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.sim.loop import EpisodeMetrics, EpisodeResult, Trace

CONTROLLER = "glosa"
SOURCE = "glosa"  # trace column ``source``: SUMO drove the ego
PROGRESS_PERIOD_S = 10.0  # [s] simulated time between progress calls
J_PER_KWH = 3.6e6  # [J/kWh]


def run_glosa_episode(
    scenario: Scenario,
    *,
    seed: int,
    signals: str = "fixed",
    progress: Callable[[float, float], None] | None = None,
    options=None,
    max_time_s: float | None = None,
) -> EpisodeResult:
    """One trip of the GLOSA-equipped SUMO ego (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        The corridor (its signals must match the SUMO network).
    seed : int
        The episode seed, as for ``run_one(..., traffic="sumo", seed=seed)``: same traffic.
    signals : str
        ``"fixed"`` or ``"actuated"`` SUMO signal programs (ignored when ``options`` is given).
    progress : callable, optional
        ``progress(s_m, length_m)`` about every 10 simulated seconds.
    options : SumoOptions, optional
        Environment options; ``ego`` is forced to ``"glosa"``.
    max_time_s : float, optional
        Episode time limit (default ``eco.max_travel_time_s``).

    Returns
    -------
    EpisodeResult
        The summary keys and trace columns of :func:`~ecoacc.sim.loop.run_episode`;
        ``initial_plan`` is None.
    """
    from ecoacc.envs.sumo import SumoCorridorEnv, SumoOptions  # SUMO is optional

    opts = options if options is not None else SumoOptions(signals=signals)
    opts = dataclasses.replace(opts, ego="glosa")
    env = SumoCorridorEnv(scenario, options=opts)
    try:
        return _drive(scenario, env, seed=seed, progress=progress, max_time_s=max_time_s,
                      traffic="sumo")
    finally:
        env.close()


def _drive(scenario: Scenario, env, *, seed: int, progress, max_time_s, traffic) -> EpisodeResult:
    """The measurement loop of :func:`~ecoacc.sim.loop.run_episode`, with SUMO as the driver."""
    max_t = max_time_s if max_time_s is not None else scenario.eco.max_travel_time_s
    length = scenario.road.length_m
    obs = env.reset(seed)
    t0 = obs.t_s
    trace = Trace()
    metrics = EpisodeMetrics(scenario)
    completed = False
    next_progress = t0
    wall0 = time.perf_counter()
    while True:
        t = obs.t_s
        if obs.done:
            completed = t - t0 <= max_t + 1e-9
            break
        if t - t0 >= max_t:
            break
        nxt = obs.next_signal()
        s_prev, v_prev = obs.s_m, obs.v_mps
        obs_new, info = env.advance()
        metrics.update(s_prev, v_prev, obs_new, info)
        trace.add(
            t_s=t, s_m=s_prev, v_mps=v_prev, a_mps2=obs_new.a_mps2,
            wheel_torque_nm=info.applied_torque_nm, v_ref_mps=math.nan,
            gap_m=info.true_gap_m if info.true_gap_m is not None else math.nan,
            lead_v_mps=info.lead_v_mps if info.lead_v_mps is not None else math.nan,
            next_signal_m=nxt.position_m if nxt else math.nan,
            next_signal_state=int(nxt.phase) if nxt else -1,
            source=SOURCE, mpc_status=None, planner_version=0,
        )
        obs = obs_new
        if progress is not None and t >= next_progress:
            progress(obs.s_m, length)
            next_progress = t + PROGRESS_PERIOD_S
    wall_s = time.perf_counter() - wall0
    null_ms = {"median": None, "p99": None, "max": None}
    summary = {
        "scenario": scenario.name, "controller": CONTROLLER, "traffic": traffic,
        "seed": int(seed),
        # not used by GLOSA; kept so that tables and summaries format as for the other runs
        "lambda": scenario.eco.lam, "reliability": scenario.eco.reliability,
        **metrics.summary_fields(trace, obs, t0, completed),
        "mpc_solve_ms": dict(null_ms), "planner_solve_ms": dict(null_ms),
        "planner_solves": 0, "planner_infeasible_steps": 0, "planner_reused_stages_mean": None,
        "planner_recomputed_stages": 0,
        "fallback_steps": 0, "control_sources": {SOURCE: len(trace)},
        "steps": len(trace), "wall_time_s": wall_s,
        "realtime": False, "deadline_misses": None, "initial_plan_feasible": None,
    }
    reds = tuple(env.red_windows(i, t0, obs.t_s + 1.0) for i in range(len(scenario.signals)))
    return EpisodeResult(summary=summary, trace=trace, initial_plan=None,
                         red_windows=tuple(np.asarray(r) for r in reds))
