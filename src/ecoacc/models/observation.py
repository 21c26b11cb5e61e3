"""What the ego's sensors deliver each step: ego state, radar, V2I SPaT.

These are plain frozen records shared by controllers (which read them) and environments
(which produce them). Values may be missing (``None``) when a sensor has nothing in range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ecoacc.models.signals import Phase


@dataclass(frozen=True, kw_only=True)
class SpatMessage:
    """V2I signal phase and timing of one signal ahead."""

    signal_index: int  # index into scenario.signals
    position_m: float  # stop line position along the route [m]
    phase: Phase  # current phase
    time_to_change_s: float  # time to the next phase change [s]
    timestamp_s: float  # simulation time the message describes [s]
    # made up by an observation guard (stale or expired SPaT: "treat as red"), not broadcast:
    # the ACC obeys it, the planner's SPaT tracker learns nothing from it
    synthetic: bool = False
    # J2735 TimeChangeDetails, as times from timestamp_s [s] (None: not broadcast). An exact
    # broadcast (fixed-time, or a controller that knows its decision) has min = max = likely =
    # time_to_change_s; an actuated one min = time_to_change_s (the earliest change) <= likely
    # <= max. likely_confidence: the probability that the change comes at likely (0-1).
    min_time_to_change_s: float | None = None
    max_time_to_change_s: float | None = None
    likely_time_to_change_s: float | None = None
    likely_confidence: float | None = None
    phase_elapsed_s: float | None = None  # time since the current phase began [s]
    # J2735 ConnectionManeuverAssist.queueLength of the ego's approach: the distance from the stop
    # line to the rear of the last vehicle of the queue standing there [m] (0: no queue; None: not
    # broadcast, ``v2i.queue_length`` off)
    queue_length_m: float | None = None


@dataclass(frozen=True, kw_only=True)
class RadarTrack:
    """The closest vehicle ahead in the ego lane, as seen by the radar."""

    gap_m: float  # bumper-to-bumper distance [m]
    rel_speed_mps: float  # lead speed minus ego speed [m/s]

    def lead_speed_mps(self, ego_v_mps: float) -> float:
        return ego_v_mps + self.rel_speed_mps


@dataclass(frozen=True, kw_only=True)
class Observation:
    """Everything the controller may use at one step."""

    t_s: float  # simulation time [s]
    s_m: float  # ego front-bumper position along the route [m]
    v_mps: float  # ego speed [m/s]
    a_mps2: float  # ego acceleration over the last step [m/s^2]
    radar: RadarTrack | None  # None: nothing within radar range
    spat: tuple[SpatMessage, ...]  # signals ahead of the ego (stop line beyond s_m), nearest first
    done: bool  # the ego reached the end of the road
    # the radar's previous target left the ego's lane in this step, and the radar saw it go (a
    # cut-out: a lane change, a turn, an exit): its tracker releases the target. False: no
    # target was lost, or it vanished without being seen to leave (a dropout, a blind sensor)
    radar_cut_out: bool = False

    def next_signal(self) -> SpatMessage | None:
        """The nearest signal ahead, or None past the last one."""
        return self.spat[0] if self.spat else None


# -- validity: the one definition of a usable observation ------------------------------------------
def finite_value(x: object) -> bool:
    """``x`` is a number (or converts to one) and is finite."""
    try:
        return math.isfinite(float(x))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False


def ego_state_problem(obs: Observation) -> str:
    """Why the ego state of ``obs`` is unusable by the planner (``""``: it is usable).

    Usable: finite time, position and speed; position and speed ``>= 0``.
    """
    for name in ("t_s", "s_m", "v_mps"):
        x = getattr(obs, name)
        if not finite_value(x):
            return f"{name} is {x!r}; a finite number is needed"
    if obs.v_mps < 0.0:
        return f"v_mps is {obs.v_mps!r}; a speed >= 0 is needed"
    if obs.s_m < 0.0:
        return f"s_m is {obs.s_m!r}; a position >= 0 is needed"
    return ""


def observation_problem(obs: Observation) -> str:
    """Why ``obs`` is unusable by the ACC (``""``: it is usable).

    Usable: finite time, position and speed, speed ``>= 0``; a radar track with a finite gap
    ``>= 0`` and a finite relative speed; the nearest signal's message with a finite position
    and a finite time to change ``>= 0``.
    """
    vals = {"t_s": obs.t_s, "s_m": obs.s_m, "v_mps": obs.v_mps}
    if obs.radar is not None:
        vals["radar.gap_m"] = obs.radar.gap_m
        vals["radar.rel_speed_mps"] = obs.radar.rel_speed_mps
    for i, m in enumerate(obs.spat[:1]):
        vals[f"spat[{i}].position_m"] = m.position_m
        vals[f"spat[{i}].time_to_change_s"] = m.time_to_change_s
    for name, x in vals.items():
        if not finite_value(x):
            return f"{name} is {x!r}; a finite number is needed"
    if obs.v_mps < 0.0:
        return f"v_mps is {obs.v_mps!r}; a speed >= 0 is needed"
    if obs.radar is not None and obs.radar.gap_m < 0.0:
        return f"radar.gap_m is {obs.radar.gap_m!r}; a gap >= 0 is needed"
    if obs.spat and obs.spat[0].time_to_change_s < 0.0:
        return f"spat[0].time_to_change_s is {obs.spat[0].time_to_change_s!r}; >= 0 is needed"
    return ""
