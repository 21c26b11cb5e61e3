"""Where the standing ego is inserted into a running SUMO corridor: the vehicles removed first.

SUMO inserts a vehicle only where every follower can stop behind it (its secure gap at its own
speed) and nothing stands in its slot. :func:`clear_start` removes, deterministically, what
would block the ego standing at ``net.ego_start_pos_m`` of the first route lane;
:meth:`ecoacc.envs.sumo.corridor.SumoCorridor.reset` widens the clearing on each retry.
"""

from __future__ import annotations

from ecoacc.config.scenario import Scenario
from ecoacc.envs.sumo.backend import SumoProcess
from ecoacc.envs.sumo.network import CorridorNet

CLEAR_BEHIND_M = 80.0  # [m] vehicles this far behind the ego's start are removed at reset
CLEAR_AHEAD_M = 15.0  # [m] ... and this far ahead (room to insert a standing ego)
FOLLOWER_DECEL_MPS2 = 4.5  # [m/s^2] SUMO's default deceleration of the demand's vehicles


def clear_start(sim: SumoProcess, net: CorridorNet, scenario: Scenario, *, every_lane: bool = False,
                followers: bool = False) -> None:
    """Remove the vehicles where the standing ego is inserted (deterministic): on the ego's
    lane, or with ``every_lane`` on every lane of the first edge (no lane changer can then
    move into the slot during the insertion step). ``followers``: also every vehicle behind
    whose gap to the ego's tail is below SUMO's secure gap at its own speed (a speed factor
    takes it above the limit) plus its ``minGap`` and ``CLEAR_AHEAD_M``."""
    api = sim.api
    start = net.ego_start_pos_m
    first_lane = net.route_lanes[0].lane_id
    lanes = [first_lane]
    if every_lane:
        edge = sim.call(api.lane.getEdgeID, first_lane)
        lanes = [f"{edge}_{k}" for k in range(int(sim.call(api.edge.getLaneNumber, edge)))]
    veh = scenario.vehicle
    ahead = CLEAR_AHEAD_M + veh.length_m
    # a follower closer than its braking distance at the limit makes SUMO refuse to insert
    # a standing ego: on a fast road more than CLEAR_BEHIND_M is cleared
    v_lim = scenario.road.speed_limit_at(0.0)
    behind = max(CLEAR_BEHIND_M, v_lim**2 / (2.0 * FOLLOWER_DECEL_MPS2) + CLEAR_AHEAD_M)
    tail = start - veh.length_m
    for lane in lanes:
        for vid in sim.call(api.lane.getLastStepVehicleIDs, lane):
            pos = sim.call(api.vehicle.getLanePosition, vid)
            if start - behind <= pos <= start + ahead:
                sim.call(api.vehicle.remove, vid)
            elif followers and tail - pos < CLEAR_AHEAD_M + sim.call(api.vehicle.getMinGap, vid) + sim.call(
                    api.vehicle.getSecureGap, vid, sim.call(api.vehicle.getSpeed, vid), 0.0, -veh.accel_min_mps2):
                sim.call(api.vehicle.remove, vid)

