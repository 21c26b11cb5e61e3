"""The GLOSA baseline: SUMO's own Green Light Optimal Speed Advisory drives the ego.

The ego is a SUMO vehicle (Krauss car following, driver imperfection 0, the scenario's speed
limit and acceleration limits, ``acc.d_min_m`` as minGap and ``acc.time_gap_s`` as tau)
equipped with SUMO's GLOSA device (the ego only, ``--device.glosa.explicit``, range
:attr:`GlosaCorridor.glosa_range_m`: the scenario's ``v2i.range_m`` unless
:attr:`GlosaOptions.range_m` sets one): approaching a red it coasts so as to arrive at the switch to
green (not slower than ``min_speed_mps``), approaching a green that it would miss it may speed
up to ``max_speedfactor`` times the limit (1: never above it). It drives the same route through
the same SUMO traffic (same network, demand, ``--seed`` from ``seed``, warm-up and signal
programs: :class:`~ecoacc.envs.sumo.corridor.SumoCorridor`) as
:func:`ecoacc.experiments.runs.run_one` with ``traffic="sumo"``.

GLOSA is a *driver*, not a controller of ours: :class:`GlosaCorridor` is the SUMO corridor with
SUMO driving the ego, stepped by :meth:`GlosaCorridor.advance` (nothing to command), and
:func:`run_glosa_episode` records the trip.

Metrics are those of :func:`ecoacc.sim.loop.run_episode`, on the same ground truth: the wheel
torque our :class:`~ecoacc.models.vehicle.VehicleModel` would need for SUMO's motion,
``T_w = R_w (m a + F_res(v))`` (paper eq. 1 inverted), the wheel energy
``E = sum max(T_w / R_w * ds, 0)`` (= integral of ``max(F v, 0) dt``), the energy at equal final
speed, stops, red-light violations from the true phase at the stop-line crossing, collisions
and the minimum gap. The planner and MPC fields are null; ``controller`` is ``"glosa"``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.config.schema import check_field_bounds, field
from ecoacc.envs.base import StepInfo
from ecoacc.envs.plant import plant_model
from ecoacc.envs.sumo.backend import SumoProcess
from ecoacc.envs.sumo.corridor import EGO_ID, SumoCorridor, SumoOptions
from ecoacc.errors import SimulatorError
from ecoacc.models.observation import Observation
from ecoacc.sim.loop import EpisodeClock, EpisodeResult
from ecoacc.sim.summary import EpisodeRecorder, SurroundingTrace

CONTROLLER = "glosa"
SOURCE = "glosa"  # trace column ``source``: SUMO drove the ego
SURROUNDING_PERIOD_S = 1.0  # [s] the other vehicles on the ego's lane are sampled this often (as LoopOptions)
GLOSA_EMERGENCY_DECEL_MPS2 = 9.0  # [m/s^2] SUMO emergency deceleration of the GLOSA ego
GLOSA_SIGMA = 0.0  # [-] Krauss driver imperfection of the GLOSA ego (an automated car)


GLOSA_DEFAULT_RANGE_M = 300.0  # [m] the GLOSA device's range when neither it nor the scenario sets one
GLOSA_RANGE_MAX_M = 5000.0  # [m]


@dataclass(frozen=True, kw_only=True)
class GlosaOptions:
    """Settings of SUMO's GLOSA device on the ego (validated on construction)."""

    range_m: float | None = field(
        None, doc="V2I range of the GLOSA device (default: the scenario's v2i.range_m, or "
        "GLOSA_DEFAULT_RANGE_M when it sets none) [m]", gt=0.0, le=GLOSA_RANGE_MAX_M)
    min_speed_mps: float = field(5.0, doc="lowest advised speed when coasting to a red "
                                 "(SUMO's default) [m/s]", ge=0.0, le=40.0)
    max_speedfactor: float = field(1.0, doc="highest speed factor advised to catch a green "
                                   "(1: never above the limit) [-]", ge=1.0, le=2.0)

    def __post_init__(self) -> None:
        check_field_bounds(self, "glosa.")


class GlosaCorridor(SumoCorridor):
    """The SUMO corridor with SUMO's driver and its GLOSA device on the ego.

    Same network, demand, seed, warm-up, signals, sensors and collision checks as
    :class:`~ecoacc.envs.sumo.env.SumoCorridorEnv`; the ego is SUMO's (Krauss with the
    scenario's speed limit, acceleration limits, ``acc.d_min_m`` as minGap and ``acc.time_gap_s``
    as tau, driver imperfection 0), so there is no command: :meth:`advance` steps SUMO and reads
    the ego back.
    """

    def __init__(self, scenario: Scenario, *, options: SumoOptions | None = None,
                 glosa: GlosaOptions | None = None) -> None:
        super().__init__(scenario, options=options)
        self.glosa = glosa if glosa is not None else GlosaOptions()
        self.vehicle = plant_model(scenario.vehicle, self.options)  # the torque our plant would need

    def _ego_vtype(self, api) -> list[tuple[Any, float]]:
        veh, acc = self.scenario.vehicle, self.scenario.acc
        return [(api.vehicletype.setLength, veh.length_m),
                (api.vehicletype.setMinGap, acc.d_min_m),
                (api.vehicletype.setMaxSpeed, self.scenario.road.speed_limit_mps),
                (api.vehicletype.setAccel, veh.accel_max_mps2),
                (api.vehicletype.setDecel, -veh.accel_min_mps2),
                (api.vehicletype.setEmergencyDecel, GLOSA_EMERGENCY_DECEL_MPS2),
                (api.vehicletype.setImperfection, GLOSA_SIGMA),
                (api.vehicletype.setTau, acc.time_gap_s)]

    @property
    def glosa_range_m(self) -> float:
        """The device's range: its own option, else the scenario's V2I range, else 300 m."""
        if self.glosa.range_m is not None:
            return self.glosa.range_m
        v2i = self.scenario.v2i.range_m
        return min(v2i, GLOSA_RANGE_MAX_M) if v2i is not None else GLOSA_DEFAULT_RANGE_M

    def _ego_command_args(self) -> list[str]:
        """The GLOSA device for the ego only (``explicit``: no other vehicle is equipped, and
        the equipment draws use SUMO's own device RNG, so the traffic is the same)."""
        g = self.glosa
        return [
            "--device.glosa.explicit", EGO_ID, "--device.glosa.range", f"{self.glosa_range_m}",
            "--device.glosa.min-speed", f"{g.min_speed_mps}",
            "--device.glosa.max-speedfactor", f"{g.max_speedfactor}",
        ]

    def _prepare_ego(self, sim: SumoProcess) -> None:
        sim.call(sim.api.vehicle.setSpeedFactor, EGO_ID, 1.0)

    def _ego_min_gap_m(self) -> float:
        return self.scenario.acc.d_min_m

    def advance(self) -> tuple[Observation, StepInfo]:
        """One SUMO step of ``dt_s`` in which SUMO drives the ego.

        The ego's state is read back from SUMO (Euler: it moved at its new speed ``v1`` over the
        step); ``StepInfo.applied_torque_nm`` is the wheel torque our plant would need for the
        same motion, ``R_w (m a + F_res(v1))`` (paper eq. 1 inverted), with SUMO's acceleration
        ``a = (v1 - v0) / dt``.
        """
        ep = self._require_running()
        dt, road, api, sim = self.dt_s, self.scenario.road, ep.sim.api, ep.sim
        t0, s0, v0 = self._t(ep), ep.s_m, ep.v_mps
        phases_before = list(ep.phases)
        try:
            self._sumo_step(ep)
            if EGO_ID not in sim.call(api.vehicle.getIDList):
                raise SimulatorError(f"SUMO removed the GLOSA ego at s = {s0:.2f} m")
            lane = sim.call(api.vehicle.getLaneID, EGO_ID)
            where = self._route_position(lane, float(sim.call(api.vehicle.getLanePosition, EGO_ID)))
            if where is None:
                raise SimulatorError(f"the GLOSA ego left the route lanes (on lane {lane!r})")
            idx, s1 = where
            v1 = float(sim.call(api.vehicle.getSpeed, EGO_ID))
            a = (v1 - ep.v_mps) / dt
            ep.torque_nm = float(self.vehicle.torque_for_accel_nm(a, v1, road.grade_rad_at(s0)))
            ep.s_m, ep.v_mps, ep.a_mps2, ep.lane_index = s1, v1, a, idx
            ep.done = ep.s_m >= road.length_m
            collided = self._after_sumo_step(ep)
        except BaseException:
            self._end_episode()
            raise
        # SUMO's Euler update: constant speed v1 over the step
        crossings = self._crossings(ep, phases_before, t0, s0, v1, s1 - s0, v1)
        return self._finish_step(ep, crossings, collided, start=(t0, s0, v0))


def run_glosa_episode(
    scenario: Scenario,
    *,
    seed: int,
    signals: str = "fixed",
    progress: Callable[[float, float], None] | None = None,
    options: SumoOptions | None = None,
    glosa: GlosaOptions | None = None,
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
        Corridor options (default: ``SumoOptions(signals=signals)``).
    glosa : GlosaOptions, optional
        The GLOSA device's settings.
    max_time_s : float, optional
        Episode time limit (default ``eco.max_travel_time_s``).

    Returns
    -------
    EpisodeResult
        The summary keys and trace columns of :func:`~ecoacc.sim.loop.run_episode`;
        ``initial_plan`` is None.
    """
    opts = options if options is not None else SumoOptions(signals=signals)
    env = GlosaCorridor(scenario, options=opts, glosa=glosa)
    try:
        return _drive(scenario, env, seed=seed, progress=progress, max_time_s=max_time_s,
                      traffic="sumo")
    finally:
        env.close()


def _drive(scenario: Scenario, env: GlosaCorridor, *, seed: int, progress, max_time_s,
           traffic) -> EpisodeResult:
    """The measurement loop of :func:`~ecoacc.sim.loop.run_episode`, with SUMO as the driver."""
    max_t = max_time_s if max_time_s is not None else scenario.eco.max_travel_time_s
    length = scenario.road.length_m
    # lambda and eta do not apply to GLOSA; recorded so that its summary reads like the others'
    recorder = EpisodeRecorder(scenario, controller=CONTROLLER, traffic=traffic, seed=seed,
                               lam=scenario.eco.lam, reliability=scenario.eco.reliability)
    obs = env.reset(seed)
    recorder.begin(obs)
    spat_log = [(obs.t_s, obs.spat)]
    # the other vehicles on the ego's lane, as the closed loop samples them (for the trip figure)
    others = SurroundingTrace(period_s=SURROUNDING_PERIOD_S)
    every = max(1, round(SURROUNDING_PERIOD_S / env.dt_s))
    others.add(obs.t_s, env.surrounding_vehicles())
    t0 = obs.t_s
    clock = EpisodeClock(t0, max_t, length, progress)
    wall0 = time.perf_counter()
    while not clock.over(obs):
        t = obs.t_s
        nxt = obs.next_signal()
        obs_new, info = env.advance()
        spat_log.append((obs_new.t_s, obs_new.spat))
        recorder.step(obs_new, info, t_s=t, v_ref_mps=math.nan, next_signal=nxt,
                      source=SOURCE, mpc_status=None, planner_version=0)
        obs = obs_new
        if len(recorder.trace) % every == 0:
            others.add(obs.t_s, env.surrounding_vehicles())
        clock.stepped(t, obs)
    wall_s = time.perf_counter() - wall0
    reds = tuple(env.red_windows(i, t0, obs.t_s + 1.0) for i in range(len(scenario.signals)))
    summary = recorder.summary(t0_s=t0, completed=clock.completed, wall_time_s=wall_s, red_windows=reds,
                               env_collisions=env.collision_reports())
    return EpisodeResult(summary=summary, trace=recorder.trace, initial_plan=None, truth=recorder.truth,
                         evaluation=recorder.evaluation,
                         red_windows=tuple(np.asarray(r) for r in reds), spat=tuple(spat_log),
                         surrounding=others)
