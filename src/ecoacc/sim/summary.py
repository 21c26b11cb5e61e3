"""What an episode leaves behind: the per-step trace, the ground-truth metrics and the typed,
versioned episode summary (``summary.json``), built in one place for every driver.

:class:`EpisodeRecorder` is used by the closed loop (:func:`ecoacc.sim.loop.run_episode`) and by
the external baselines (:mod:`ecoacc.baselines.glosa`): each step it records the trace row and
updates :class:`EpisodeMetrics` from the environment's ground truth; at the end it builds the
:class:`EpisodeSummary`, so that every driver's summary has the same fields with the same
meaning.

Metric definitions (:class:`EpisodeMetrics`): wheel energy = integral of ``max(F_wheel v, 0) dt``
(the applied torque is constant over a step, so ``F ds``); the energy at equal final speed adds
the kinetic energy still missing at the end, ``m (v_limit^2 - v_final^2) / 2``, so that arriving
slowly earns nothing; a red-light violation is the front bumper crossing a stop line while that
signal is red; a collision is a true gap ``<= 0`` (counted once per contact); a stop is the speed
falling below :data:`~ecoacc.models.kinematics.STOP_SPEED_MPS` after the start; speeding is a
stretch of steps above the local speed limit (speed zones included) by more than
:data:`SPEEDING_TOL_MPS`; a ``d_min`` violation is a stretch of the true gap below
``acc.d_min_m (1 - D_MIN_TOL)`` (classified by avoidability in :mod:`ecoacc.reliability`).

``summary.json`` is :meth:`EpisodeSummary.to_dict`; its ``schema_version`` is
:data:`SUMMARY_SCHEMA_VERSION` (raised whenever a field changes meaning or goes away).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ecoacc import __version__
from ecoacc.config.scenario import Scenario
from ecoacc.control.controller import FALLBACK_SOURCES
from ecoacc.models.kinematics import STOP_SPEED_MPS
from ecoacc.models.observation import Observation
from ecoacc.models.signals import Phase
from ecoacc.units import MS_PER_S, j_to_kwh

SUMMARY_SCHEMA_VERSION = 1
SPEEDING_TOL_MPS = 0.5  # [m/s] driving above the local limit by more than this is speeding
D_MIN_TOL = 0.1  # [-] a true gap below d_min (1 - this) is a d_min breach
TRACE_COLUMNS = (
    "t_s", "s_m", "v_mps", "a_mps2", "wheel_torque_nm", "v_ref_mps", "gap_m", "lead_v_mps",
    "next_signal_m", "next_signal_state", "source", "mpc_status", "planner_version",
)


@dataclass
class Trace:
    """Per-step record of an episode (the columns of ``trace.csv``, :data:`TRACE_COLUMNS`).

    Row ``k`` is step ``k``: ``t_s``, ``s_m``, ``v_mps``, ``gap_m``, ``lead_v_mps`` (ground truth),
    ``v_ref_mps`` and the signal columns at its start; ``a_mps2`` and ``wheel_torque_nm`` are
    what the step applied.
    """

    columns: dict[str, list] = field(default_factory=lambda: {k: [] for k in TRACE_COLUMNS})

    def add(self, **row) -> None:
        for k in TRACE_COLUMNS:
            self.columns[k].append(row[k])

    def array(self, name: str) -> np.ndarray:
        return np.asarray(self.columns[name], dtype=float)

    def __len__(self) -> int:
        return len(self.columns["t_s"])


@dataclass(frozen=True, kw_only=True)
class TimingStats:
    """Median, 99th percentile and maximum of a solve time [ms] (``None``: nothing solved)."""

    median: float | None = None
    p99: float | None = None
    max: float | None = None

    @classmethod
    def of_seconds(cls, values_s: Sequence[float]) -> TimingStats:
        if not len(values_s):
            return cls()
        a = np.asarray(values_s, dtype=float) * MS_PER_S
        return cls(median=float(np.median(a)), p99=float(np.percentile(a, 99)), max=float(a.max()))

    @classmethod
    def of_ms(cls, values_ms: Sequence[float]) -> TimingStats:
        if not len(values_ms):
            return cls()
        a = np.asarray(values_ms, dtype=float)
        return cls(median=float(np.median(a)), p99=float(np.percentile(a, 99)), max=float(a.max()))


@dataclass(frozen=True, kw_only=True)
class RedLightEvent:
    """The front bumper crossed a stop line while the signal was red."""

    signal_index: int
    t_s: float  # interpolated crossing time [s]
    v_mps: float  # speed at the crossing [m/s]


@dataclass(frozen=True, kw_only=True)
class PlannerStats:
    """What the eco-driving task did in an episode (all empty for a driver without a planner)."""

    solve_times_s: tuple[float, ...] = ()  # wall clock of every published solve [s]
    infeasible_steps: int = 0  # reference steps on the cruise fallback (the plan was infeasible)
    reused_stages: tuple[int, ...] = ()  # per solve: value-function stages reused
    computed_stages: tuple[int, ...] = ()  # per solve: stages recomputed
    initial_plan_feasible: bool | None = None


@dataclass(frozen=True, kw_only=True)
class FuelSummary:
    """Equivalent fuel of the driven trace (FASTSim, :mod:`ecoacc.fuel`); values ``None`` when
    FASTSim is not installed or failed (``status`` and ``message`` say which)."""

    fuel_equiv_g: float | None = None
    fuel_g: float | None = None
    battery_kwh: float | None = None
    soc_start: float | None = None
    soc_end: float | None = None
    fuel_status: str = "not computed"
    fuel_message: str = ""


@dataclass(frozen=True, kw_only=True)
class EpisodeSummary:
    """The outcome of one episode: what determined it, what happened (ground truth), how the
    controller worked and what it cost the computer. ``summary.json`` is :meth:`to_dict`."""

    # what determines the run
    scenario: str
    controller: str
    traffic: str
    seed: int
    lam: float  # the planner's lambda in effect ("lambda" in summary.json)
    reliability: float  # eta in effect
    trade_off: str  # eco.trade_off in effect: "time-budget" (with max_delay_pct) or "lambda"
    max_delay_pct: float  # the time budget [%] (recorded in lambda mode too, where it does not apply)
    # what happened (ground truth)
    completed: bool  # the road end was reached within the time limit
    travel_time_s: float
    distance_m: float
    wheel_energy_kwh: float
    final_speed_mps: float
    wheel_energy_kwh_at_equal_final_speed: float
    stops: int
    mean_speed_mps: float
    std_speed_mps: float
    min_gap_m: float | None  # smallest true gap to the vehicle ahead (None: never one)
    red_light_violations: int
    red_light_violation_events: tuple[RedLightEvent, ...]
    collisions: int
    speed_limit_violations: int  # stretches above the local limit by more than SPEEDING_TOL_MPS
    max_speed_excess_mps: float  # largest speed above the local limit (0: never above it)
    d_min_violations: int  # stretches of the true gap below d_min (1 - D_MIN_TOL), a collision excluded
    # how the controller worked
    mpc_solve_ms: TimingStats
    planner_solve_ms: TimingStats
    planner_solves: int
    planner_infeasible_steps: int
    planner_reused_stages_mean: float | None
    planner_recomputed_stages: int
    fallback_steps: int
    control_sources: dict[str, int]
    steps: int
    wall_time_s: float
    realtime: bool
    deadline_misses: int | None
    initial_plan_feasible: bool | None
    # equivalent fuel (FASTSim), attached by the runner
    fuel: FuelSummary = FuelSummary()
    ecoacc_version: str = __version__
    schema_version: int = SUMMARY_SCHEMA_VERSION

    def with_fuel(self, fuel: FuelSummary) -> EpisodeSummary:
        """A copy with the equivalent fuel attached."""
        return dataclasses.replace(self, fuel=fuel)

    def to_dict(self) -> dict[str, Any]:
        """The ``summary.json`` mapping (flat keys; ``lambda`` for :attr:`lam`)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "fuel":
                out.update(dataclasses.asdict(value))
                continue
            key = "lambda" if f.name == "lam" else f.name
            if isinstance(value, TimingStats):
                value = dataclasses.asdict(value)
            elif f.name == "red_light_violation_events":
                value = [dataclasses.asdict(e) for e in value]
            elif isinstance(value, dict):
                value = dict(value)
            out[key] = value
        return out


def speeding(scenario: Scenario, s_m: Sequence[float], v_mps: Sequence[float],
             t_s: Sequence[float] | None = None) -> dict:
    """Speeding on ground truth: the speed above the local limit at the front bumper.

    A violation is a stretch of steps whose speed exceeds the limit there (speed zones included)
    by more than ``SPEEDING_TOL_MPS``; ``max_speed_excess_mps`` is the largest excess (0 if the car
    never drove above the limit).
    """
    s, v = np.asarray(s_m, dtype=float), np.asarray(v_mps, dtype=float)
    road = scenario.road
    ok = np.isfinite(s) & np.isfinite(v)
    limit = np.array([road.speed_limit_at(min(max(x, 0.0), road.length_m)) if f else np.inf
                      for x, f in zip(s, ok, strict=True)])
    excess = np.where(ok, v - limit, -np.inf)
    over = excess > SPEEDING_TOL_MPS
    starts = np.flatnonzero(over & ~np.concatenate(([False], over[:-1])))
    events = [{"t_s": float(t_s[k]) if t_s is not None else None, "s_m": float(s[k]),
               "v_mps": float(v[k]), "limit_mps": float(limit[k])} for k in starts]
    return {
        "speed_limit_violations": len(starts),
        "speed_limit_violation_events": events,
        "speeding_steps": int(over.sum()),
        "max_speed_excess_mps": float(max(np.max(excess), 0.0)) if len(excess) else 0.0,
    }


class EpisodeMetrics:
    """Ground-truth metrics of an episode, accumulated step by step (module docstring)."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.energy_j = 0.0
        self.violation_events: list[RedLightEvent] = []
        self.collisions = 0
        self._in_collision = False
        self.min_gap_m = math.inf
        self.stops = 0
        self._moving = False
        self.speed_limit_violations = 0
        self.max_speed_excess_mps = 0.0
        self._speeding = False
        self.d_min_violations = 0
        self._below_d_min = False
        self._d_min_floor_m = scenario.acc.d_min_m * (1.0 - D_MIN_TOL)

    def update(self, s_prev: float, v_prev: float, obs_new: Observation, info) -> None:
        """Account one step from (s_prev, v_prev) to ``obs_new`` with ground truth ``info``."""
        ds = obs_new.s_m - s_prev
        self.energy_j += max(info.applied_torque_nm / self.scenario.vehicle.wheel_radius_m * ds, 0.0)
        for c in info.crossings:
            if c.phase == Phase.RED:
                self.violation_events.append(RedLightEvent(signal_index=c.signal_index, t_s=c.t_s, v_mps=c.v_mps))
        if info.collision and not self._in_collision:
            self.collisions += 1
        self._in_collision = info.collision
        if info.true_gap_m is not None:
            self.min_gap_m = min(self.min_gap_m, info.true_gap_m)
        if v_prev >= STOP_SPEED_MPS:
            self._moving = True
        if self._moving and v_prev >= STOP_SPEED_MPS > obs_new.v_mps:
            self.stops += 1
        road = self.scenario.road
        if math.isfinite(info.s_m) and math.isfinite(info.v_mps):  # speeding, on ground truth
            excess = info.v_mps - road.speed_limit_at(min(max(info.s_m, 0.0), road.length_m))
            self.max_speed_excess_mps = max(self.max_speed_excess_mps, excess)
            over = excess > SPEEDING_TOL_MPS
            self.speed_limit_violations += over and not self._speeding
            self._speeding = over
        gap = info.true_gap_m
        below = gap is not None and 0.0 < gap < self._d_min_floor_m
        self.d_min_violations += below and not self._below_d_min
        self._below_d_min = below


class EpisodeRecorder:
    """Trace, metrics and counters of one episode; builds its :class:`EpisodeSummary`.

    Parameters
    ----------
    scenario : Scenario
        The scenario driven.
    controller, traffic : str
        The driver's and the environment's names (recorded as given).
    seed : int
        The episode seed.
    lam, reliability : float
        The planner settings in effect (recorded even for drivers without a planner).
    """

    def __init__(self, scenario: Scenario, *, controller: str, traffic: str, seed: int,
                 lam: float, reliability: float) -> None:
        self.scenario = scenario
        self.identity = {"scenario": scenario.name, "controller": controller, "traffic": traffic,
                         "seed": int(seed), "lam": lam, "reliability": reliability,
                         "trade_off": scenario.eco.trade_off, "max_delay_pct": scenario.eco.max_delay_pct}
        self.trace = Trace()
        self.metrics = EpisodeMetrics(scenario)
        self.mpc_ms: list[float] = []
        self.fallback_steps = 0
        self.sources: dict[str, int] = {}
        self._gap_start_m = math.nan  # ground truth at the start of the next step
        self._lead_v_start_mps = math.nan

    def begin(self, obs0: Observation) -> None:
        """The episode starts at ``obs0`` (the environment's reset observation): the vehicle ahead
        of the first row is the one its radar shows (later rows: the previous step's truth)."""
        r = obs0.radar
        self._gap_start_m = float(r.gap_m) if r is not None else math.nan
        self._lead_v_start_mps = float(r.lead_speed_mps(obs0.v_mps)) if r is not None else math.nan

    def step(self, s_prev: float, v_prev: float, obs_new: Observation, info, *, t_s: float,
             v_ref_mps: float, next_signal, source: str, mpc_status: str | None,
             planner_version: int, solve_time_s: float = 0.0) -> None:
        """Record one step: from ``(s_prev, v_prev)`` at ``t_s`` to ``obs_new``, ground truth ``info``."""
        if solve_time_s > 0:
            self.mpc_ms.append(solve_time_s * MS_PER_S)
        if source in FALLBACK_SOURCES:
            self.fallback_steps += 1
        self.sources[source] = self.sources.get(source, 0) + 1
        self.metrics.update(s_prev, v_prev, obs_new, info)
        gap_start, lead_start = self._gap_start_m, self._lead_v_start_mps
        self._gap_start_m = info.true_gap_m if info.true_gap_m is not None else math.nan
        self._lead_v_start_mps = info.lead_v_mps if info.lead_v_mps is not None else math.nan
        self.trace.add(
            t_s=t_s, s_m=s_prev, v_mps=v_prev, a_mps2=obs_new.a_mps2, wheel_torque_nm=info.applied_torque_nm,
            v_ref_mps=v_ref_mps, gap_m=gap_start, lead_v_mps=lead_start,
            next_signal_m=next_signal.position_m if next_signal else math.nan,
            next_signal_state=int(next_signal.phase) if next_signal else -1,
            source=source, mpc_status=mpc_status, planner_version=planner_version,
        )

    def summary(self, obs_final: Observation, *, t0_s: float, completed: bool, wall_time_s: float,
                planner: PlannerStats | None = None, realtime: bool = False,
                deadline_misses: int | None = None) -> EpisodeSummary:
        """The :class:`EpisodeSummary` of the episode that ended at ``obs_final``."""
        sc, m, trace = self.scenario, self.metrics, self.trace
        planner = planner or PlannerStats()
        length = sc.road.length_m
        v = trace.array("v_mps")
        v_final = obs_final.v_mps
        missing_ke_j = 0.5 * sc.vehicle.mass_kg * max(sc.road.speed_limit_at(length) ** 2 - v_final**2, 0.0)
        return EpisodeSummary(
            **self.identity,
            completed=bool(completed), travel_time_s=float(obs_final.t_s - t0_s),
            distance_m=float(min(obs_final.s_m, length) - (trace.columns["s_m"][0] if len(trace) else 0.0)),
            wheel_energy_kwh=j_to_kwh(m.energy_j), final_speed_mps=float(v_final),
            wheel_energy_kwh_at_equal_final_speed=j_to_kwh(m.energy_j + missing_ke_j),
            stops=int(m.stops), mean_speed_mps=float(v.mean()) if len(v) else 0.0,
            std_speed_mps=float(v.std()) if len(v) else 0.0,
            min_gap_m=(float(m.min_gap_m) if math.isfinite(m.min_gap_m) else None),
            red_light_violations=len(m.violation_events),
            red_light_violation_events=tuple(m.violation_events), collisions=int(m.collisions),
            speed_limit_violations=int(m.speed_limit_violations),
            max_speed_excess_mps=float(m.max_speed_excess_mps),
            d_min_violations=int(m.d_min_violations),
            mpc_solve_ms=TimingStats.of_ms(self.mpc_ms),
            planner_solve_ms=TimingStats.of_seconds(planner.solve_times_s),
            planner_solves=len(planner.solve_times_s),
            planner_infeasible_steps=int(planner.infeasible_steps),
            planner_reused_stages_mean=(float(np.mean(planner.reused_stages)) if planner.reused_stages else None),
            planner_recomputed_stages=int(np.sum(planner.computed_stages[1:])) if planner.computed_stages else 0,
            fallback_steps=int(self.fallback_steps),
            control_sources=dict(self.sources), steps=len(trace), wall_time_s=wall_time_s,
            realtime=bool(realtime), deadline_misses=int(deadline_misses) if realtime else None,
            initial_plan_feasible=planner.initial_plan_feasible,
        )
