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
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ecoacc import __version__
from ecoacc.config.scenario import Scenario
from ecoacc.control.controller import FALLBACK_SOURCES
from ecoacc.evaluation.metrics import D_MIN_TOL, SPEEDING_TOL_MPS
from ecoacc.evaluation.truth import GroundTruth, TruthLog, evaluate_truth
from ecoacc.evaluation.truth import RedLightCrossing as RedLightEvent  # one record of a red crossing
from ecoacc.models.kinematics import STOP_SPEED_MPS
from ecoacc.models.observation import Observation
from ecoacc.models.signals import Phase
from ecoacc.units import MS_PER_S, j_to_kwh

LOG = logging.getLogger(__name__)
SUMMARY_SCHEMA_VERSION = 1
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


MAX_SURROUNDING_ROWS = 500_000  # rows of the surrounding-vehicle trace kept (memory bound, ~16 MB)
SURROUNDING_COLUMNS = ("t_s", "vehicle", "s_m", "v_mps")


@dataclass
class SurroundingTrace:
    """Where the other vehicles on the ego's lane were (``traffic.csv``), sampled every
    ``period_s``: one row per vehicle and sample, :data:`SURROUNDING_COLUMNS`. ``vehicle`` numbers
    the vehicles of the episode 0, 1, ... in order of appearance (``names`` holds the
    environment's own ids); at most :data:`MAX_SURROUNDING_ROWS` rows (``truncated`` says when
    more were seen). For figures only: no metric uses it."""

    period_s: float
    columns: dict[str, list] = field(default_factory=lambda: {k: [] for k in SURROUNDING_COLUMNS})
    names: list = field(default_factory=list)
    truncated: bool = False
    _number: dict = field(default_factory=dict, repr=False)

    def add(self, t_s: float, vehicles) -> None:
        """Record a :class:`~ecoacc.envs.base.SurroundingVehicles` sample at ``t_s`` (``None``: skip)."""
        if vehicles is None:
            return
        if len(self) + len(vehicles.vehicle_id) > MAX_SURROUNDING_ROWS:
            self.truncated = True
            return
        c = self.columns
        for vid, s, v in zip(vehicles.vehicle_id, vehicles.s_m, vehicles.v_mps, strict=True):
            k = self._number.get(vid)
            if k is None:
                k = self._number[vid] = len(self.names)
                self.names.append(vid)
            c["t_s"].append(float(t_s))
            c["vehicle"].append(k)
            c["s_m"].append(float(s))
            c["v_mps"].append(float(v))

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
class PlannerStats:
    """What the eco-driving task did in an episode (all empty for a driver without a planner)."""

    solve_times_s: tuple[float, ...] = ()  # wall clock of every published solve [s]
    infeasible_steps: int = 0  # reference steps on the cruise fallback (the plan was infeasible)
    near_miss_steps: int = 0  # reference steps on a plan infeasible only within the DP's time cell
    relaxed_terminal_plans: int = 0  # published plans ending below the terminal speed (out of reach)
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
    counter_mismatches: dict[str, list]  # live counters that disagree with the evaluator: {name: [live, truth]}
    # how the controller worked
    mpc_solve_ms: TimingStats
    planner_solve_ms: TimingStats
    planner_solves: int
    planner_infeasible_steps: int
    planner_near_miss_steps: int  # steps on a plan that missed a window or the deadline by <= one DP time cell
    planner_relaxed_terminal_plans: int  # plans ending below the terminal speed, which was out of reach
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


class EpisodeMetrics:
    """Live counters of an episode, accumulated step by step from the environment's per-step
    reports (its :class:`~ecoacc.envs.base.StepInfo`: the stop lines it saw crossed and their
    phase, its collision flag, the true state). The summary takes every figure from the
    ground-truth evaluator (:func:`~ecoacc.evaluation.truth.evaluate_truth`) and records where
    these live counts disagree with it (:func:`counter_mismatches`)."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.energy_j = 0.0
        self.violation_events: list[RedLightEvent] = []
        self.collisions = 0
        self._in_collision = False
        self.stops = 0
        self._moving = False
        self.speed_limit_violations = 0
        self.max_speed_excess_mps = 0.0
        self._speeding = False
        self.d_min_violations = 0
        self._below_d_min = False
        self._d_min_floor_m = scenario.acc.d_min_m * (1.0 - D_MIN_TOL)

    def update(self, s_prev: float, v_prev: float, info) -> None:
        """Account one step from the true state ``(s_prev, v_prev)`` to ground truth ``info``."""
        ds = info.s_m - s_prev
        self.energy_j += max(info.applied_torque_nm / self.scenario.vehicle.wheel_radius_m * ds, 0.0)
        for c in info.crossings:
            if c.phase == Phase.RED:
                self.violation_events.append(RedLightEvent(signal_index=c.signal_index, t_s=c.t_s, v_mps=c.v_mps))
        if info.collision and not self._in_collision:
            self.collisions += 1
        self._in_collision = info.collision
        if v_prev >= STOP_SPEED_MPS:
            self._moving = True
        if self._moving and v_prev >= STOP_SPEED_MPS > info.v_mps:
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


ENERGY_MATCH_REL = 1e-9  # [-] live and evaluated energy: the same sum in another order


def counter_mismatches(live: EpisodeMetrics, truth: GroundTruth) -> dict[str, list]:
    """``{counter: [live, ground truth]}`` for every live counter that disagrees with the
    evaluator (empty: they agree)."""
    out: dict[str, list] = {}
    pairs = {
        "red_light_violations": (len(live.violation_events), truth.red_light_violations),
        "stops": (live.stops, truth.stops),
        "speed_limit_violations": (live.speed_limit_violations, truth.speed_limit_violations),
        "d_min_violations": (live.d_min_violations, truth.d_min_violations),
    }
    for name, (a, b) in pairs.items():
        if int(a) != int(b):
            out[name] = [int(a), int(b)]
    if live.collisions != len(truth.collisions):
        out["collisions"] = [int(live.collisions), len(truth.collisions)]
    if not math.isclose(live.energy_j, truth.energy_j, rel_tol=ENERGY_MATCH_REL, abs_tol=1e-6):
        out["energy_j"] = [float(live.energy_j), float(truth.energy_j)]
    live_excess = max(live.max_speed_excess_mps, 0.0)
    if not math.isclose(live_excess, truth.max_speed_excess_mps, abs_tol=1e-9):
        out["max_speed_excess_mps"] = [float(live_excess), float(truth.max_speed_excess_mps)]
    return out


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
        self.truth = TruthLog(dt_s=scenario.acc.dt_s)
        self.metrics = EpisodeMetrics(scenario)
        self.evaluation: GroundTruth | None = None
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
        # provisional: the first step's StepInfo gives the true start where the environment reports it
        self.truth.start(obs0.t_s, obs0.s_m, obs0.v_mps)

    def step(self, obs_new: Observation, info, *, t_s: float, v_ref_mps: float, next_signal, source: str,
             mpc_status: str | None, planner_version: int, solve_time_s: float = 0.0) -> None:
        """Record the step that began at ``t_s`` and ended at ``obs_new``, ground truth ``info``.

        The trace and the metrics use the environment's true state (``info`` and its
        ``*_start`` fields), never what the controller saw; ``next_signal`` is the SPaT message
        the controller acted on.
        """
        log = self.truth
        if log.steps == 0 and math.isfinite(info.s_start_m):
            log.start(info.t_start_s, info.s_start_m, info.v_start_mps)
        s_true, v_true = log.s_m[-1], log.v_mps[-1]
        if solve_time_s > 0:
            self.mpc_ms.append(solve_time_s * MS_PER_S)
        if source in FALLBACK_SOURCES:
            self.fallback_steps += 1
        self.sources[source] = self.sources.get(source, 0) + 1
        self.metrics.update(s_true, v_true, info)
        log.add(t_s=info.t_s, s_m=info.s_m, v_mps=info.v_mps, torque_nm=info.applied_torque_nm,
                gap_m=info.true_gap_m, lead_v_mps=info.lead_v_mps, source=source)
        gap_start, lead_start = self._gap_start_m, self._lead_v_start_mps
        self._gap_start_m = info.true_gap_m if info.true_gap_m is not None else math.nan
        self._lead_v_start_mps = info.lead_v_mps if info.lead_v_mps is not None else math.nan
        self.trace.add(
            t_s=t_s, s_m=s_true, v_mps=v_true, a_mps2=obs_new.a_mps2, wheel_torque_nm=info.applied_torque_nm,
            v_ref_mps=v_ref_mps, gap_m=gap_start, lead_v_mps=lead_start,
            next_signal_m=next_signal.position_m if next_signal else math.nan,
            next_signal_state=int(next_signal.phase) if next_signal else -1,
            source=source, mpc_status=mpc_status, planner_version=planner_version,
        )

    def summary(self, *, t0_s: float, completed: bool, wall_time_s: float,
                red_windows: Sequence[np.ndarray], env_collisions: Sequence[dict] = (),
                planner: PlannerStats | None = None, realtime: bool = False,
                deadline_misses: int | None = None) -> EpisodeSummary:
        """The :class:`EpisodeSummary` of the recorded episode.

        Every ground-truth figure is the evaluator's (:func:`~ecoacc.evaluation.truth.evaluate_truth`
        on :attr:`truth`, with the true ``red_windows`` of each signal and the simulator's
        ``env_collisions``; kept in :attr:`evaluation`); the live counters are checked against it
        (``counter_mismatches``).
        """
        sc, m, trace = self.scenario, self.metrics, self.trace
        ev = self.evaluation = evaluate_truth(sc, self.truth, red_windows, env_collisions=env_collisions)
        mismatches = counter_mismatches(m, ev)
        if mismatches:
            LOG.warning("%s: live counters disagree with the ground-truth evaluator: %s", sc.name, mismatches)
        planner = planner or PlannerStats()
        length = sc.road.length_m
        v = trace.array("v_mps")
        v_final = self.truth.v_mps[-1]
        missing_ke_j = 0.5 * sc.vehicle.mass_kg * max(sc.road.speed_limit_at(length) ** 2 - v_final**2, 0.0)
        s_final, t_final = self.truth.s_m[-1], self.truth.t_s[-1]
        return EpisodeSummary(
            **self.identity,
            completed=bool(completed), travel_time_s=float(t_final - t0_s),
            distance_m=float(min(s_final, length) - self.truth.s_m[0]),
            wheel_energy_kwh=j_to_kwh(ev.energy_j), final_speed_mps=float(v_final),
            wheel_energy_kwh_at_equal_final_speed=j_to_kwh(ev.energy_j + missing_ke_j),
            stops=int(ev.stops), mean_speed_mps=float(v.mean()) if len(v) else 0.0,
            std_speed_mps=float(v.std()) if len(v) else 0.0,
            min_gap_m=ev.min_gap_m,
            red_light_violations=ev.red_light_violations,
            red_light_violation_events=ev.red_light_crossings,
            collisions=len(ev.collisions),
            speed_limit_violations=int(ev.speed_limit_violations),
            max_speed_excess_mps=float(ev.max_speed_excess_mps),
            d_min_violations=int(ev.d_min_violations), counter_mismatches=mismatches,
            mpc_solve_ms=TimingStats.of_ms(self.mpc_ms),
            planner_solve_ms=TimingStats.of_seconds(planner.solve_times_s),
            planner_solves=len(planner.solve_times_s),
            planner_infeasible_steps=int(planner.infeasible_steps),
            planner_near_miss_steps=int(planner.near_miss_steps),
            planner_relaxed_terminal_plans=int(planner.relaxed_terminal_plans),
            planner_reused_stages_mean=(float(np.mean(planner.reused_stages)) if planner.reused_stages else None),
            planner_recomputed_stages=int(np.sum(planner.computed_stages[1:])) if planner.computed_stages else 0,
            fallback_steps=int(self.fallback_steps),
            control_sources=dict(self.sources), steps=len(trace), wall_time_s=wall_time_s,
            realtime=bool(realtime), deadline_misses=int(deadline_misses) if realtime else None,
            initial_plan_feasible=planner.initial_plan_feasible,
        )
