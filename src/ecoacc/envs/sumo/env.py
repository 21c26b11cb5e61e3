"""The SUMO corridor environment: our ego plant driven through SUMO microsimulated traffic.

The ego is *our* plant, the same :class:`~ecoacc.envs.plant.EgoPlant` as in
:class:`~ecoacc.envs.builtin.BuiltinCorridorEnv` (paper eq. 1-2 with model mismatch, torque
clamps and actuator lag). Everything else (SUMO, signals, sensors,
collisions) is :class:`~ecoacc.envs.sumo.corridor.SumoCorridor`'s.

Ego coupling (every step of ``dt_s = scenario.acc.dt_s``)
  1. our plant integrates the torque command: ``s1 = s0 + ds``, ``v1``;
  2. the ego, a SUMO vehicle with speed mode 0 and lane-change mode 0 (SUMO never overrides
     it), gets ``setSpeed(ds / dt)``: with SUMO's Euler update (``x += v dt``) it advances by
     exactly ``ds`` in the step, so SUMO's traffic reacts to the ego's true motion during the
     step (followers brake for it, lane changers cut in in front of it);
  3. after ``simulationStep`` the ego's SUMO position is checked against ``s1``; a drift above
     ``SYNC_TOL_M`` (floating point) is corrected with ``vehicle.moveTo``.
  The observation reports our plant's ``s1``, ``v1``; SUMO's ego speed is the step's mean speed.
"""

from __future__ import annotations

import logging
import math
from typing import Any

from ecoacc.config.scenario import Scenario
from ecoacc.envs.base import StepInfo
from ecoacc.envs.plant import EgoPlant
from ecoacc.envs.sumo.backend import SumoProcess
from ecoacc.envs.sumo.corridor import EGO_ID, SumoCorridor, SumoEpisode, SumoOptions
from ecoacc.errors import ConfigError, SimulatorError
from ecoacc.models.observation import Observation
from ecoacc.models.queue import QueueDischarge, QueueView

EGO_MAX_SPEED_MPS = 70.0  # [m/s] SUMO vType cap for the ego (never binding)
EGO_DECEL_MPS2 = 9.0  # [m/s^2] SUMO vType decelerations of the ego (speed mode 0: unused)
logger = logging.getLogger(__name__)

SYNC_TOL_M = 1e-6  # [m] SUMO ego position vs our plant: larger drifts are corrected
# How a standing queue of the corridor's traffic (``build.TRAFFIC_VTYPE``, SUMO 1.28) clears: per
# position the 0.9 quantile of its crossing delay after green onset, rounded up to the 0.2 s step,
# measured on the eastbound through lanes of Live Oak's eight signals over an hour of fixed and an
# hour of actuated programs (1,983 discharges; rears 5.5 + 7 k m from the stop line; positions
# with >= 20 discharges); beyond the table 2.08 s a vehicle. ``python -m
# ecoacc.envs.sumo.discharge`` measures it again; tests/envs/sumo checks it on another seed.
SUMO_DISCHARGE = QueueDischarge(clear_s=(0.8, 3.8, 6.2, 8.4, 10.4, 12.4, 14.4, 16.6, 18.6, 20.8, 22.8),
                                first_rear_m=5.5, jam_spacing_m=7.0, headway_s=2.08)


class SumoCorridorEnv(SumoCorridor):
    """The scenario's corridor in SUMO, with our ego plant (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        Its signal positions must match the network's stop lines (within 0.5 m).
    options : SumoOptions, optional
        Signal mode, backend, warm-up, demand, plant mismatch, sensors.
    """

    def __init__(self, scenario: Scenario, *, options: SumoOptions | None = None) -> None:
        super().__init__(scenario, options=options)
        self.plant = EgoPlant(scenario.vehicle, self.options, self.dt_s)

    def signal_histories(self) -> tuple | None:
        """With actuated programs, the learned history of every traffic light
        (:func:`~ecoacc.envs.sumo.actuated_history.learn_sumo_actuated_history`: the corridor
        run without the ego on a seed of its own; learned once, cached), for the planner's live
        forecasts; ``None`` with fixed programs (the timing sheet is exact). Learning ends the
        current episode, as :meth:`reset` does."""
        if self.options.signals != "actuated":
            return None
        from ecoacc.envs.sumo.actuated_history import learn_sumo_actuated_history

        return learn_sumo_actuated_history(self)

    def queue_view(self) -> QueueView | None:
        """What the radar shows the planner of the queue at the next stop line: its range and
        ``SUMO_DISCHARGE``; ``None`` when the demand's vehicle types are not the corridor's own
        (a discharge measured on other vehicles would mislead the planner)."""
        from xml.etree import ElementTree as ET

        from ecoacc.envs.sumo.build import TRAFFIC_VTYPE

        try:
            types = [dict(e.attrib) for e in ET.parse(self.route_file).getroot().iter("vType")]
        except (OSError, ET.ParseError):
            types = []
        if types != [TRAFFIC_VTYPE]:
            logger.warning("the demand %s has vehicle types of its own: the planner keeps the learned "
                           "queue delays (SUMO_DISCHARGE is measured on %s)", self.route_file, TRAFFIC_VTYPE)
            return None
        return QueueView(self.options.radar_range_m, SUMO_DISCHARGE)

    # -- the ego: a passive shell that follows our plant --------------------------------------------
    def _ego_vtype(self, api) -> list[tuple[Any, float]]:
        veh = self.scenario.vehicle
        return [(api.vehicletype.setLength, veh.length_m),
                (api.vehicletype.setMinGap, 0.0),
                (api.vehicletype.setMaxSpeed, EGO_MAX_SPEED_MPS),
                (api.vehicletype.setDecel, EGO_DECEL_MPS2),
                (api.vehicletype.setEmergencyDecel, EGO_DECEL_MPS2)]

    def _prepare_ego(self, sim: SumoProcess) -> None:
        sim.call(sim.api.vehicle.setSpeedMode, EGO_ID, 0)
        sim.call(sim.api.vehicle.setSpeed, EGO_ID, 0.0)

    # -- protocol ---------------------------------------------------------------------------
    def step(self, torque_nm: float) -> tuple[Observation, StepInfo]:
        """Apply the wheel torque ``torque_nm`` [N*m] for ``dt_s`` (plant, then SUMO)."""
        ep = self._require_running()
        if not math.isfinite(torque_nm):
            raise ConfigError("torque_nm", torque_nm, "a finite wheel torque [N*m]")
        dt, road, api = self.dt_s, self.scenario.road, ep.sim.api
        t0, s0, v0 = self._t(ep), ep.s_m, ep.v_mps
        ep.torque_nm, ds, v1, a = self.plant.step(torque_nm, ep.torque_nm, v0, road.grade_rad_at(s0))
        phases_before = list(ep.phases)
        try:
            ep.sim.call(api.vehicle.setSpeed, EGO_ID, ds / dt)
            self._sumo_step(ep)
            ep.s_m, ep.v_mps, ep.a_mps2 = s0 + ds, v1, a
            ep.done = ep.s_m >= road.length_m
            self._sync_ego(ep)
            collided = self._after_sumo_step(ep)
        except BaseException:
            self._end_episode()
            raise
        crossings = self._crossings(ep, phases_before, t0, s0, v0, ds, v1)
        return self._finish_step(ep, crossings, collided, start=(t0, s0, v0))

    def _sync_ego(self, ep: SumoEpisode) -> None:
        api, sim = ep.sim.api, ep.sim
        lane_id = sim.call(api.vehicle.getLaneID, EGO_ID)
        pos = sim.call(api.vehicle.getLanePosition, EGO_ID)
        i, want_pos = self._lane_and_pos(ep.s_m)
        want_lane = self.net.route_lanes[i]
        if lane_id == want_lane.lane_id and abs(pos - want_pos) <= SYNC_TOL_M:
            ep.lane_index = i
            return
        if ep.s_m > want_lane.s_start_m + want_lane.length_m:  # past the network end
            raise SimulatorError(f"the ego left the SUMO network at s = {ep.s_m:.2f} m")
        sim.call(api.vehicle.moveTo, EGO_ID, want_lane.lane_id, want_pos)
        ep.lane_index = i
