"""The ECO-ACC closed loop (paper Fig. 1 and §III-B), in one place.

Two tasks run against one environment:

* the **eco-driving task** keeps the DP policy up to date: it re-solves from the current
  state when V2I SPaT reveals a change (a green onset that differs from the program, e.g. an
  adaptive signal's red extension) and every ``eco.replan_period_s``; a solve requested at
  time t is published at ``t + eco.planner_latency_s`` of *simulated* time, so the loop stays
  deterministic (the 200 ms task keeps using the previous policy meanwhile);
* every ``acc.dt_s`` (200 ms) the **reference task** queries the latest policy for v_ref,
  forward-simulated over the MPC horizon, and the **ACC** (MPC + fallbacks) computes the wheel
  torque that the environment applies.

Controllers: ``eco-acc`` (the above; while its current plan is infeasible, i.e. no crossing
schedule meets every chance constraint and the deadline, as when actuated signals run far from
the programmed timing, it falls back to the cruise reference of ``acc-only`` and counts the steps
in ``planner_infeasible_steps``: an infeasible, penalised policy can crawl at the minimum speed
for minutes), ``acc-only`` (the same ACC with a constant reference equal to the speed limit)
and ``eco-offline`` (plan once at the start; the reference is the
planned speed *as a function of time*, open loop, never re-planned, so delays are not absorbed).

``realtime=True`` runs the eco-driving task in a worker thread (the numba kernels release the
GIL) on its own planner (double-buffered, so a query never waits for a solve), paces the loop
to the wall clock (scaled by ``time_scale``) and counts deadline misses of the 200 ms task.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ecoacc.choices import CONTROLLERS
from ecoacc.config.scenario import Scenario
from ecoacc.control.controller import AccController
from ecoacc.control.guard import ObservationGuard
from ecoacc.envs.base import Environment
from ecoacc.errors import ConfigError
from ecoacc.models.kinematics import STOP_SPEED_MPS
from ecoacc.models.observation import Observation, ego_state_problem
from ecoacc.models.signals import Phase, SignalForecast, SignalTimeline
from ecoacc.planning.dp import EcoPlanner, PlannerState, PlanResult
from ecoacc.units import j_to_kwh

ONSET_TOL_S = 1e-6  # [s] an observed onset this close to the program is not news


@dataclass(frozen=True, kw_only=True)
class LoopOptions:
    """How to run one closed-loop episode."""

    controller: str = "eco-acc"  # one of CONTROLLERS
    lam: float | None = None  # overrides eco.lambda
    reliability: float | None = None  # overrides eco.reliability
    realtime: bool = False  # concurrent planner, wall-clock pacing
    time_scale: float = 1.0  # realtime only: simulated seconds per wall second
    max_time_s: float | None = None  # default eco.max_travel_time_s
    guard: bool = True  # the observation guard in front of planner and ACC (off: ablation studies only)

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise ConfigError("controller", self.controller, "one of " + ", ".join(CONTROLLERS))
        if self.lam is not None and not (0.0 <= self.lam <= 1000.0):
            raise ConfigError("lambda", self.lam, "a number in [0, 1000]")
        if self.reliability is not None and not (0.0 <= self.reliability <= 1.0):
            raise ConfigError("reliability", self.reliability, "a number in [0, 1]")
        if not (self.time_scale > 0.0 and math.isfinite(self.time_scale)):
            raise ConfigError("time_scale", self.time_scale, "a number > 0")


@dataclass
class Trace:
    """Per-step record of an episode (columns of trace.csv)."""

    columns: dict[str, list] = field(default_factory=lambda: {k: [] for k in TRACE_COLUMNS})

    def add(self, **row) -> None:
        for k in TRACE_COLUMNS:
            self.columns[k].append(row[k])

    def array(self, name: str) -> np.ndarray:
        return np.asarray(self.columns[name], dtype=float)

    def __len__(self) -> int:
        return len(self.columns["t_s"])


TRACE_COLUMNS = (
    "t_s", "s_m", "v_mps", "a_mps2", "wheel_torque_nm", "v_ref_mps", "gap_m", "lead_v_mps",
    "next_signal_m", "next_signal_state", "source", "mpc_status", "planner_version",
)


@dataclass(frozen=True)
class EpisodeResult:
    """Outcome of :func:`run_episode`: the summary (summary.json), the trace and the plans."""

    summary: dict
    trace: Trace
    initial_plan: PlanResult | None
    red_windows: tuple[np.ndarray, ...]  # true red periods per signal over the episode


class SpatTracker:
    """Turns V2I SPaT into planner forecasts: observed green onsets of the coming cycles."""

    def __init__(self, scenario: Scenario) -> None:
        self._nominal = [SignalTimeline(sg) for sg in scenario.signals]
        self._configs = scenario.signals
        self._known: list[dict[int, float]] = [{} for _ in scenario.signals]

    def update(self, obs: Observation) -> bool:
        """Record what ``obs`` reveals; True when a forecast changed."""
        changed = False
        for msg in obs.spat:
            if msg.synthetic or not math.isfinite(msg.time_to_change_s):
                continue  # a guard's "treat as red" reveals nothing about the program
            cfg = self._configs[msg.signal_index]
            if cfg.stretches_cycle:
                changed |= self._update_stretch(msg, cfg)
                continue
            if msg.phase != Phase.RED:
                continue
            onset = msg.timestamp_s + msg.time_to_change_s
            tl = self._nominal[msg.signal_index]
            n = tl.cycle_index(onset + ONSET_TOL_S)
            known = self._known[msg.signal_index]
            if abs(onset - tl.green_onset_s(n)) <= ONSET_TOL_S and n not in known:
                continue  # as programmed: nothing new
            if n not in known or abs(known[n] - onset) > ONSET_TOL_S:
                known[n] = onset
                changed = True
        return changed

    def _update_stretch(self, msg, cfg) -> bool:
        """A stretch signal drifts off its grid: onsets are keyed in observation order.

        A red message gives the coming onset (it moves while the red is extended); a green or
        yellow one gives the current cycle's onset exactly (its end minus the fixed green, and
        yellow): it anchors a cycle no red message has shown (e.g. green when first heard) and
        corrects one a red message got wrong (a lost end of the red, a timing error).
        """
        end = msg.timestamp_s + msg.time_to_change_s
        if msg.phase == Phase.RED:
            onset = end
        elif msg.phase == Phase.GREEN:
            onset = end - cfg.green_s
        else:
            onset = end - cfg.yellow_s - cfg.green_s
        known = self._known[msg.signal_index]
        if not known:
            n = self._nominal[msg.signal_index].cycle_index(onset + ONSET_TOL_S)
        else:
            last_n = max(known)
            d = onset - known[last_n]
            if abs(d) < 0.5 * cfg.cycle_s:
                n = last_n
            elif d > 0.0:
                n = last_n + max(1, round(d / cfg.cycle_s))
            else:
                return False  # an older cycle
        if n in known and abs(known[n] - onset) <= ONSET_TOL_S:
            return False
        known[n] = onset
        return True

    def forecasts(self) -> list[SignalForecast]:
        pairs = zip(self._configs, self._known, strict=True)
        return [SignalForecast(cfg, tuple(sorted(known.items()))) for cfg, known in pairs]


class EcoTask:
    """The eco-driving task: owns the planner(s), decides when to re-solve, publishes policies."""

    def __init__(self, scenario: Scenario, options: LoopOptions) -> None:
        self.scenario = scenario
        self.options = options
        self.tracker = SpatTracker(scenario)
        make = lambda: EcoPlanner(scenario, lam=options.lam, reliability=options.reliability)  # noqa: E731
        self._planners = [make()] + ([make()] if options.realtime else [])
        self._active = 0
        self.result: PlanResult | None = None
        self.solve_ms: list[float] = []
        self.reused: list[int] = []
        self.computed: list[int] = []
        self.version = 0
        self._pending: tuple[float, PlannerState, list[SignalForecast]] | None = None
        self._last_request_s = -math.inf
        self._worker: threading.Thread | None = None
        self._worker_result: PlanResult | None = None

    # -- deterministic mode -------------------------------------------------------------------
    def initial(self, state: PlannerState) -> PlanResult:
        res = self._planners[self._active].solve(state, self.tracker.forecasts())
        if self.options.realtime:
            self._planners[1].solve(state, self.tracker.forecasts())  # warm the second buffer
        self._publish(res)
        self._last_request_s = state.t_s
        return res

    def _publish(self, res: PlanResult) -> None:
        self.result = res
        self.version += 1
        self.solve_ms.append(res.solve_time_s * 1e3)
        self.reused.append(res.reused_stages)
        self.computed.append(res.computed_stages)

    def on_step(self, obs: Observation) -> None:
        """Advance the task to ``obs.t_s``: maybe request a solve, maybe publish one."""
        changed = self.tracker.update(obs)
        t = obs.t_s
        due = t - self._last_request_s >= self.scenario.eco.replan_period_s - 1e-9
        if self.options.realtime:
            self._realtime_step(obs, changed or due)
            return
        if self._pending is not None and t >= self._pending[0] - 1e-9:
            _, state, fcs = self._pending
            self._pending = None
            self._publish(self._planners[0].solve(state, fcs))
        if (changed or due) and self._pending is None and not obs.done:
            state = PlannerState(min(obs.s_m, self.scenario.road.length_m), obs.v_mps, t)
            self._pending = (t + self.scenario.eco.planner_latency_s, state, self.tracker.forecasts())
            self._last_request_s = t
            if self.scenario.eco.planner_latency_s == 0.0:
                _, state, fcs = self._pending
                self._pending = None
                self._publish(self._planners[0].solve(state, fcs))

    # -- realtime mode ---------------------------------------------------------------------------
    def _realtime_step(self, obs: Observation, want: bool) -> None:
        if self._worker is not None and not self._worker.is_alive():
            self._worker.join()
            self._worker = None
            if self._worker_result is not None:
                self._active = 1 - self._active
                self._publish(self._worker_result)
        if want and self._worker is None and not obs.done:
            state = PlannerState(min(obs.s_m, self.scenario.road.length_m), obs.v_mps, obs.t_s)
            fcs = self.tracker.forecasts()
            planner = self._planners[1 - self._active]
            self._last_request_s = obs.t_s

            def work() -> None:
                self._worker_result = planner.solve(state, fcs)

            self._worker = threading.Thread(target=work, name="eco-planner", daemon=True)
            self._worker.start()

    def close(self) -> None:
        if self._worker is not None:
            self._worker.join()
            self._worker = None

    def reference(self, obs: Observation, dt_s: float, n: int) -> np.ndarray:
        return self.result.policy.reference(obs.s_m, obs.v_mps, obs.t_s, dt_s, n)


def offline_reference(plan: PlanResult, t_s: float, v_mps: float, dt_s: float, n: int) -> np.ndarray:
    """Reference of the offline controller: the speed the initial plan had at each future time
    (open loop in time: a delay is never absorbed; after the plan's end, its final speed)."""
    t_plan, v_plan = plan.trajectory.t_s, plan.trajectory.v_mps
    out = np.interp(t_s + dt_s * np.arange(n + 1), t_plan, v_plan)
    out[0] = v_mps
    return out


class EpisodeMetrics:
    """Ground-truth metrics of an episode, accumulated step by step (summary.json fields).

    Definitions: wheel energy = integral of max(F_wheel v, 0) dt (the applied torque is constant
    over a step, so F ds); a red-light violation is the front bumper crossing a stop line while
    that signal is red; a collision is a true gap <= 0 (counted once per contact); a stop is the
    speed falling below ``STOP_SPEED_MPS`` after the start.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.energy_j = 0.0
        self.violation_events: list[dict] = []
        self.collisions = 0
        self._in_collision = False
        self.min_gap_m = math.inf
        self.stops = 0
        self._moving = False

    def update(self, s_prev: float, v_prev: float, obs_new: Observation, info) -> None:
        """Account one step from (s_prev, v_prev) to ``obs_new`` with ground truth ``info``."""
        ds = obs_new.s_m - s_prev
        self.energy_j += max(info.applied_torque_nm / self.scenario.vehicle.wheel_radius_m * ds, 0.0)
        for c in info.crossings:
            if c.phase == Phase.RED:
                self.violation_events.append({"signal_index": c.signal_index, "t_s": c.t_s, "v_mps": c.v_mps})
        if info.collision and not self._in_collision:
            self.collisions += 1
        self._in_collision = info.collision
        if info.true_gap_m is not None:
            self.min_gap_m = min(self.min_gap_m, info.true_gap_m)
        if v_prev >= STOP_SPEED_MPS:
            self._moving = True
        if self._moving and v_prev >= STOP_SPEED_MPS > obs_new.v_mps:
            self.stops += 1

    def summary_fields(self, trace: Trace, obs_final: Observation, t0_s: float, completed: bool) -> dict:
        """The physical fields of summary.json (energy at equal final speed included)."""
        sc = self.scenario
        length = sc.road.length_m
        v = trace.array("v_mps")
        v_final = obs_final.v_mps
        missing_ke_j = 0.5 * sc.vehicle.mass_kg * max(sc.road.speed_limit_at(length) ** 2 - v_final**2, 0.0)
        return {
            "completed": bool(completed), "travel_time_s": float(obs_final.t_s - t0_s),
            "distance_m": float(min(obs_final.s_m, length) - (trace.columns["s_m"][0] if len(trace) else 0.0)),
            "wheel_energy_kwh": j_to_kwh(self.energy_j), "final_speed_mps": float(v_final),
            "wheel_energy_kwh_at_equal_final_speed": j_to_kwh(self.energy_j + missing_ke_j),
            "stops": int(self.stops), "mean_speed_mps": float(v.mean()) if len(v) else 0.0,
            "std_speed_mps": float(v.std()) if len(v) else 0.0,
            "min_gap_m": (float(self.min_gap_m) if math.isfinite(self.min_gap_m) else None),
            "red_light_violations": len(self.violation_events),
            "red_light_violation_events": self.violation_events, "collisions": int(self.collisions),
        }


def _stats_ms(values: list[float]) -> dict:
    if not values:
        return {"median": None, "p99": None, "max": None}
    a = np.asarray(values)
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "max": float(a.max())}


def _valid_state(obs: Observation) -> bool:
    """Ego state usable by the planner (:func:`~ecoacc.models.observation.ego_state_problem`)."""
    return not ego_state_problem(obs)


def _guarded(guard: ObservationGuard) -> Callable[[Observation], Observation]:
    """``guard.filter`` that never stops the loop: if the guard itself fails, the raw observation
    goes on to the ACC, whose own checks and fallback chain handle it."""
    def see(obs: Observation) -> Observation:
        try:
            return guard.filter(obs)
        except Exception:  # noqa: BLE001 - the control loop must keep running
            return obs

    return see


def run_episode(scenario: Scenario, env: Environment, *, seed: int, options: LoopOptions | None = None,
                traffic: str = "unknown", progress: Callable[[float, float], None] | None = None,
                acc: AccController | None = None, guard: ObservationGuard | None = None) -> EpisodeResult:
    """Drive one episode of ``env`` with the chosen controller; never raises for solver trouble.

    The control stack: every observation passes through the observation guard
    (:class:`~ecoacc.control.guard.ObservationGuard`: stale or missing SPaT, invalid sensor
    values) before the planner and the ACC see it, unless ``options.guard`` is false.
    ``progress(s_m, length_m)`` is called about every 10 simulated seconds. ``acc`` replaces
    the default ``AccController`` (e.g. one whose MPC injects failures, for fault campaigns) and
    ``guard`` the default ``ObservationGuard(scenario)``. An observation whose ego state is still
    invalid after the guard (NaN, inf, negative speed or position) is passed to the ACC, whose
    fallback chain handles it, while the planner keeps its last policy and reference.
    """
    options = options or LoopOptions()
    acc_cfg = scenario.acc
    dt, n_h = acc_cfg.dt_s, acc_cfg.horizon_steps
    max_t = options.max_time_s if options.max_time_s is not None else scenario.eco.max_travel_time_s
    length = scenario.road.length_m
    acc = acc if acc is not None else AccController(scenario, realtime=options.realtime)
    guard = guard if guard is not None else ObservationGuard(scenario)
    guard.reset()
    see = _guarded(guard) if options.guard else (lambda o: o)  # what the controllers get
    obs = see(env.reset(seed))
    t0 = obs.t_s
    eco: EcoTask | None = None
    initial_plan = None
    if options.controller in ("eco-acc", "eco-offline"):
        eco = EcoTask(scenario, options)
        if _valid_state(obs):
            initial_plan = eco.initial(PlannerState(obs.s_m, obs.v_mps, obs.t_s))
    trace = Trace()
    metrics = EpisodeMetrics(scenario)
    mpc_ms: list[float] = []
    fallback_steps = 0
    cruise_steps = 0  # eco-acc steps on the cruise reference (the current plan is infeasible)
    sources: dict[str, int] = {}
    deadline_misses = 0
    wall0 = time.perf_counter()
    next_progress = t0
    completed = False
    step_wall_s = dt / options.time_scale
    last_v_ref: np.ndarray | None = None
    try:
        while True:
            t = obs.t_s
            if obs.done:
                completed = t - t0 <= max_t + 1e-9
                break
            if t - t0 >= max_t:
                break
            step_start = time.perf_counter()
            if eco is not None and initial_plan is None and _valid_state(obs):
                initial_plan = eco.initial(PlannerState(obs.s_m, obs.v_mps, obs.t_s))
            if not _valid_state(obs) or (eco is not None and initial_plan is None):
                # the planner cannot use this state: keep the last reference (or hold still);
                # the ACC's own checks and fallback chain handle the invalid observation
                v_ref = last_v_ref if last_v_ref is not None else np.zeros(n_h + 1)
            elif options.controller == "eco-offline":
                v_ref = offline_reference(initial_plan, obs.t_s, obs.v_mps, dt, n_h)
            else:
                if options.controller == "eco-acc":
                    eco.on_step(obs)
                if options.controller == "eco-acc" and eco.result.feasible:
                    v_ref = eco.reference(obs, dt, n_h)
                else:  # acc-only; eco-acc while its plan is infeasible (not followed): the cruise reference
                    cruise_steps += options.controller == "eco-acc"
                    v_ref = np.full(n_h + 1, scenario.road.speed_limit_at(min(max(obs.s_m, 0.0), length)))
            last_v_ref = v_ref
            res = acc.step(obs, v_ref)
            if res.solve_time_s > 0:
                mpc_ms.append(res.solve_time_s * 1e3)
            if res.source != "mpc":
                fallback_steps += 1
            sources[res.source] = sources.get(res.source, 0) + 1
            nxt = obs.next_signal()
            s_prev, v_prev = obs.s_m, obs.v_mps
            raw, info = env.step(res.torque_nm)
            obs_new = see(raw)
            metrics.update(s_prev, v_prev, obs_new, info)  # on ground truth
            trace.add(
                t_s=t, s_m=s_prev, v_mps=v_prev, a_mps2=obs_new.a_mps2, wheel_torque_nm=info.applied_torque_nm,
                v_ref_mps=float(v_ref[1]), gap_m=info.true_gap_m if info.true_gap_m is not None else math.nan,
                lead_v_mps=info.lead_v_mps if info.lead_v_mps is not None else math.nan,
                next_signal_m=nxt.position_m if nxt else math.nan,
                next_signal_state=int(nxt.phase) if nxt else -1,
                source=res.source, mpc_status=res.status, planner_version=eco.version if eco else 0,
            )
            obs = obs_new
            if progress is not None and t >= next_progress:
                progress(obs.s_m, length)
                next_progress = t + 10.0
            if options.realtime:
                busy = time.perf_counter() - step_start
                if busy > step_wall_s:
                    deadline_misses += 1
                target = wall0 + (len(trace)) * step_wall_s
                pause = target - time.perf_counter()
                if pause > 0:
                    time.sleep(pause)
    finally:
        if eco is not None:
            eco.close()
    wall_s = time.perf_counter() - wall0
    summary = {
        "scenario": scenario.name, "controller": options.controller, "traffic": traffic, "seed": int(seed),
        "lambda": (options.lam if options.lam is not None else scenario.eco.lam),
        "reliability": (options.reliability if options.reliability is not None else scenario.eco.reliability),
        **metrics.summary_fields(trace, obs, t0, completed),
        "mpc_solve_ms": _stats_ms(mpc_ms),
        "planner_solve_ms": _stats_ms(eco.solve_ms if eco else []),
        "planner_solves": len(eco.solve_ms) if eco else 0,
        "planner_infeasible_steps": int(cruise_steps),
        "planner_reused_stages_mean": float(np.mean(eco.reused)) if eco and eco.reused else None,
        "planner_recomputed_stages": int(np.sum(eco.computed[1:])) if eco else 0,
        "fallback_steps": int(fallback_steps), "control_sources": sources,
        "steps": len(trace), "wall_time_s": wall_s,
        "realtime": bool(options.realtime), "deadline_misses": int(deadline_misses) if options.realtime else None,
        "initial_plan_feasible": (initial_plan.feasible if initial_plan is not None else None),
    }
    reds = tuple(env.red_windows(i, t0, obs.t_s + 1.0) for i in range(len(scenario.signals)))
    return EpisodeResult(summary=summary, trace=trace, initial_plan=initial_plan, red_windows=reds)
