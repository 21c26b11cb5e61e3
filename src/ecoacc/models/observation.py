"""What the ego's sensors deliver each step: ego state, radar, V2I SPaT.

These are plain frozen records shared by controllers (which read them) and environments
(which produce them). Values may be missing (``None``) when a sensor has nothing in range.
"""

from __future__ import annotations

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

    def next_signal(self) -> SpatMessage | None:
        """The nearest signal ahead, or None past the last one."""
        return self.spat[0] if self.spat else None
