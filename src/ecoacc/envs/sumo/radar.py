"""What the ego's radar sees of SUMO: the leader on its lane, and whether a lost target left.

The radar's target is SUMO's leader of the ego (``vehicle.getLeader``). When the leader changes
and the old target is gone from the ego's lane sequence (a lane change onto another lane, a turn
into another junction lane or edge, an arrival at its destination), a radar tracking it laterally
saw it go: a *cut-out* (``Observation.radar_cut_out``). A target still on the sequence was only
hidden (by a closer car cutting in, or beyond the look-ahead).
"""

from __future__ import annotations

from collections.abc import Container

from ecoacc.envs.sumo.backend import SumoProcess


def leader(sim: SumoProcess, ego_id: str, lookahead_m: float, ego_min_gap_m: float) -> tuple[str, float, float] | None:
    """``(SUMO id, bumper-to-bumper gap [m], speed [m/s])`` of the ego's leader within
    ``lookahead_m`` (SUMO's gap is measured from the ego's ``minGap``), or None."""
    lead = sim.call(sim.api.vehicle.getLeader, ego_id, lookahead_m)
    if not lead or not lead[0]:
        return None
    return lead[0], float(lead[1]) + ego_min_gap_m, float(sim.call(sim.api.vehicle.getSpeed, lead[0]))


def left_lanes(sim: SumoProcess, vid: str, lane_ids: Container[str]) -> bool:
    """Is vehicle ``vid`` off every lane of ``lane_ids`` now (or gone from the simulation)?"""
    if vid not in sim.call(sim.api.vehicle.getIDList):
        return True  # arrived: it left the road
    return sim.call(sim.api.vehicle.getLaneID, vid) not in lane_ids
