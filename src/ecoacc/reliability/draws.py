"""What a reliability campaign draws: random corridors, signal timings, traffic and faults.

Each function takes the base scenario and a ``numpy`` generator (one per run, see
:func:`~ecoacc.reliability.campaign.campaign_specs`); :data:`DRAWS` says, per traffic mode, how
a run is drawn.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ecoacc.choices import CAMPAIGN_TRAFFIC_MODES
from ecoacc.config.scenario import GradeProfile, Pmf, RoadConfig, Scenario, SignalConfig, SpeedZone, TrafficEvent
from ecoacc.envs.sumo import build as sumo_build
from ecoacc.envs.sumo import network as sumo_net
from ecoacc.errors import ConfigError
from ecoacc.reliability.faults import FaultSpec

SIGNALS_PER_ROAD = (1, 4)  # [-] range of the number of signals
FIRST_SIGNAL_M = (40.0, 200.0)  # [m] range of the first stop line's distance from the start
CLOSE_SIGNAL_PROB = 0.3  # [-] probability that a stop line follows the previous one closely
CLOSE_SPACING_M = (15.0, 60.0)  # [m] range of a close spacing (a double intersection)
SPACING_M = (120.0, 450.0)  # [m] range of the other spacings
LAST_SIGNAL_BEFORE_END_M = (40.0, 250.0)  # [m] range of the road left after the last stop line
CYCLE_S = (60.0, 120.0)  # [s] range of cycle lengths
RED_FRACTION = (0.3, 0.5)  # [-] range of red / cycle
YELLOW_S = (2.5, 6.0)  # [s] range of yellows
ADAPTIVE_PROB = 0.3  # [-] probability that a signal is adaptive
STRETCH_PROB = 0.5  # [-] probability that an adaptive signal stretches its cycle (else fixed-cycle)
RED_EXTENSION_S = Pmf(values=(0.0, 4.0, 8.0), probs=(0.5, 0.3, 0.2))  # adaptive signals' red extension
SPEED_LIMIT_MPS = (8.0, 30.0)  # [m/s] range of speed limits
GRADE_PROB = 0.5  # [-] probability that a road has a grade profile
GRADE_POINTS = (2, 6)  # [-] range of the number of grade breakpoints
GRADE_PERCENT = (-10.0, 10.0)  # [%] range of grades at the breakpoints
ZONE_PROB = 0.4  # [-] probability that a road has speed zones
ZONES_PER_ROAD = (1, 2)  # [-] range of the number of zones
ZONE_LENGTH_M = (60.0, 400.0)  # [m] range of a zone's length
ZONE_LIMIT_FACTOR = (0.4, 1.4)  # [-] zone limit = road limit x this (within ZONE_LIMIT_MPS)
ZONE_LIMIT_MPS = (5.0, 30.0)  # [m/s] range of zone limits
SCRIPTED_CUT_IN_PROB = 0.3  # [-] probability of a scripted cut-in (at any speed, any gap)
SCRIPTED_CUT_IN_GAP_M = (2.0, 30.0)  # [m] range of its gap
SPAT_FROM_START_PROB = 0.3  # [-] probability that a SPaT outage starts at t = 0 (never received)
DENSITY_VEH_PER_KM = (0.0, 30.0)  # [veh/km] range of initial densities
CUT_IN_RATE_PER_KM = (0.0, 1.0)  # [1/km] range of random cut-in rates
ECO_ACC_PROB = 0.7  # [-] probability of the eco-acc controller (else acc-only)
FAULT_FAMILY_PROB = 0.35  # [-] probability that a fault family joins a run
FAULT_START_S = (0.0, 45.0)  # [s] range of outage / burst start times
TIME_LIMIT_MARGIN_S = 90.0  # [s] time limit = free-flow time + every red + this
SUMO_YELLOW_S = (3.0, 4.5)  # [s] range of yellows on the SUMO corridor (its network's programs)
SUMO_RANDOM_ROAD_PROB = 0.5  # [-] probability that a SUMO run draws its road too (else the base's network)
SUMO_ACTUATED_PROB = 0.3  # [-] probability that a SUMO run has actuated (else fixed-time) programs
SUMO_DEMAND_SCALE = (0.25, 1.25)  # [-] range of SUMO's demand factor (--scale) on the evening peak
SUMO_RED_EXTENSION_S = Pmf(values=(0.0, 5.0, 10.0, 15.0), probs=(0.4, 0.3, 0.2, 0.1))  # assumed
# red extension of SUMO's actuated signals as the planner models it (the bound is SUMO's
# ACTUATED_MAX_EXTENSION_S; the actual extension depends on the side-street arrivals)
GREEN_SLACK_S = 1.0  # [s] campaign signals: green >= worst queue delay (+ red extension) + this
SUMO_FIXED_OPTIONS = ("net_file", "route_file")  # SumoOptions a spec cannot set
# where a run's planner takes its queue-delay PMFs from: "scenario" (the spec's scenario as
# drawn) or "learned" (SUMO only: from the drawn corridor's own history, its programs and demand,
# :mod:`ecoacc.history.queue_history`)
QUEUE_DELAY_SOURCES = ("scenario", "learned")
FAULT_MENU = {
    "spat_latency": {"spat_latency_s": (0.0015, 0.07, 0.15)},
    "spat_loss": {"spat_loss_prob": (0.1, 0.3, 0.5)},
    "spat_outage": {"spat_outage_s": (1.0, 3.0, 10.0)},
    "spat_timing": {"spat_timing_mae_s": (1.1,)},
    "radar": {"radar_gap_noise_std_m": (0.3,), "radar_speed_noise_std_mps": (0.2,), "radar_dropout_prob": (0.02,)},
    "mpc_rate": {"mpc_failure_prob": (0.01, 0.1)},
    "mpc_burst": {"mpc_burst_s": (0.5, 1.0, 2.0)},
    "invalid_values": {"invalid_value_prob": (0.02,)},
}


def _u(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(rng.uniform(*lo_hi))


def _shortest_cycle_s(worst_delay_s: float, yellow_s: float, red_fraction: float) -> float:
    """The shortest cycle whose green outlasts ``worst_delay_s`` by ``GREEN_SLACK_S``."""
    return (worst_delay_s + GREEN_SLACK_S + yellow_s) / (1.0 - red_fraction)


def _positions_m(rng: np.random.Generator) -> tuple[list[float], float]:
    """Stop-line positions and the road length: close and far spacings mixed."""
    n = int(rng.integers(SIGNALS_PER_ROAD[0], SIGNALS_PER_ROAD[1] + 1))
    pos = [round(_u(rng, FIRST_SIGNAL_M), 1)]
    for _ in range(n - 1):
        gap = _u(rng, CLOSE_SPACING_M) if rng.random() < CLOSE_SIGNAL_PROB else _u(rng, SPACING_M)
        pos.append(round(pos[-1] + gap, 1))
    return pos, round(pos[-1] + _u(rng, LAST_SIGNAL_BEFORE_END_M), 1)


def _grade(rng: np.random.Generator, length_m: float) -> GradeProfile | None:
    if rng.random() >= GRADE_PROB:
        return None
    n = int(rng.integers(GRADE_POINTS[0], GRADE_POINTS[1] + 1))
    pos = np.unique(np.round(np.sort(rng.uniform(0.0, length_m, n)), 1))
    pct = np.round(rng.uniform(*GRADE_PERCENT, len(pos)), 2)
    return GradeProfile(positions_m=tuple(map(float, pos)), grade_percent=tuple(map(float, pct)))


def _zones(rng: np.random.Generator, length_m: float, limit_mps: float) -> tuple[SpeedZone, ...]:
    """Non-overlapping zones, lower and higher than the road's limit."""
    if rng.random() >= ZONE_PROB:
        return ()
    zones: list[SpeedZone] = []
    for _ in range(int(rng.integers(ZONES_PER_ROAD[0], ZONES_PER_ROAD[1] + 1))):
        zl = min(_u(rng, ZONE_LENGTH_M), 0.5 * length_m)
        start = round(float(rng.uniform(0.0, length_m - zl)), 1)
        end = round(min(start + zl, length_m), 1)
        if end <= start or any(start < z.end_m and z.start_m < end for z in zones):
            continue
        lim = float(np.clip(limit_mps * _u(rng, ZONE_LIMIT_FACTOR), *ZONE_LIMIT_MPS))
        zones.append(SpeedZone(start_m=start, end_m=end, limit_mps=round(lim, 2)))
    return tuple(sorted(zones, key=lambda z: z.start_m))


def random_corridor(base: Scenario, rng: np.random.Generator) -> tuple[Scenario, float]:
    """A random corridor on the base scenario's vehicle and settings; ``(scenario, time limit)``.

    It draws from the whole scenario schema: 1-4 signals, close ones (15-60 m) among them,
    fixed-time, adaptive and stretch programs, yellows 2.5-6 s, speed limits 8-30 m/s, grade
    profiles up to +-10 %, lower and higher speed zones, random and scripted cut-ins.
    """
    positions, length = _positions_m(rng)
    qd = base.signals[0].queue_delay_s if base.signals else Pmf()
    signals = []
    reds = 0.0
    for k, pos in enumerate(positions):
        cycle = round(_u(rng, CYCLE_S), 1)
        red_frac = _u(rng, RED_FRACTION)
        yellow = round(_u(rng, YELLOW_S), 1)
        adaptive = bool(rng.random() < ADAPTIVE_PROB)
        stretch = adaptive and bool(rng.random() < STRETCH_PROB)
        # the green must outlast the worst queue delay (+ extension): stretch a short cycle
        need = _shortest_cycle_s(qd.max + (RED_EXTENSION_S.max if adaptive else 0.0), yellow, red_frac)
        if cycle < need:
            cycle = math.ceil(need * 10.0) / 10.0
        red = round(cycle * red_frac, 1)
        signals.append(
            SignalConfig(
                position_m=pos,
                cycle_s=cycle,
                red_s=red,
                yellow_s=yellow,
                offset_s=round(float(rng.uniform(0.0, cycle)), 1),
                queue_delay_s=qd,
                adaptive=adaptive,
                red_extension_s=RED_EXTENSION_S if adaptive else Pmf(),
                red_extension_model="stretch" if stretch else "fixed-cycle",
                name=f"random signal {k + 1}",
            )
        )
        # the car meets each signal once: its red, yellow and largest extension bound the wait
        reds += red + yellow + (RED_EXTENSION_S.max if adaptive else 0.0)
    limit = round(_u(rng, SPEED_LIMIT_MPS), 2)
    road = RoadConfig(length_m=length, speed_limit_mps=limit, grade=_grade(rng, length),
                      speed_zones=_zones(rng, length, limit))
    t_limit = round(road.free_flow_time_s() + reds + TIME_LIMIT_MARGIN_S, 1)
    events: tuple[TrafficEvent, ...] = ()
    if rng.random() < SCRIPTED_CUT_IN_PROB:
        at = round(float(rng.uniform(0.1, 0.9)) * length, 1)
        events = (TrafficEvent(kind="cut_in", ego_s_m=at, gap_m=round(_u(rng, SCRIPTED_CUT_IN_GAP_M), 1),
                               speed_mps=round(float(rng.uniform(0.0, 1.0)) * road.speed_limit_at(at), 2)),)
    traffic = dataclasses.replace(
        base.traffic,
        cut_in_rate_per_km=round(_u(rng, CUT_IN_RATE_PER_KM), 3),
        desired_speed_mps=min(base.traffic.desired_speed_mps, limit),
        events=events,
    )
    sc = base.replace(
        name=f"{base.name}-random",
        road=road,
        signals=tuple(signals),
        traffic=traffic,
        eco=dataclasses.replace(base.eco, max_travel_time_s=t_limit, final_speed_mps=None),
    )
    return sc, t_limit


def random_sumo_corridor(base: Scenario, rng: np.random.Generator) -> tuple[Scenario, float, dict]:
    """Random timings, program kind and demand in SUMO; ``(scenario, time limit, env_options)``.

    With probability :data:`SUMO_RANDOM_ROAD_PROB` the road is drawn too, as on the built-in
    environment (1-4 stop lines, close pairs among them, limits 8-30 m/s, speed zones, grades:
    SUMO's traffic drives the zones' limits on a flat network, the ego its grade), and SUMO
    runs on a network built for it (cached); otherwise the road and the stop lines are the base
    scenario's. The drawn signals carry the base's queue-delay PMFs (cycled over the new stop
    lines), which size their greens; the spec asks for the draw's own learned PMFs
    (``queue_delays = "learned"``, :data:`QUEUE_DELAY_SOURCES`), which replace them in the
    planner's scenario when the run is played (:func:`~ecoacc.reliability.replay.run_spec`).
    """
    if rng.random() < SUMO_RANDOM_ROAD_PROB and base.signals:
        positions, length = _positions_m(rng)
        limit = round(_u(rng, SPEED_LIMIT_MPS), 2)
        road = RoadConfig(length_m=length, speed_limit_mps=limit, grade=_grade(rng, length),
                          speed_zones=_zones(rng, length, limit))
        sheets = [dataclasses.replace(base.signals[k % len(base.signals)], position_m=p,
                                      name=f"random signal {k + 1}") for k, p in enumerate(positions)]
    else:
        road, sheets = base.road, list(base.signals)
    actuated = bool(rng.random() < SUMO_ACTUATED_PROB)
    ext = SUMO_RED_EXTENSION_S if actuated else Pmf()
    signals = []
    reds = 0.0
    for sig in sheets:
        red_frac = _u(rng, RED_FRACTION)
        yellow = round(_u(rng, SUMO_YELLOW_S), 1)
        need = _shortest_cycle_s(sig.queue_delay_s.max + ext.max, yellow, red_frac)
        cycle = max(round(float(rng.uniform(max(CYCLE_S[0], need), max(CYCLE_S[1], need))), 1),
                    math.ceil(need * 10.0) / 10.0)
        red = round(cycle * red_frac, 1)
        signals.append(
            dataclasses.replace(
                sig,
                cycle_s=cycle,
                red_s=red,
                yellow_s=yellow,
                offset_s=round(float(rng.uniform(0.0, cycle)), 1),
                adaptive=actuated,
                red_extension_s=ext,
                red_extension_model="stretch" if actuated else "fixed-cycle",  # SUMO: uncoordinated
            )
        )
        reds += red + yellow + (sumo_net.ACTUATED_MAX_EXTENSION_S if actuated else 0.0)
    t_limit = round(road.free_flow_time_s() + reds + TIME_LIMIT_MARGIN_S, 1)
    sc = base.replace(
        name=f"{base.name}-random",
        road=road,
        signals=tuple(signals),
        eco=dataclasses.replace(base.eco, max_travel_time_s=t_limit, final_speed_mps=None),
    )
    env_options = {
        "signals": "actuated" if actuated else "fixed",
        "demand_scale": round(_u(rng, SUMO_DEMAND_SCALE), 3),
    }
    return sc, t_limit, env_options


def random_faults(rng: np.random.Generator) -> tuple[list[str], FaultSpec]:
    families = [name for name in FAULT_MENU if rng.random() < FAULT_FAMILY_PROB]
    kw: dict = {}
    for name in families:
        for key, choices in FAULT_MENU[name].items():
            kw[key] = float(choices[int(rng.integers(len(choices)))])
        if name == "spat_outage":  # from t = 0: the guard has never received a message
            start = 0.0 if rng.random() < SPAT_FROM_START_PROB else round(_u(rng, FAULT_START_S), 1)
            kw["spat_outage_start_s"] = start
        if name == "mpc_burst":
            kw["mpc_burst_start_s"] = round(_u(rng, FAULT_START_S), 1)
        if name == "radar":
            kw["radar_dropout_s"] = round(float(rng.uniform(0.2, 1.0)), 1)
    return families, FaultSpec(**kw)


def traffic_error(field: str, value) -> ConfigError:
    return ConfigError(
        field, value, "one of " + ", ".join(map(repr, CAMPAIGN_TRAFFIC_MODES))
        + " (the built-in environment, with or without traffic, or SUMO)",
    )


def _builtin_corridor(base: Scenario, rng: np.random.Generator) -> tuple[Scenario, float, dict | None]:
    sc, t_limit = random_corridor(base, rng)
    return sc, t_limit, None  # the environment options are drawn after the controller


def _builtin_env_options(sc: Scenario, rng: np.random.Generator) -> dict:
    """Initial speed and traffic density. The initial speed is at most the limit at the start
    and one from which the first stop line can still be stopped for at the ACC's design braking
    (``acc.brake_decel_mps2``), and every lower speed zone ahead slowed down for: a run never
    starts in a red-light violation or a speeding it cannot avoid."""
    b = sc.acc.brake_decel_mps2
    v_max = sc.road.speed_limit_at(0.0)
    if sc.signals:
        room = max(sc.signals[0].position_m - sc.acc.stop_margin_m, 0.0)
        v_max = min(v_max, math.sqrt(2.0 * b * room))
    for z in sc.road.speed_zones:  # ... and a lower zone ahead can be slowed down for
        if z.start_m > 0.0:
            v_max = min(v_max, math.sqrt(z.limit_mps**2 + 2.0 * b * z.start_m))
    return {
        "initial_v_mps": round(float(rng.uniform(0.0, v_max)), 2),
        "density_veh_per_km": round(_u(rng, DENSITY_VEH_PER_KM), 2),
    }


def sumo_check(base: Scenario) -> None:
    """The SUMO network of the base scenario, whose stop lines and road every draw keeps: the
    shipped one, or built now (once, cached) so that the worker processes find it."""
    net_file, _ = sumo_build.corridor_files(base)
    sumo_net.check_scenario_fits(sumo_net.load_corridor(net_file), base)


@dataclass(frozen=True)
class _Draws:
    """How a traffic mode's runs are drawn: the base check, the corridor (with the environment
    options when they depend on it only), the environment options after the controller, the
    options a spec may not set, and where the planner's queue delays come from
    (:data:`QUEUE_DELAY_SOURCES`)."""

    check: Callable[[Scenario], None]
    corridor: Callable[[Scenario, np.random.Generator], tuple[Scenario, float, dict | None]]
    env_options: Callable[[Scenario, np.random.Generator], dict] | None
    fixed_options: tuple[str, ...]
    queue_delays: str = "scenario"


DRAWS = {
    "builtin": _Draws(lambda base: None, _builtin_corridor, _builtin_env_options, ("events",)),
    "none": _Draws(lambda base: None, _builtin_corridor, _builtin_env_options, ("events",)),
    "sumo": _Draws(sumo_check, random_sumo_corridor, None, SUMO_FIXED_OPTIONS, queue_delays="learned"),
}
