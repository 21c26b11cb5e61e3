"""Scenario configuration: frozen dataclasses, validated on construction, loaded from TOML.

A scenario is a corridor (``[road]``), its signals (``[[signals]]``), the ego vehicle
(``[vehicle]``, paper eq. 1-2), the eco-driving planner settings (``[eco]``, eq. 3-12), the
ACC settings (``[acc]``, eq. 13-19) and the built-in traffic settings (``[traffic]``).

Signal convention (all signals): cycle time ``c = (t - offset_s) mod cycle_s``; green for
``c`` in ``[0, cycle_s - yellow_s - red_s)``, then yellow for ``yellow_s``, then red for
``red_s``. ``queue_delay_s`` is the empirical PMF of alpha, the delay after green onset before
the vehicle can cross (paper eq. 10-11). An ``adaptive`` signal additionally extends its red by
a random ``red_extension_s`` drawn once per cycle (the cycle length stays fixed, so the green
of that cycle starts later by the same amount). A signal's ``control`` says how the built-in
environment runs it: by that sheet (``"fixed"``), or detector-actuated (``"actuated"``,
``"coordinated"``, with its ``[signals.actuation]`` table; :mod:`ecoacc.models.actuated`).

Load with :func:`load_scenario` (a built-in name such as ``"arcadia"`` or a path).

Size: over 600 lines on purpose: the whole schema of a scenario file in one module, as a user
reads it (every table, its fields with units and bounds, and the checks across tables); split,
the cross-table checks would import each other's modules.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w

from ecoacc.choices import QP_SOLVERS, RED_EXTENSION_MODELS, SEE_QUEUES, SIGNAL_CONTROLS, TRADE_OFFS
from ecoacc.config.extends import resolve_extends
from ecoacc.config.schema import field, from_mapping, to_mapping
from ecoacc.errors import ConfigError

PROB_SUM_TOL = 1e-6  # [-] tolerance on a PMF's total probability
MAX_SIGNAL_CYCLES = 1e6  # [-] all signals together run at most this many cycles within t_f
BUILTIN_SCENARIOS = ("arcadia", "arcadia_sumo")


@dataclass(frozen=True, kw_only=True)
class Pmf:
    """An empirical probability mass function of a non-negative delay [s]."""

    values: tuple[float, ...] = field((0.0,), doc="support points [s], >= 0", ge=0.0)
    probs: tuple[float, ...] = field((1.0,), doc="probabilities, same length, summing to 1", ge=0.0)

    def __post_init__(self) -> None:
        if len(self.values) == 0:
            raise ConfigError("values", list(self.values), "a non-empty array")
        if len(self.values) != len(self.probs):
            raise ConfigError(
                "probs", list(self.probs), f"an array of the same length as values ({len(self.values)})"
            )
        total = math.fsum(self.probs)
        if abs(total - 1.0) > PROB_SUM_TOL:
            raise ConfigError("probs", list(self.probs), f"probabilities summing to 1 (sum is {total:.6g})")

    @property
    def mean(self) -> float:
        return math.fsum(v * p for v, p in zip(self.values, self.probs, strict=True))

    @property
    def std(self) -> float:
        m = self.mean
        return math.sqrt(math.fsum(p * (v - m) ** 2 for v, p in zip(self.values, self.probs, strict=True)))

    @property
    def max(self) -> float:
        return max(v for v, p in zip(self.values, self.probs, strict=True) if p > 0)


@dataclass(frozen=True, kw_only=True)
class SpeedZone:
    """A stretch of road with its own speed limit."""

    start_m: float = field(doc="zone start [m]", ge=0.0)
    end_m: float = field(doc="zone end [m]", gt=0.0)
    limit_mps: float = field(doc="speed limit in the zone [m/s]", gt=0.0, le=70.0)

    def __post_init__(self) -> None:
        if self.end_m <= self.start_m:
            raise ConfigError("end_m", self.end_m, f"a position > start_m ({self.start_m})")


@dataclass(frozen=True, kw_only=True)
class GradeProfile:
    """Road grade, piecewise linear between the given positions (constant beyond them)."""

    positions_m: tuple[float, ...] = field(doc="increasing positions [m]", ge=0.0)
    grade_percent: tuple[float, ...] = field(doc="grade at each position [%], uphill > 0", ge=-15.0, le=15.0)

    def __post_init__(self) -> None:
        if len(self.positions_m) == 0 or len(self.positions_m) != len(self.grade_percent):
            raise ConfigError(
                "grade_percent", list(self.grade_percent), "a non-empty array as long as positions_m"
            )
        if any(b <= a for a, b in zip(self.positions_m, self.positions_m[1:], strict=False)):
            raise ConfigError("positions_m", list(self.positions_m), "strictly increasing positions")


@dataclass(frozen=True, kw_only=True)
class RoadConfig:
    """The corridor: one lane of a given length."""

    length_m: float = field(doc="length of the route [m]", gt=0.0, le=100_000.0)
    speed_limit_mps: float = field(doc="default speed limit [m/s]", gt=0.0, le=70.0)
    speed_zones: tuple[SpeedZone, ...] = field((), doc="optional per-segment limits overriding the default")
    grade: GradeProfile | None = field(None, doc="optional grade profile (default flat)")

    def __post_init__(self) -> None:
        for i, z in enumerate(self.speed_zones):
            if z.end_m > self.length_m:
                raise ConfigError(f"speed_zones[{i}].end_m", z.end_m, f"a position <= length_m ({self.length_m})")

    def speed_limit_at(self, s_m: float) -> float:
        """Speed limit [m/s] at position ``s_m`` (the last matching zone wins)."""
        limit = self.speed_limit_mps
        for z in self.speed_zones:
            if z.start_m <= s_m < z.end_m or (s_m == z.end_m == self.length_m):
                limit = z.limit_mps
        return limit

    def grade_rad_at(self, s_m: float) -> float:
        """Road grade angle [rad] at ``s_m`` (positive uphill)."""
        if self.grade is None:
            return 0.0
        pos, pct = self.grade.positions_m, self.grade.grade_percent
        if s_m <= pos[0]:
            g = pct[0]
        elif s_m >= pos[-1]:
            g = pct[-1]
        else:
            i = next(k for k in range(len(pos) - 1) if pos[k] <= s_m <= pos[k + 1])
            w = (s_m - pos[i]) / (pos[i + 1] - pos[i])
            g = pct[i] + w * (pct[i + 1] - pct[i])
        return math.atan(g / 100.0)

    def grade_range_rad(self, s0_m: float | None = None, s1_m: float | None = None) -> tuple[float, float]:
        """``(min, max)`` grade angle [rad] over ``[s0_m, s1_m]`` (default: the whole road).

        Exact for the piecewise-linear profile: its extremes lie at the ends or at breakpoints.
        """
        if self.grade is None:
            return 0.0, 0.0
        lo = 0.0 if s0_m is None else s0_m
        hi = self.length_m if s1_m is None else s1_m
        pts = [lo, hi, *(p for p in self.grade.positions_m if lo < p < hi)]
        grades = [self.grade_rad_at(p) for p in pts]
        return min(grades), max(grades)

    def speed_limit_changes(self) -> tuple[float, ...]:
        """Positions [m] where the speed limit may change (the zones' starts and ends), sorted."""
        return tuple(sorted({p for z in self.speed_zones for p in (z.start_m, z.end_m)}))

    def free_flow_time_s(self) -> float:
        """Time to drive the road at its local limits [s] (zones included, no accelerations)."""
        edges = sorted({0.0, self.length_m, *self.speed_limit_changes()})
        return sum((b - a) / self.speed_limit_at(0.5 * (a + b)) for a, b in zip(edges, edges[1:], strict=False))


@dataclass(frozen=True, kw_only=True)
class ActuationConfig:
    """The detector-actuated timing of a signal (``control = "actuated"`` or ``"coordinated"``).

    Two phases: the corridor's through movement ("main", the ego's) and one cross street
    ("side"). The main red is the side green plus ``side_clearance_s``. An unset (``None``) time
    is taken from the timing sheet: the max-out times are the sheet's green and red, so a
    saturated actuated signal runs the sheet's cycle. Detector actuations arrive as Poisson
    streams of ``main_flow_vph`` and ``side_flow_vph`` (seeded; independent of the simulated
    vehicles, so every controller compared meets the same signal timing).
    """

    min_green_s: float | None = field(None, doc="main minimum green (default: min(10 s, the sheet's green)) [s]",
                                      gt=0.0, le=600.0)
    max_green_s: float | None = field(
        None, doc="main maximum green after a side call (actuated; default: the sheet's green) [s]", gt=0.0, le=600.0)
    side_min_green_s: float | None = field(
        None, doc="side minimum green (default: min(5 s, the side maximum)) [s]", gt=0.0, le=600.0)
    side_max_green_s: float | None = field(
        None, doc="side maximum green (default: the sheet's red less side_clearance_s) [s]", gt=0.0, le=600.0)
    side_clearance_s: float = field(
        4.0, doc="the part of the main red that is not side green (side yellow and all-reds) [s]", ge=0.0, le=60.0)
    passage_s: float = field(3.0, doc="passage time (unit extension): a phase gaps out after this long "
                             "without an actuation [s]", gt=0.0, le=30.0)
    main_flow_vph: float = field(600.0, doc="actuations of the main detectors [veh/h]", ge=0.0, le=10_000.0)
    side_flow_vph: float = field(300.0, doc="actuations of the side detectors [veh/h]", ge=0.0, le=10_000.0)


@dataclass(frozen=True, kw_only=True)
class SignalConfig:
    """A signalised intersection (fixed-time or adaptive, or actuated in the built-in environment)."""

    position_m: float = field(doc="stop line position along the route [m]", gt=0.0)
    cycle_s: float = field(doc="cycle length [s]", gt=0.0, le=600.0)
    red_s: float = field(doc="red duration [s]", gt=0.0)
    yellow_s: float = field(doc="yellow duration [s]", gt=0.0)
    offset_s: float = field(0.0, doc="time of the green onset of cycle 0 [s] (within +-1e6 s)", ge=-1e6, le=1e6)
    queue_delay_s: Pmf = field(Pmf(), doc="PMF of the delay after green onset before crossing (alpha, eq. 10)")
    name: str = field("", doc="label, e.g. the cross street")
    adaptive: bool = field(False, doc="if true the red is extended by a random red_extension_s per cycle")
    red_extension_s: Pmf = field(Pmf(), doc="PMF of the per-cycle red extension of an adaptive signal [s]")
    red_extension_model: str = field(
        "fixed-cycle",
        doc="how a red extension moves an adaptive signal's schedule: 'fixed-cycle' (the paper's model: "
            "cycle starts stay on the offset + n cycle_s grid, the extension delays the green onset and "
            "shortens that green) or 'stretch' (an uncoordinated actuated controller such as SUMO's: the "
            "green keeps its length and every later cycle starts later by the extension)",
        choices=RED_EXTENSION_MODELS,
    )
    control: str = field(
        "fixed",
        doc="how the built-in environment runs the signal: 'fixed' (the timing sheet, with the red extensions "
            "of an adaptive signal), 'actuated' (fully actuated: gap-out and max-out on both phases, no cycle) "
            "or 'coordinated' (coordinated-actuated: the sheet's cycle and offset, the main green ends at its "
            "yield point, the side green gaps out early or is forced off; see ecoacc.models.actuated)",
        choices=SIGNAL_CONTROLS,
    )
    actuation: ActuationConfig = field(ActuationConfig(), doc="detector-actuated timing (control 'actuated' "
                                       "or 'coordinated')")
    source: str = field("", doc="where the numbers come from")

    def __post_init__(self) -> None:
        if self.control not in SIGNAL_CONTROLS:
            raise ConfigError("control", self.control, "one of " + ", ".join(map(repr, SIGNAL_CONTROLS)))
        if self.control != "fixed":
            self.actuated_times()  # validates the actuation against the sheet
        if self.red_extension_model not in RED_EXTENSION_MODELS:
            raise ConfigError("red_extension_model", self.red_extension_model,
                              "one of " + ", ".join(map(repr, RED_EXTENSION_MODELS)))
        if self.red_s + self.yellow_s >= self.cycle_s:
            raise ConfigError(
                "red_s", self.red_s,
                f"red_s + yellow_s < cycle_s ({self.cycle_s}); got red_s + yellow_s = {self.red_s + self.yellow_s}",
            )
        green = self.green_s
        worst = self.queue_delay_s.max + (self.red_extension_s.max if self.adaptive else 0.0)
        if worst >= green:
            raise ConfigError(
                "queue_delay_s.values", list(self.queue_delay_s.values),
                f"delays (plus red extension) shorter than the green duration {green:g} s",
            )

    def actuated_times(self) -> dict[str, float]:
        """The actuation's times with the sheet's defaults filled in [s] (see :class:`ActuationConfig`).

        Raises
        ------
        ConfigError
            If they are inconsistent (a minimum above its maximum, a clearance that leaves no
            side green, a coordinated side maximum that overruns the cycle).
        """
        a = self.actuation
        if a.side_clearance_s >= self.red_s:
            raise ConfigError("actuation.side_clearance_s", a.side_clearance_s,
                              f"a clearance < red_s ({self.red_s:g} s): the red holds the side green and its clearance")
        side_max = a.side_max_green_s if a.side_max_green_s is not None else self.red_s - a.side_clearance_s
        side_min = a.side_min_green_s if a.side_min_green_s is not None else min(5.0, side_max)
        main_max = a.max_green_s if a.max_green_s is not None else self.green_s
        main_min = a.min_green_s if a.min_green_s is not None else min(10.0, self.green_s)
        for name, lo, hi in (("min_green_s", main_min, main_max), ("side_min_green_s", side_min, side_max)):
            if lo > hi:
                other = name.replace("min", "max")
                raise ConfigError(f"actuation.{name}", lo, f"a time <= actuation.{other} ({hi:g} s)")
        if self.control == "coordinated" and side_max + a.side_clearance_s > self.red_s + 1e-9:
            raise ConfigError(
                "actuation.side_max_green_s", side_max,
                f"a coordinated side maximum <= red_s - side_clearance_s ({self.red_s - a.side_clearance_s:g} s): "
                "the side is forced off so that the main green starts on the sheet's schedule at the latest")
        return {"min_green_s": main_min, "max_green_s": main_max, "side_min_green_s": side_min,
                "side_max_green_s": side_max, "side_clearance_s": a.side_clearance_s, "passage_s": a.passage_s,
                "main_flow_vph": a.main_flow_vph, "side_flow_vph": a.side_flow_vph}

    @property
    def stretches_cycle(self) -> bool:
        """An adaptive signal whose red extensions stretch the cycle (``"stretch"``)."""
        return self.adaptive and self.red_extension_model == "stretch"

    @property
    def green_s(self) -> float:
        """Nominal green duration [s]."""
        return self.cycle_s - self.red_s - self.yellow_s

    def alpha_pmf(self) -> Pmf:
        """PMF of the total delay after *nominal* green onset: queue delay (+ red extension)."""
        if not self.adaptive:
            return self.queue_delay_s
        acc: dict[float, float] = {}
        for v1, p1 in zip(self.queue_delay_s.values, self.queue_delay_s.probs, strict=True):
            for v2, p2 in zip(self.red_extension_s.values, self.red_extension_s.probs, strict=True):
                key = round(v1 + v2, 9)
                acc[key] = acc.get(key, 0.0) + p1 * p2
        vals = sorted(acc)
        probs = [acc[v] for v in vals]
        total = math.fsum(probs)
        return Pmf(values=tuple(vals), probs=tuple(p / total for p in probs))


@dataclass(frozen=True, kw_only=True)
class VehicleConfig:
    """Ego vehicle parameters of eq. 1-2 (SI units in every key)."""

    mass_kg: float = field(doc="vehicle mass incl. cargo [kg]", gt=0.0, le=60_000.0)
    drag_coef: float = field(doc="aerodynamic drag coefficient C_d [-]", gt=0.0, le=2.0)
    frontal_area_m2: float = field(doc="frontal area A [m^2]", gt=0.0, le=20.0)
    wheel_radius_m: float = field(doc="wheel rolling radius R_w [m]", gt=0.05, le=2.0)
    rolling_coef: float = field(doc="rolling resistance C_r1 [-]", ge=0.0, le=0.1)
    rolling_coef_speed_spm: float = field(0.0, doc="speed term C_r2 of C_r = C_r1 + C_r2 v [s/m]", ge=0.0, le=0.01)
    air_density_kgpm3: float = field(1.2, doc="air density rho [kg/m^3]", gt=0.5, le=1.5)
    wheel_torque_max_nm: float = field(
        doc="max wheel torque T_w^max = r_gb T_eng^max / R_w ... at the wheels [N*m]",
        gt=0.0)
    wheel_torque_min_nm: float = field(doc="min (braking) wheel torque T_w^min, negative [N*m]", lt=0.0)
    power_max_w: float = field(doc="max tractive power at the wheels [W]", gt=0.0)
    accel_max_mps2: float = field(2.0, doc="max acceleration used by the planner [m/s^2]", gt=0.0, le=10.0)
    accel_min_mps2: float = field(
        -2.5,
        doc="min (comfort braking) acceleration used by the planner [m/s^2]",
        lt=0.0, ge=-10.0)
    length_m: float = field(4.86, doc="vehicle length [m] (radar gap is bumper to bumper)", gt=0.0, le=25.0)
    source: str = field("", doc="where the numbers come from")

    def __post_init__(self) -> None:
        a_dec = self.wheel_torque_min_nm / (self.mass_kg * self.wheel_radius_m)
        if a_dec > self.accel_min_mps2:
            raise ConfigError(
                "accel_min_mps2", self.accel_min_mps2,
                f"a deceleration the brakes can deliver (>= {a_dec:.3g} m/s^2 from wheel_torque_min_nm)",
            )


@dataclass(frozen=True, kw_only=True)
class EcoConfig:
    """Eco-driving planner settings (paper eq. 3-12)."""

    trade_off: str = field(
        "time-budget",
        doc="time-budget: minimise eq. 4 subject to arriving within max_delay_pct of the fastest "
            "plan; lambda: eq. 4 alone (the paper's, for the Pareto study)",
        choices=TRADE_OFFS)
    max_delay_pct: float = field(
        1.5,
        doc="time budget: arrive at most this much later than the fastest plan that meets every "
            "chance constraint [%]",
        ge=0.0, le=100.0)
    lam: float = field(
        5.0, key="lambda",
        doc="travel-time weight lambda of eq. 4 [kN^2 m^2 per s^2 of stage time; docs/scenarios.md, conventions]",
        ge=0.0, le=1000.0)
    energy_weight: float = field(
        30.0,
        doc="weight of the positive wheel work in the planner's stage cost, added to eq. 4 "
            "[cost units per kJ]; eq. 4 alone charges braking almost nothing, so on grades a "
            "plan may brake away energy it paid for",
        ge=0.0, le=1000.0)
    yellow_margin_s: float = field(
        1.0,
        doc="a plan may cross a stop line on yellow up to this long before red; the ACC goes on "
            "yellow when it clears the line half this margin before red [s]",
        ge=0.0, le=10.0)
    reliability: float = field(
        0.8,
        doc="chance-constraint reliability eta: P(can cross) >= eta (docs/results.md, safety "
            "campaigns, compares 0.7, 0.8 and 0.9)",
        ge=0.0, le=1.0)
    crossing_hold_s: float | None = field(
        None,
        doc="no crossing window opens earlier than this after its green onset (default: "
            "acc.green_margin_s + acc.dt_s, the earliest the ACC crosses a line it approached on "
            "red; set it for another ACC) [s]",
        ge=0.0, le=30.0)
    see_queues: str = field(
        "shorter",
        doc="condition the next signal's queue delay on the ego's radar (an empty lane up to the "
            "stop line: none, a standing queue: the discharge of its length; never less than "
            "acc.green_margin_s): shorter: only where that is shorter than the learned delay; "
            "all: both ways; off: the learned delay alone (also at every other signal and cycle)",
        choices=SEE_QUEUES)
    ds_m: float = field(
        10.0,
        doc="max space step of the DP [m] (stages also break at every stop line)",
        gt=0.0, le=100.0)
    dv_mps: float = field(0.2, doc="largest speed grid step; the step used is the largest at most this that "
                                   "puts the road's highest limit on the grid [m/s]", gt=0.0, le=5.0)
    move_stages_max: int = field(
        4,
        doc="longest constant-acceleration move of the DP [stages]: besides one-stage moves to any "
            "grid speed, moves over 2..this many stages to the next grid speed down or up (gentle "
            "accelerations and coasting; 1 = one-stage moves only)",
        ge=1, le=8)
    dt_s: float = field(0.25, doc="time grid step of the value function [s]", gt=0.0, le=10.0)
    max_travel_time_s: float = field(
        400.0, doc="t_f: arrival at the road end no later than this [s] (at most a day)", gt=0.0, le=86_400.0)
    min_speed_mps: float = field(0.6, doc="v_min of the planner after the start [m/s]", gt=0.0)
    max_wait_s: float = field(
        120.0,
        doc="longest wait that a plan from a standing car (at most 0.05 m/s: at a red line or in "
            "a queue) may begin with before it moves off [s], in whole steps of dt_s; 0: every plan "
            "moves off at once (between 0 and dt_s: refused)",
        ge=0.0, le=600.0)
    final_speed_mps: float | None = field(None, doc="speed at the road end (default: the limit there) [m/s]", ge=0.0)
    replan_period_s: float = field(2.0, doc="online re-solve period of the closed loop [s]", gt=0.0)
    planner_latency_s: float = field(
        0.4,
        doc="solve latency modelled in simulated time by the deterministic loop (the realtime mode "
            "measures it) [s]",
        ge=0.0, le=30.0)
    memory_limit_gib: float = field(
        2.0,
        doc="largest planner (grid and value function, estimated before it is built) [GiB]; a "
            "scenario whose planner would need more is refused with the estimate",
        gt=0.0, le=1024.0)

    def __post_init__(self) -> None:
        # a wait is a whole number of time cells (ecoacc.planning.kernel.lookahead): a shorter one
        # would be no wait at all, silently
        if 0.0 < self.max_wait_s < self.dt_s:
            raise ConfigError("max_wait_s", self.max_wait_s,
                              f"0 (no wait) or at least eco.dt_s ({self.dt_s:g} s), the planner's time step")


@dataclass(frozen=True, kw_only=True)
class AccConfig:
    """ACC MPC settings (paper eq. 13-19)."""

    dt_s: float = field(0.2, doc="MPC sampling time t_s [s]", gt=0.0, le=1.0)
    horizon_steps: int = field(40, doc="prediction horizon N_p [steps]", ge=2, le=400)
    w_v: float = field(1.0, doc="speed tracking weight W_v [1/(m/s)^2]", ge=0.0)
    w_u: float = field(0.05, doc="input weight W_u [1/(kN*m)^2]", ge=0.0)
    w_du: float = field(2.0, doc="input-rate (jerk) weight W_du [1/(kN*m)^2]", ge=0.0)
    w_phi: float = field(1000.0, doc="yellow slack weight W_phi [1/m^2]", ge=0.0)
    d_min_m: float = field(3.0, doc="minimum gap to the front vehicle d_min [m]", gt=0.0)
    time_gap_s: float = field(1.0, doc="desired time gap used to shape the following reference [s]", ge=0.0)
    v_min_mps: float = field(0.0, doc="v_min of the MPC [m/s]", ge=0.0)
    brake_decel_mps2: float = field(4.0, doc="deceleration of the deterministic braking fallback [m/s^2]", gt=0.0)
    max_solve_ms: float = field(20.0, doc="a solve slower than this is treated as late [ms]", gt=0.0)
    terminal_decel_mps2: float = field(
        5.0,
        doc="ego deceleration behind the invariant sets C_TL, C_f (< brake limit) [m/s^2]",
        gt=0.0, le=10.0)
    set_segments: int = field(
        8,
        doc="chords of the piecewise-linear stopping-distance bound of C_TL, C_f [-]",
        ge=1, le=64)
    lead_decel_max_mps2: float = field(
        6.0,
        doc="assumed maximum deceleration of the lead vehicle (C_f) [m/s^2]",
        gt=0.0, le=12.0)
    comfort_decel_mps2: float = field(
        2.0,
        doc="deceleration of the comfort braking envelope shaping v_ref [m/s^2]",
        gt=0.0, le=10.0)
    yellow_decel_mps2: float = field(
        3.5,
        doc="on yellow, stop if this deceleration suffices, else go [m/s^2]",
        gt=0.0, le=10.0)
    stop_margin_m: float = field(1.0, doc="target standstill distance before the stop line [m]", ge=0.0, le=20.0)
    clear_margin_m: float = field(
        1.0,
        doc="on a go decision, be this far past the stop line before red [m]",
        ge=0.0, le=20.0)
    green_margin_s: float = field(
        2.0,
        doc="while red is observed, hold the line until this long after the broadcast green onset "
            "(actuated timing can run late) [s]",
        ge=0.0, le=30.0)
    w_phi_lin: float = field(100.0, doc="linear yellow-slack weight [1/m]", ge=0.0)
    w_gap: float = field(
        0.0,
        doc="time-gap slack weight (0: the shaped reference alone keeps the time gap) [1/m^2]",
        ge=0.0)
    w_gap_lin: float = field(0.0, doc="linear time-gap slack weight [1/m]", ge=0.0)
    w_safe: float = field(100.0, doc="weight of the robust lead-safety slack (exact penalty) [1/m^2]", ge=0.0)
    comfort_fraction: float = field(
        0.9, doc="the MPC plans its deceleration and negative jerk within this fraction of the ISO 15622 limits "
        "(soft constraints: only the hard safety constraints make it brake harder) [-]", gt=0.0, le=1.0)
    w_comfort: float = field(
        3.0e3, doc="weight of the comfort slacks (exact penalty; 0 turns the comfort constraints off) "
        "[1/(m/s^2)]", ge=0.0)
    w_comfort_emergency: float = field(
        10.0, doc="weight of the comfort slacks in an emergency (the situation needs more than the comfort "
        "deceleration): a tenth of w_safe, so a safety row overrides comfort while the reference alone buys "
        "far less braking beyond it than with the rows dropped; 0 drops the comfort constraints in an "
        "emergency [1/(m/s^2)]", ge=0.0)
    gap_open_speed_mps: float = field(
        2.0, doc="behind a lead closer than the time gap, the reference runs at most this much below the lead [m/s]",
        ge=0.0, le=10.0)
    gap_open_time_s: float = field(
        1.0, doc="... and opens the missing gap with this time constant [s]", gt=0.0, le=60.0)
    solver_eps: float = field(1.0e-3, doc="OSQP absolute and relative tolerance [-]", gt=0.0, le=1.0e-1)
    solver_max_iter: int = field(4000, doc="OSQP iteration limit [-]", ge=10, le=1_000_000)
    qp_solver: str = field(
        "daqp", doc="the QP backend: osqp (the sparse QP to solver_eps) or daqp (dual active set on the condensed "
        "QP, exact; ecoacc.control.qp_daqp)", choices=QP_SOLVERS)
    daqp_iter_limit: int = field(
        1000, doc="DAQP iteration limit (each adds or removes one active constraint; about 10 us at the default "
        "horizon) [-]", ge=10, le=100_000)
    plan_v_tol_mps: float = field(
        0.5,
        doc="a shifted plan is consistent if its speed is within this of the measurement [m/s]",
        gt=0.0)
    plan_gap_tol_m: float = field(1.0, doc="... and its predicted lead gap within this of the radar [m]", gt=0.0)
    log_period_s: float = field(5.0, doc="at most one fallback log line per status per this sim time [s]", gt=0.0)
    drag_slope_refresh_mps: float = field(
        2.0,
        doc="refresh the drag slope in the QP matrix when the linearisation speed moved more [m/s]",
        ge=0.0)

    @property
    def green_hold_s(self) -> float:
        """The earliest the ACC crosses a stop line after a green onset it approached on red [s]:
        it holds the line ``green_margin_s`` past the broadcast onset, and the step that crosses
        starts on its ``dt_s`` grid at or after that (``ecoacc.control.signal_logic``), up to one
        step later. The planner's crossing windows open no earlier (``Scenario.crossing_hold_s``),
        so that the ACC never brakes for a crossing the plan scheduled."""
        return self.green_margin_s + self.dt_s

    def __post_init__(self) -> None:
        if self.qp_solver == "daqp":  # a soft row of DAQP has a quadratic weight (an L1-only slack has none)
            for quad, lin in (("w_phi", "w_phi_lin"), ("w_gap", "w_gap_lin")):
                if getattr(self, quad) == 0.0 and getattr(self, lin) > 0.0:
                    raise ConfigError(f"acc.{quad}", 0.0,
                                      f"a weight > 0 with acc.qp_solver = \"daqp\" and acc.{lin} > 0 "
                                      "(or acc.qp_solver = \"osqp\")")


TRAFFIC_EVENT_KINDS = ("cut_in", "hard_brake", "slow_vehicle")


@dataclass(frozen=True, kw_only=True)
class TrafficEvent:
    """A scripted traffic event of the built-in environment (``[[traffic.events]]``).

    Triggered once, at the first step that ends at or after ``t_s`` or with the ego's front
    bumper at or beyond ``ego_s_m`` (give exactly one of the two).

    - ``cut_in``: a vehicle appears ``gap_m`` ahead of the ego's front bumper at ``speed_mps``
      (default: the ego's speed); its desired speed is drawn like any other vehicle's.
    - ``hard_brake``: the vehicle then ahead of the ego brakes at ``decel_mps2`` for
      ``duration_s`` (or until it stops), harder if its own car-following model asks for it.
    - ``slow_vehicle``: a vehicle with desired (and initial) speed ``speed_mps`` appears
      ``gap_m`` ahead of the ego.
    """

    kind: str = field(doc="cut_in, hard_brake or slow_vehicle", choices=TRAFFIC_EVENT_KINDS)
    t_s: float | None = field(None, doc="trigger time [s] (give t_s or ego_s_m)", ge=0.0)
    ego_s_m: float | None = field(None, doc="trigger ego front-bumper position [m]", ge=0.0)
    gap_m: float = field(15.0, doc="cut_in / slow_vehicle: gap ahead of the ego [m]", gt=0.0, le=500.0)
    speed_mps: float | None = field(
        None, doc="cut_in: initial speed (default ego's); slow_vehicle: desired speed [m/s]", ge=0.0, le=70.0
    )
    decel_mps2: float = field(4.0, doc="hard_brake: deceleration [m/s^2]", gt=0.0, le=12.0)
    duration_s: float = field(3.0, doc="hard_brake: duration [s]", gt=0.0, le=600.0)

    def __post_init__(self) -> None:
        if self.kind not in TRAFFIC_EVENT_KINDS:
            raise ConfigError("kind", self.kind, "one of " + ", ".join(map(repr, TRAFFIC_EVENT_KINDS)))
        if (self.t_s is None) == (self.ego_s_m is None):
            raise ConfigError("t_s", self.t_s, "exactly one of t_s and ego_s_m")
        if self.kind == "slow_vehicle" and not self.speed_mps:
            raise ConfigError("speed_mps", self.speed_mps, "a desired speed > 0 for a slow_vehicle event")


@dataclass(frozen=True, kw_only=True)
class TrafficConfig:
    """Built-in traffic (enhanced IDM of Kesting et al. 2010)."""

    density_veh_per_km: float = field(12.0, doc="initial density of front vehicles [veh/km]", ge=0.0, le=150.0)
    desired_speed_mps: float = field(14.0, doc="mean desired speed of other vehicles [m/s]", gt=0.0)
    desired_speed_std_mps: float = field(1.0, doc="std of desired speeds across vehicles [m/s]", ge=0.0)
    time_headway_s: float = field(1.5, doc="IDM time headway T [s]", gt=0.0)
    min_gap_m: float = field(2.0, doc="IDM jam distance s0 [m]", gt=0.0)
    accel_mps2: float = field(1.2, doc="IDM max acceleration a [m/s^2]", gt=0.0)
    comfort_decel_mps2: float = field(2.0, doc="IDM comfortable deceleration b [m/s^2]", gt=0.0)
    coolness: float = field(0.99, doc="ACC model coolness factor c [-]", ge=0.0, le=1.0)
    vehicle_length_m: float = field(4.5, doc="length of other vehicles [m]", gt=0.0)
    startup_delay_s: float = field(1.0, doc="reaction delay of a queued vehicle at green [s]", ge=0.0)
    cut_in_rate_per_km: float = field(0.0, doc="expected random cut-ins ahead of the ego per km [1/km]", ge=0.0)
    accel_exponent: float = field(4.0, doc="IDM acceleration exponent delta [-]", gt=0.0, le=20.0)
    side_inflow_veh_per_h: float = field(
        60.0, doc="Poisson rate of vehicles entering from the side streets at each intersection [veh/h]",
        ge=0.0, le=1800.0,
    )
    turn_prob: float = field(
        0.1,
        doc="probability that a vehicle turns off at each stop line it crosses [-]",
        ge=0.0, le=1.0)
    entry_speed_mps: float = field(5.0, doc="speed of a vehicle entering from a side street [m/s]", ge=0.0, le=30.0)
    events: tuple[TrafficEvent, ...] = field((), doc="scripted events (cut-ins, hard braking, slow vehicles)")


V2I_RANGE_MAX_M = 10_000.0  # [m] the longest radio range a scenario may state


@dataclass(frozen=True, kw_only=True)
class V2iConfig:
    """Vehicle-to-infrastructure communication (SPaT)."""

    range_m: float | None = field(
        None, doc="radio range: SPaT only from signals whose stop line is at most this far ahead; beyond it "
        "the planner has the timing sheet and the history (default: every signal ahead) [m]",
        gt=0.0, le=V2I_RANGE_MAX_M)
    queue_length: bool = field(
        False, doc="the roadside units also broadcast the queue standing on the ego's approach (J2735 "
        "ConnectionManeuverAssist.queueLength, from their detection), in every message, spat.jsonl and the SIL "
        "wire; the planner does not use it yet (benchmarks/bench_queue_broadcast.py)")


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A complete scenario. Construct with :func:`load_scenario` or :func:`scenario_from_mapping`."""

    name: str = field(doc="scenario name")
    road: RoadConfig = field(doc="the corridor")
    vehicle: VehicleConfig = field(doc="the ego vehicle")
    signals: tuple[SignalConfig, ...] = field((), doc="signalised intersections, in increasing position")
    eco: EcoConfig = field(EcoConfig(), doc="eco-driving planner")
    acc: AccConfig = field(AccConfig(), doc="ACC MPC")
    traffic: TrafficConfig = field(TrafficConfig(), doc="built-in traffic")
    v2i: V2iConfig = field(V2iConfig(), doc="V2I communication (SPaT)")
    description: str = field("", doc="free text")

    def __post_init__(self) -> None:
        L = self.road.length_m
        for i, sig in enumerate(self.signals):
            if sig.position_m >= L:
                raise ConfigError(f"signals[{i}].position_m", sig.position_m, f"a position < road.length_m ({L})")
            if i and sig.position_m <= self.signals[i - 1].position_m:
                raise ConfigError(
                    f"signals[{i}].position_m", sig.position_m,
                    f"a position > signals[{i - 1}].position_m ({self.signals[i - 1].position_m}); signals in order",
                )
        v_end = self.final_speed_mps
        if v_end > self.road.speed_limit_at(L) + 1e-9:
            raise ConfigError("eco.final_speed_mps", v_end,
                              f"a speed <= the limit at the road end ({self.road.speed_limit_at(L)})")
        limits = [self.road.speed_limit_mps, *(z.limit_mps for z in self.road.speed_zones)]
        t_min = L / max(limits)
        if self.eco.max_travel_time_s <= t_min:
            raise ConfigError(
                "eco.max_travel_time_s", self.eco.max_travel_time_s,
                f"a time > length / max speed limit = {t_min:.1f} s",
            )
        cycles = [self.eco.max_travel_time_s / sig.cycle_s for sig in self.signals]
        if cycles and sum(cycles) > MAX_SIGNAL_CYCLES:
            i = max(range(len(cycles)), key=cycles.__getitem__)
            raise ConfigError(
                f"signals[{i}].cycle_s", self.signals[i].cycle_s,
                f"cycles long enough that all signals run at most {MAX_SIGNAL_CYCLES:g} cycles within "
                f"eco.max_travel_time_s ({self.eco.max_travel_time_s:g} s); these run {sum(cycles):.3g}",
            )
        if self.eco.min_speed_mps >= min(limits):
            raise ConfigError("eco.min_speed_mps", self.eco.min_speed_mps, "a speed below every speed limit")
        # the deterministic braking fallback must be a deceleration the brakes can deliver
        # (same bound as VehicleConfig's check of accel_min_mps2: T_w^min / (m R_w))
        v = self.vehicle
        brake_max_mps2 = -v.wheel_torque_min_nm / (v.mass_kg * v.wheel_radius_m)
        if self.acc.brake_decel_mps2 > brake_max_mps2:
            raise ConfigError(
                "acc.brake_decel_mps2", self.acc.brake_decel_mps2,
                f"a deceleration the brakes can deliver (<= {brake_max_mps2:.3g} m/s^2 "
                "from vehicle.wheel_torque_min_nm)",
            )

    @property
    def crossing_hold_s(self) -> float:
        """No crossing window opens earlier than this after its onset [s]: ``eco.crossing_hold_s``
        or the ACC's (``AccConfig.green_hold_s``)."""
        if self.eco.crossing_hold_s is not None:
            return self.eco.crossing_hold_s
        return self.acc.green_hold_s

    @property
    def final_speed_mps(self) -> float:
        """Terminal speed of the plan: ``eco.final_speed_mps`` or the limit at the road end."""
        if self.eco.final_speed_mps is not None:
            return self.eco.final_speed_mps
        return self.road.speed_limit_at(self.road.length_m)

    def replace(self, **changes: Any) -> Scenario:
        """A copy with top-level fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)

    def with_eco(self, **changes: Any) -> Scenario:
        """A copy with ``[eco]`` fields replaced, e.g. ``with_eco(lam=70.0)``."""
        return dataclasses.replace(self, eco=dataclasses.replace(self.eco, **changes))

    def with_signal_control(self, control: str) -> Scenario:
        """A copy with every signal's ``control`` set to ``control`` (one of SIGNAL_CONTROLS)."""
        return dataclasses.replace(self, signals=tuple(dataclasses.replace(sg, control=control)
                                                       for sg in self.signals))


def scenario_from_mapping(data: dict[str, Any]) -> Scenario:
    """Validate a parsed TOML document into a :class:`Scenario`."""
    return from_mapping(Scenario, data)


def scenario_to_mapping(scenario: Scenario) -> dict[str, Any]:
    """The fully resolved scenario as a TOML-serialisable mapping."""
    return to_mapping(scenario)


def scenario_to_toml(scenario: Scenario) -> str:
    """The fully resolved scenario as TOML text (round-trips through :func:`load_scenario`)."""
    return tomli_w.dumps(scenario_to_mapping(scenario))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name or a TOML file by path.

    A file may start with ``extends = "arcadia"`` (or a path): it is then that scenario with
    the file's keys written over it (:mod:`ecoacc.config.extends`).

    Raises
    ------
    ConfigError
        If the file does not exist, is not valid TOML, or fails validation.
    """
    data, source, base_dir = _read_scenario_mapping(str(name_or_path))
    data = resolve_extends(data, source=source, base_dir=base_dir, cls=Scenario,
                           read=_read_scenario_mapping)
    return scenario_from_mapping(data)


def _read_scenario_mapping(name_or_path: str) -> tuple[dict[str, Any], str, Path | None]:
    """The raw TOML mapping of a built-in name or a file, its source and its directory."""
    text = _read_scenario_text(name_or_path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("scenario", name_or_path, f"valid TOML ({exc})") from None
    if name_or_path in BUILTIN_SCENARIOS:
        return data, name_or_path, None
    path = Path(name_or_path).resolve()
    return data, str(path), path.parent


def _read_scenario_text(name_or_path: str) -> str:
    if name_or_path in BUILTIN_SCENARIOS:
        return resources.files("ecoacc.data.scenarios").joinpath(f"{name_or_path}.toml").read_text("utf-8")
    path = Path(name_or_path)
    if not path.is_file():
        raise ConfigError(
            "scenario", name_or_path,
            "a built-in scenario name (" + ", ".join(BUILTIN_SCENARIOS) + ") or the path of a TOML file",
        )
    try:
        return path.read_text("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError("scenario", name_or_path, f"a readable UTF-8 TOML file ({exc})") from None
