"""Declarative closed-loop maneuvers on the built-in corridor (openpilot style).

A :class:`Maneuver` names everything one closed-loop episode needs: the controller, the
duration, a short straight road, its signal plan, the ego's initial state and the scripted
traffic (a controlled lead: density 0, no side inflow, no turning, no random cut-ins, so the
only vehicles are the scripted ones). :func:`run_maneuver` builds the scenario and the
environment, calls :func:`ecoacc.sim.loop.run_episode` and evaluates the maneuver's checks.

A check is a function ``check(result: ManeuverResult) -> str | None``: ``None`` when the
physical statement holds, else a message saying what was measured against what bound.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ecoacc.config.scenario import RoadConfig, Scenario, SignalConfig, TrafficEvent, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv, EnvOptions
from ecoacc.models.signals import Phase, SignalTimeline
from ecoacc.sim.loop import EpisodeResult, LoopOptions, run_episode

BASE_SCENARIO = "arcadia"  # vehicle, [eco], [acc] and [traffic] come from here
LONG_GREEN_S = 200.0  # [s] green of the helper programs: no second change inside a maneuver
SIGNAL_YELLOW_S = 4.0  # [s] yellow of the helper programs (arcadia's)


# -- signal plans --------------------------------------------------------------------------------
def red_until(position_m: float, green_at_s: float, *, red_s: float = 200.0) -> SignalConfig:
    """Red now (for ``t < green_at_s``), then a ``LONG_GREEN_S`` green.

    Cycle 0 starts (green onset) at ``offset_s = green_at_s``; before it runs cycle -1's red,
    which began at ``green_at_s - red_s`` (so ``red_s > green_at_s`` makes it red at t = 0).
    """
    return SignalConfig(
        position_m=position_m,
        cycle_s=LONG_GREEN_S + SIGNAL_YELLOW_S + red_s,
        red_s=red_s,
        yellow_s=SIGNAL_YELLOW_S,
        offset_s=green_at_s,
        name="maneuver red",
    )


def green_until(position_m: float, yellow_at_s: float, *, red_s: float = 60.0) -> SignalConfig:
    """Green now (for ``t < yellow_at_s``), then ``SIGNAL_YELLOW_S`` yellow, then ``red_s`` red."""
    return SignalConfig(
        position_m=position_m,
        cycle_s=LONG_GREEN_S + SIGNAL_YELLOW_S + red_s,
        red_s=red_s,
        yellow_s=SIGNAL_YELLOW_S,
        offset_s=yellow_at_s - LONG_GREEN_S,
        name="maneuver green",
    )


# -- traffic helpers -----------------------------------------------------------------------------
def constant_lead(gap_m: float, speed_mps: float) -> TrafficEvent:
    """A lead at t = 0, ``gap_m`` ahead, whose desired (and initial) speed is ``speed_mps``."""
    return TrafficEvent(kind="slow_vehicle", t_s=0.0, gap_m=gap_m, speed_mps=speed_mps)


def standing_queue(
    front_gap_m: float, n: int, *, spacing_m: float, vehicle_length_m: float
) -> tuple[TrafficEvent, ...]:
    """``n`` standing vehicles at t = 0; the rear bumper of the last one is ``front_gap_m`` ahead
    of the ego, and they stand ``spacing_m`` bumper to bumper (queued at a red)."""
    pitch = vehicle_length_m + spacing_m
    return tuple(
        TrafficEvent(kind="cut_in", t_s=0.0, gap_m=front_gap_m + k * pitch, speed_mps=0.0)
        for k in range(n)
    )


# -- the maneuver ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class ManeuverResult:
    """What a check sees: the maneuver, its scenario, the episode and the trace as arrays."""

    maneuver: Maneuver
    scenario: Scenario
    episode: EpisodeResult

    @property
    def summary(self) -> dict:
        return self.episode.summary

    @property
    def final_s_m(self) -> float:
        """Front bumper at the end (the trace's last row is the state before the last step)."""
        return float(self.col("s_m")[0] + self.summary.distance_m)

    def col(self, name: str) -> np.ndarray:
        return self.episode.trace.array(name)

    def phase(self, signal_index: int = 0) -> np.ndarray:
        """True phase (int) of a signal at every trace time."""
        tl = SignalTimeline(self.scenario.signals[signal_index])
        return np.array([int(tl.phase_at(t)) for t in self.col("t_s")])


Check = Callable[[ManeuverResult], "str | None"]


@dataclass(frozen=True)
class Maneuver:
    """One closed-loop maneuver on the built-in corridor.

    Attributes
    ----------
    title : str
        What happens, in words.
    duration_s : float
        Simulated time [s] (the episode also ends at the road end).
    initial_speed_mps : float
        Ego speed at t = 0 [m/s].
    road_length_m : float
        Length of the straight, flat corridor [m].
    signals : tuple of SignalConfig
        The signal plan (see :func:`red_until`, :func:`green_until`).
    events : tuple of TrafficEvent
        Scripted traffic (the lead profile); no other vehicles exist.
    checks : tuple of (name, check)
        Physical statements evaluated on the result.
    controller : str
        ``acc-only``, ``eco-acc`` or ``eco-offline``.
    speed_limit_mps : float
        Corridor speed limit [m/s].
    initial_s_m : float
        Ego front-bumper position at t = 0 [m].
    seed : int
        Episode seed.
    """

    title: str
    duration_s: float
    initial_speed_mps: float
    road_length_m: float
    signals: tuple[SignalConfig, ...] = ()
    events: tuple[TrafficEvent, ...] = ()
    checks: tuple[tuple[str, Check], ...] = ()
    controller: str = "acc-only"
    speed_limit_mps: float = 15.0
    initial_s_m: float = 0.0
    seed: int = 0

    def with_controller(self, controller: str) -> Maneuver:
        return dataclasses.replace(self, controller=controller)


def build_scenario(m: Maneuver) -> Scenario:
    """The base scenario on the maneuver's road and signals, with scripted traffic only."""
    base = load_scenario(BASE_SCENARIO)
    traffic = dataclasses.replace(
        base.traffic,
        density_veh_per_km=0.0,
        side_inflow_veh_per_h=0.0,
        turn_prob=0.0,
        cut_in_rate_per_km=0.0,
        desired_speed_std_mps=0.0,
        events=(),
    )
    return base.replace(
        name=f"maneuver: {m.title}",
        road=RoadConfig(length_m=m.road_length_m, speed_limit_mps=m.speed_limit_mps),
        signals=tuple(m.signals),
        traffic=traffic,
    )


def run_maneuver(m: Maneuver) -> ManeuverResult:
    """Run the maneuver in closed loop (built-in env, ``run_episode``)."""
    sc = build_scenario(m)
    env = BuiltinCorridorEnv(
        sc,
        traffic="builtin",
        options=EnvOptions(
            initial_s_m=m.initial_s_m,
            initial_v_mps=m.initial_speed_mps,
            density_veh_per_km=0.0,
            events=tuple(m.events),
        ),
    )
    try:
        ep = run_episode(
            sc,
            env,
            seed=m.seed,
            options=LoopOptions(controller=m.controller, max_time_s=m.duration_s),
            traffic="scripted",
        )
    finally:
        env.close()
    return ManeuverResult(maneuver=m, scenario=sc, episode=ep)


def failed_checks(result: ManeuverResult) -> list[str]:
    """Messages of the checks that failed (empty: the maneuver passed)."""
    out = []
    for name, check in result.maneuver.checks:
        msg = check(result)
        if msg is not None:
            out.append(f"{name}: {msg}")
    return out


# -- reusable checks -------------------------------------------------------------------------------
def _first(mask: np.ndarray) -> int | None:
    idx = np.flatnonzero(mask)
    return int(idx[0]) if idx.size else None


def no_collision(r: ManeuverResult) -> str | None:
    n = r.summary.collisions
    if n:
        return f"{n} collision(s); min true gap {r.summary.min_gap_m:.2f} m"
    return None


def no_red_violation(r: ManeuverResult) -> str | None:
    n = r.summary.red_light_violations
    if n:
        return f"{n} red-light violation(s): {r.summary.red_light_violation_events}"
    return None


def min_gap_at_least(bound_m: float) -> Check:
    def check(r: ManeuverResult) -> str | None:
        gap = r.col("gap_m")
        if not np.isfinite(gap).any():
            return "no lead was ever present"
        k = int(np.nanargmin(gap))
        if gap[k] < bound_m:
            return f"min true gap {gap[k]:.2f} m at t={r.col('t_s')[k]:.1f} s < {bound_m:.2f} m"
        return None

    return check


def stopped_before_line(max_m: float, signal_index: int = 0, stopped_mps: float = 0.1) -> Check:
    """At the end: standing (v < stopped_mps) with 0 <= line - front bumper <= max_m."""

    def check(r: ManeuverResult) -> str | None:
        line = r.scenario.signals[signal_index].position_m
        v_end, s_end = r.summary.final_speed_mps, r.final_s_m
        d = line - s_end
        problems = []
        if v_end >= stopped_mps:
            problems.append(f"still moving at {v_end:.2f} m/s (>= {stopped_mps} m/s)")
        if not 0.0 <= d <= max_m:
            problems.append(f"stopped {d:.2f} m before the line (allowed 0..{max_m} m)")
        return "; ".join(problems) or None

    return check


def crossed_line(signal_index: int = 0) -> Check:
    def check(r: ManeuverResult) -> str | None:
        line = r.scenario.signals[signal_index].position_m
        s_max = r.col("s_m").max()
        if s_max <= line:
            return f"never crossed the line at {line:.0f} m (furthest {s_max:.1f} m)"
        return None

    return check


def no_stop(r: ManeuverResult) -> str | None:
    n = r.summary.stops
    return f"{n} stop(s)" if n else None


def min_accel_at_least(bound_mps2: float) -> Check:
    def check(r: ManeuverResult) -> str | None:
        a = r.col("a_mps2")
        k = int(np.argmin(a))
        if a[k] < bound_mps2:
            return f"accel {a[k]:.2f} m/s^2 at t={r.col('t_s')[k]:.1f} s < {bound_mps2} m/s^2"
        return None

    return check


def abs_accel_at_most(bound_mps2: float) -> Check:
    def check(r: ManeuverResult) -> str | None:
        a = r.col("a_mps2")
        k = int(np.argmax(np.abs(a)))
        if abs(a[k]) > bound_mps2:
            return (
                f"|accel| {abs(a[k]):.2f} m/s^2 at t={r.col('t_s')[k]:.1f} s > {bound_mps2} m/s^2"
            )
        return None

    return check


def never_past_line_on_red(signal_index: int = 0) -> Check:
    """No step in red with the front bumper past the line, unless it crossed before the red."""

    def check(r: ManeuverResult) -> str | None:
        line = r.scenario.signals[signal_index].position_m
        s, t, ph = r.col("s_m"), r.col("t_s"), r.phase(signal_index)
        k_cross = _first(s > line)
        if k_cross is None:
            return None
        if ph[k_cross] == int(Phase.RED):
            return f"front bumper past the line at {line:.0f} m while red at t={t[k_cross]:.1f} s"
        return None

    return check


def min_speed_before_line_at_least(bound_mps: float, signal_index: int = 0) -> Check:
    def check(r: ManeuverResult) -> str | None:
        line = r.scenario.signals[signal_index].position_m
        before = r.col("s_m") <= line
        v = r.col("v_mps")[before]
        if v.size and v.min() < bound_mps:
            k = int(np.argmin(v))
            t_k = r.col("t_s")[before][k]
            return f"slowed to {v[k]:.2f} m/s at t={t_k:.1f} s on the approach (< {bound_mps:.2f})"
        return None

    return check
