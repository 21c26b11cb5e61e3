"""Chance-constrained eco-driving DP (paper §II-A, eq. 3-12): the planner and its policy.

Problem
    minimise  sum_k (T_w(k)[kN m]^2 + lambda / v(k)^2) ds^2        (eq. 4, with ds/v = dt)
              + energy_weight * sum_k max(T_w(k), 0) / R_w ds [kJ]  (positive wheel work; 0 = eq. 4)
    s.t.      space-domain dynamics (eq. 3), torque / acceleration / speed bounds (eq. 5-7),
              t(N) <= t_f (eq. 8), and at every stop line i the crossing time lies in
              [green onset + q_eta(alpha_i), green end] of some cycle (eq. 9-11),
              v(N) = v_end (the speed limit at the road end unless configured).
Terminal speed
    ``v(N) = v_end`` is a boundary condition, not a safety rule, and it can be out of reach: a
    lower speed zone or a stop at the last signal too close to the road end, or a re-plan
    from the last stages of the road, where no admissible acceleration gets there in time.
    Then no plan of the exact DP is admissible. Such a solve is repeated by a second planner
    with the *relaxed* terminal (built on first use, :data:`~ecoacc.planning.grid.TERMINALS`):
    every speed from ``eco.min_speed_mps`` to ``v_end`` may end the plan and a speed ``v``
    short of it costs ``TERMINAL_SHORTFALL_S_PER_MPS * (v_end - v)`` seconds at the initial
    window-penalty slope (a metre per second short as a second outside a window, so the plan
    ends as fast as it can without giving up a crossing window; escalation raises only the
    window slope). The exact plan is kept whenever it is feasible, so a reachable terminal
    speed is met exactly as before; a relaxed plan says so (``PlanResult.terminal``,
    ``final_speed_mps``).

Method
    Backward DP over space stages on a (v, t) grid (:mod:`ecoacc.planning.kernel`), with moves
    of one stage to any grid speed and of 2..``eco.move_stages_max`` stages to the next grid
    speed down or up (:mod:`ecoacc.planning.grid`). The time
    constraints are exact penalties: ``penalty`` per second of violation, charged at the exact
    arrival time of every transition into a stop line. Two measured pitfalls bound the slope:
    too small, and the time term outbids it (plans cut through windows at large lambda); too
    large, and linear interpolation in t over-estimates values near every window edge by up
    to ``penalty * dt / 4``, which on some corridors hid the best crossing window (costs up to
    60 % higher at dt = 0.25 s). So the slope starts small, ``PENALTY_PER_LAMBDA *
    max(lambda, LAMBDA_FLOOR)``, and is escalated (x ``PENALTY_ESCALATION``, full re-solve)
    whenever the re-simulated plan still violates: past the constraint's multiplier the
    penalised optimum is the constrained optimum. The raised slope is kept for later re-solves,
    up to ``PENALTY_ESCALATION ** MAX_ESCALATIONS`` times the initial one over the planner's
    life. The optimal trajectory is re-simulated with
    *exact* times and every constraint is checked on it: a plan that still violates is
    reported infeasible with the constraint, the position and the amount, never raised.

Waiting at a standstill
    Every move is at least ``eco.min_speed_mps`` fast, so from a standing car (a red line just
    ahead, a queue) every plan would cross within seconds. Its first move may also begin after
    a wait of up to ``eco.max_wait_s`` (:func:`ecoacc.planning.kernel.lookahead`), charged as a
    first stage that much longer; the time ranges of a standing start reach that much later.

Re-solving
    ``V[k]`` depends only on the windows of the stop lines beyond boundary ``k``. The planner
    remembers the windows and the time ranges of its last solve; a re-solve recomputes only
    the stages up to the last stop line whose windows changed (or whose time range is not
    covered any more) and reuses the rest (``PlanResult.reused_stages``).

Time budget
    With ``eco.trade_off = "time-budget"`` each solve runs a fastest pass first (a planner of
    its own at ``LAMBDA_FASTEST``, re-solved incrementally like this one) and then this DP with
    the deadline ``t0 + (1 + max_delay_pct / 100) * fastest`` instead of ``t_f``
    (:meth:`EcoPlanner._apply_time_budget`).

Size: the planner, its policy and result objects, the exact re-simulation of its plan and the
time budget share the value function and its bookkeeping; split, they would pass it around.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ecoacc.choices import TRADE_OFFS
from ecoacc.config.scenario import Scenario
from ecoacc.errors import ConfigError, InfeasibleError
from ecoacc.jit_cache import notice_once
from ecoacc.models.signals import SignalForecast
from ecoacc.models.vehicle import VehicleModel
from ecoacc.planning import kernel, plan_kernels
from ecoacc.planning.budget import check_planner_size
from ecoacc.planning.grid import (
    J_PER_KJ,
    TERMINALS,
    StageGrid,
    build_grid,
    kernel_params,
    speed_grid_step_mps,
    terminal_index,
)
from ecoacc.units import J_PER_KWH

PENALTY_PER_LAMBDA = 200.0  # [1/s] initial exact-penalty slope per unit of lambda
LAMBDA_FLOOR = 10.0  # [-] lambda used for the initial slope when lambda is smaller
PENALTY_ESCALATION = 4.0  # [-] factor applied to the slope when a plan still violates
MAX_ESCALATIONS = 5  # [-] escalations of the slope in a planner's life; then a violating plan is infeasible
WINDOW_TOL_S = 1e-6  # [s] tolerance of the exact window check on the re-simulated plan
WINDOW_MEMO_SIZE = 256  # [-] remembered crossing-window sets per planner (cleared when full)
RANGE_MARGIN_CELLS = 2  # [-] extra time cells around the forward-reachable range
WIDTH_SLACK_CELLS = 8  # [-] spare cells per compact value row
BOUND_SLACK = 1.25  # [-] factor on the cost bound of the time-range pruning (keeps off-plan states)
COARSE_DV_FACTORS = (3, 2, 1)  # [-] speed steps of the bounding pre-solve, in fine speed steps, first that fits
COARSE_DT_FACTOR = 4  # [-] time step of the bounding pre-solve, in fine time steps
WINDOW_HORIZON_PAD_S = 300.0  # [s] windows are listed up to t_f + this
LAMBDA_FASTEST = 1000.0  # [-] lambda of the time budget's fastest pass (the largest a user may set)
BUDGET_TOL_S = 1.0  # [s] a time budget closer than this to the fastest arrival is widened
BUDGET_NEWS_FRACTION = 0.1  # [-] news bringing the fastest arrival this share of the trip earlier resets it
TERMINAL_SHORTFALL_S_PER_MPS = 1.0  # [s/(m/s)] relaxed terminal: a m/s short costs as a second outside a window


@dataclass(frozen=True)
class PlannerState:
    """A state of the space-domain problem: position, speed, time."""

    s_m: float = 0.0
    v_mps: float = 0.0
    t_s: float = 0.0


@dataclass(frozen=True)
class Violation:
    """A constraint the re-simulated plan does not meet."""

    constraint: str  # "window" | "deadline" | "no_admissible_control"
    position_m: float
    detail: str
    amount: float = 0.0  # seconds outside the window / past the deadline


@dataclass(frozen=True)
class Crossing:
    """Where and when the plan crosses a stop line, and inside which window."""

    signal_index: int
    position_m: float
    time_s: float
    speed_mps: float
    window: tuple[float, float] | None


@dataclass(frozen=True)
class Trajectory:
    """The plan at the stage boundaries (torque is that of the stage that starts there); a plan
    that waits at a standstill first has a second point at the start position, the wait later
    (zero torque: the brakes hold the car)."""

    s_m: np.ndarray
    t_s: np.ndarray
    v_mps: np.ndarray
    wheel_torque_nm: np.ndarray


@dataclass(frozen=True)
class Policy:
    """The optimal control from any (s, v, t) of the last solve (Bellman one-step lookahead).

    Valid while its planner has not been re-solved (the planner owns the value arrays);
    queries take the planner's lock so a concurrent re-solve never tears a read.
    """

    planner: EcoPlanner
    version: int

    def _check(self) -> None:
        if self.version != self.planner._version:
            raise RuntimeError("stale Policy: the planner has been re-solved since")  # pragma: no cover

    def control(self, s_m: float, v_mps: float, t_s: float) -> tuple[float, float, float]:
        """``(v_next_target_mps, accel_mps2, wheel_torque_nm)`` of the optimal move from (s, v, t).

        Where the policy first waits at a standstill (:func:`~ecoacc.planning.kernel.lookahead`):
        ``(0, 0, 0)`` at rest (the brakes hold the car), else 0 with comfort braking to rest."""
        p = self.planner
        with p._lock:
            self._check()
            k = p.grid.stage_of(s_m)
            j, _val, a, _dt, T, tk, *_, wait = kernel.lookahead(*p._look_args(k, s_m, v_mps, t_s))
        veh = p.scenario.vehicle
        if j >= 0 and wait > 0.0:  # wait at a standstill first: brake to rest, or stay there
            if v_mps <= 0.0:
                return 0.0, 0.0, 0.0  # the brakes hold the car: no wheel torque (as the plan's trajectory)
            a = veh.accel_min_mps2
            return 0.0, float(a), float(VehicleModel(veh).torque_for_accel_nm(a, v_mps))
        if j < 0:
            if tk == p.grid.n_stages:  # short of the end: head for the terminal speed
                v_end = float(p.grid.v_mps[p.grid.terminal_j])
                a = (v_end**2 - v_mps**2) / (2.0 * max(p.scenario.road.length_m - s_m, 1e-6))
                a = min(max(a, veh.accel_min_mps2), veh.accel_max_mps2)
                return v_end, a, float(VehicleModel(veh).torque_for_accel_nm(a, v_mps))
            return float(v_mps), float(veh.accel_min_mps2), float("nan")
        return float(p.grid.v_mps[j]), float(a), float(T)

    def value(self, s_m: float, v_mps: float, t_s: float) -> float:
        """Optimal cost-to-go from (s, v, t) (inf when no admissible move exists)."""
        p = self.planner
        with p._lock:
            self._check()
            k = p.grid.stage_of(s_m)
            j, val, *_ = kernel.lookahead(*p._look_args(k, s_m, v_mps, t_s))
        return float(val) if j >= 0 else math.inf

    def reference(self, s_m: float, v_mps: float, t_s: float, dt_s: float, n_steps: int) -> np.ndarray:
        """Speeds the policy asks for at ``t_s + i dt_s``, i = 0..n_steps (the MPC reference)."""
        p = self.planner
        with p._lock:
            self._check()
            return kernel.rollout_time(
                p._V, p._base, p.grid.s_m, p.grid.v_mps, float(s_m), float(v_mps), float(t_s), float(dt_s),
                int(n_steps), *p._tail_args(),
            )


def new_value_function(shape: tuple[int, int, int]) -> np.ndarray:
    """Storage of a value function, uninitialised: the backward pass writes every cell of a row
    that any later read can reach (its fill range), and nothing reads outside it
    (``tests/planning/test_value_function_reads.py`` fills the storage with an attractive
    sentinel and finds the same plans). Skipping the fill saves the write of the whole array,
    and the pages of the cells never used are never touched."""
    return np.empty(shape, dtype=np.float32)


@dataclass(frozen=True)
class PlanResult:
    """Outcome of :meth:`EcoPlanner.solve`. ``feasible`` is False with ``violations`` if not."""

    feasible: bool
    status: str  # "optimal" | "infeasible"
    message: str
    violations: tuple[Violation, ...]
    cost: float  # DP value at the start state (includes penalties if infeasible)
    torque_cost: float  # sum of (T_w [kN m])^2 ds^2 along the re-simulated plan
    time_cost_s2: float  # sum of dt^2 along the plan (times lambda: the time term of eq. 4)
    travel_time_s: float
    wheel_energy_kwh: float
    solve_time_s: float
    reused_stages: int
    computed_stages: int
    trajectory: Trajectory
    crossings: tuple[Crossing, ...]
    policy: Policy
    lam: float
    reliability: float
    grid_info: dict = field(default_factory=dict)
    trade_off: str = "lambda"  # "time-budget" | "lambda" (eco.trade_off)
    deadline_s: float = math.nan  # the arrival deadline of this solve [s] (absolute time)
    fastest_travel_time_s: float = math.nan  # time-budget: the fastest pass's travel time [s]
    terminal: str = "exact"  # "exact": the plan ends at target_final_speed_mps; "relaxed": at most at it
    final_speed_mps: float = math.nan  # the plan's speed at the road end [m/s]
    target_final_speed_mps: float = math.nan  # the terminal speed of the grid (v_end) [m/s]

    @property
    def near_miss(self) -> bool:
        """Infeasible only by the DP's own time resolution: every violation a crossing window or
        the deadline missed by at most one time cell of the grid (``grid_info["dt_s"]``).

        The DP keeps time on a grid of ``eco.dt_s``; the exact re-simulation of its plan can land
        a crossing the grid puts inside a window a few hundredths of a second outside it, and no
        escalation of the penalty moves a plan the grid already counts as inside. A random
        corridor's first plan at eta = 0.7 missed two windows 2 km ahead by 0.03 and 0.15 s;
        taken for infeasible, it sent ECO-ACC onto the cruise reference, into a red and 57 %
        above the clairvoyant bound. The closed loop follows such a plan
        (:attr:`followable`): it is re-solved every ``eco.replan_period_s`` as the car nears
        the lines, and the ACC enforces the light whatever the plan says."""
        cell = self.grid_info.get("dt_s")
        return (not self.feasible and bool(self.violations) and cell is not None
                and all(v.constraint in ("window", "deadline") and 0.0 <= v.amount <= float(cell)
                        for v in self.violations))

    @property
    def followable(self) -> bool:
        """The closed loop follows this plan: feasible, or a :attr:`near_miss`."""
        return self.feasible or self.near_miss

    def raise_for_status(self) -> None:
        """Raise :class:`InfeasibleError` if the plan is infeasible."""
        if not self.feasible:
            raise InfeasibleError(self.message)


class EcoPlanner:
    """Build once, solve many: the DP tables are built in the constructor.

    Parameters
    ----------
    scenario : Scenario
    lam : float, optional
        Travel-time weight (overrides ``eco.lambda``).
    reliability : float, optional
        Chance-constraint reliability eta (overrides ``eco.reliability``).
    dt_s : float, optional
        Time-grid step of the value function (overrides ``eco.dt_s``).
    trade_off : {"time-budget", "lambda"}, optional
        Overrides ``eco.trade_off``. ``"time-budget"``: every solve first finds the fastest plan
        that meets every chance constraint (a pass at ``LAMBDA_FASTEST`` on a planner of its own)
        and then minimises eq. 4 subject to arriving at most ``eco.max_delay_pct`` later
        (module docstring: Time budget). ``"lambda"``: eq. 4 alone.
    """

    def __init__(self, scenario: Scenario, *, lam: float | None = None, reliability: float | None = None,
                 dt_s: float | None = None, penalty_per_s: float | None = None, prune: bool = True,
                 trade_off: str | None = None, terminal: str = "exact") -> None:
        eco = scenario.eco
        if trade_off is not None and trade_off not in TRADE_OFFS:
            raise ConfigError("trade_off", trade_off, "one of " + ", ".join(map(repr, TRADE_OFFS)))
        if terminal not in TERMINALS:
            raise ConfigError("terminal", terminal, "one of " + ", ".join(map(repr, TERMINALS)))
        if lam is not None and not (0.0 <= lam <= 1000.0) or (lam is not None and not math.isfinite(lam)):
            raise ConfigError("lambda", lam, "a number in [0, 1000]")
        if reliability is not None and not (0.0 <= reliability <= 1.0):
            raise ConfigError("reliability", reliability, "a number in [0, 1]")
        if dt_s is not None and not (0.0 < dt_s <= 10.0):
            raise ConfigError("dt_s", dt_s, "a number in (0, 10]")
        check_planner_size(scenario, dt_s)  # a one-line error before anything large is allocated
        notice_once()  # the DP kernels compile on a first run: say so once
        self.scenario = scenario
        self.lam = eco.lam if lam is None else float(lam)
        self.reliability = eco.reliability if reliability is None else float(reliability)
        self.dt_grid = eco.dt_s if dt_s is None else float(dt_s)
        self.t_f = eco.max_travel_time_s
        self.trade_off = eco.trade_off if trade_off is None else trade_off
        self.max_delay_pct = eco.max_delay_pct
        self.yellow_margin_s = eco.yellow_margin_s
        self._fastest: EcoPlanner | None = None  # the time budget's fastest pass (built on first use)
        self._budget_deadline_s: float | None = None  # the time budget's deadline (absolute) [s]
        self._budget_earliest_s = math.inf  # the fastest arrival when that deadline was set (absolute) [s]
        self._budget_trip_s = 0.0  # the fastest trip then [s]
        self.terminal = terminal
        self._relaxed: EcoPlanner | None = None  # the relaxed-terminal planner (built on first use)
        self._probe: EcoPlanner | None = None  # the deadline diagnosis's planner (built on first use)
        self.grid: StageGrid = build_grid(scenario, self.lam, terminal)
        g = self.grid
        n, n_v = g.n_stages, len(g.v_mps)
        # per stage, the least and largest finite stage time (0 for a stage without one: numpy's
        # nanmin would warn of it)
        dt = g.dt_s.reshape(n, -1)
        ok = np.isfinite(dt)
        some = ok.any(axis=1)
        self._dt_min = np.where(some, np.min(np.where(ok, dt, np.inf), axis=1), 0.0)
        self._dt_max = np.where(some, np.max(np.where(ok, dt, -np.inf), axis=1), 0.0)
        self._rem_min = np.concatenate([np.cumsum(self._dt_min[::-1])[::-1], [0.0]])
        # the least time cost per lambda of the stages from k on: sum of dt_min^2 [s^2]
        self._rem_sq_min = np.concatenate([np.cumsum((self._dt_min**2)[::-1])[::-1], [0.0]])
        veh = scenario.vehicle
        dt_max = float(np.max(self._dt_max))
        self.penalty = PENALTY_PER_LAMBDA * max(self.lam, LAMBDA_FLOOR)
        # the relaxed terminal's price of a m/s short of v_end (fixed: escalation raises windows only)
        self._shortfall_per_mps = self.penalty * TERMINAL_SHORTFALL_S_PER_MPS if terminal == "relaxed" else 0.0
        self._escalate = penalty_per_s is None
        self._use_bound = prune
        self._coarse: EcoPlanner | None | bool = None
        if penalty_per_s is not None:
            self.penalty = float(penalty_per_s)
        # the highest slope escalation may reach, over the planner's life (a state that stays
        # infeasible, e.g. at a red, must not raise it at every re-plan: the slope grew by 4^5 per
        # re-plan, to float32 overflow, and every later plan carried its interpolation bias)
        self._penalty_cap = self.penalty * PENALTY_ESCALATION**MAX_ESCALATIONS
        self._max_shift = int(math.ceil(dt_max / self.dt_grid)) + 2
        self._n_t = int(math.ceil((self.t_f + dt_max) / self.dt_grid)) + self._max_shift + 2 * RANGE_MARGIN_CELLS + 4
        self._base = np.zeros(n + 1, dtype=np.int64)
        _, _, f_lo, f_hi = self._ranges(0, 0.0, None, 0.0)  # the default start: at rest
        self._width = int(np.max(f_hi - f_lo)) + 1 + WIDTH_SLACK_CELLS
        self._V = new_value_function((n + 1, n_v, self._width))
        self._lo = np.zeros(n + 1, dtype=np.int64)
        self._hi = np.zeros(n + 1, dtype=np.int64)
        self._fill_lo = np.zeros(n + 1, dtype=np.int64)
        self._fill_hi = np.zeros(n + 1, dtype=np.int64)
        self._valid_from = n + 2  # stages >= this hold a valid value function
        self._win_sig: list[bytes | None] = [None] * len(scenario.signals)
        self._window_memo: dict[tuple, tuple] = {}  # (signal, what is known of it, t1) -> (config, windows, signature)
        self._windows = self._pack_windows([SignalForecast(sg) for sg in scenario.signals])
        self._params = kernel_params(veh)
        self._grade = g.grade_rad
        self._lock = threading.RLock()
        self._version = 0

    # ------------------------------------------------------------------------------------
    def _pack_windows(self, forecasts: Sequence[SignalForecast]):
        t1 = self.t_f + WINDOW_HORIZON_PAD_S
        starts, ends, ptr, sigs = [], [], [0], []
        for idx, fc in enumerate(forecasts):
            w, sig = self._signal_windows(idx, fc, t1)
            starts.extend(w[:, 0])
            ends.extend(w[:, 1])
            ptr.append(len(starts))
            sigs.append(sig)
        return (np.asarray(starts, dtype=np.float64), np.asarray(ends, dtype=np.float64),
                np.asarray(ptr, dtype=np.int64), sigs)

    def _signal_windows(self, idx: int, fc: SignalForecast, t1: float) -> tuple[np.ndarray, bytes]:
        """Crossing windows of signal ``idx`` up to ``t1`` and their signature, remembered: a
        re-solve asks again for every signal, and most have learnt nothing new since."""
        key = (idx, fc.known_onsets_s, fc.live, id(fc.history), fc.seen_queue_s, fc.seen_at_s, t1)
        hit = self._window_memo.get(key)
        if hit is not None and hit[0] is fc.config:
            return hit[1], hit[2]
        w = fc.crossing_windows(-WINDOW_HORIZON_PAD_S, t1, self.reliability, self.yellow_margin_s,
                                self.scenario.crossing_hold_s)
        if len(self._window_memo) >= WINDOW_MEMO_SIZE:
            self._window_memo.clear()
        self._window_memo[key] = (fc.config, w, np.round(w, 9).tobytes())
        return w, self._window_memo[key][2]

    def _look_args(self, k: int, s: float, v: float, t: float):
        g = self.grid
        return (self._V, self._base, g.s_m, g.v_mps, int(k), float(s), float(v), float(t), *self._tail_args())

    def _tail_args(self):
        g = self.grid
        ws, we, wp, _ = self._windows
        return (g.signal_at, ws, we, wp, self._lo, self._hi, self.dt_grid, self.penalty, self.lam,
                self._params, self._grade, self.scenario.eco.min_speed_mps, g.v_max_mps, g.terminal_lo_j, g.terminal_j,
                g.move_stages_max, self.scenario.eco.energy_weight / J_PER_KJ, self.scenario.eco.max_wait_s)

    def _ranges(self, k0: int, t0: float, bound: float | None = None, v0: float = math.inf):
        """Forward-reachable time ranges (cells) of every stage >= k0, capped by the deadline.

        From a standing start the first move may wait up to ``eco.max_wait_s``
        (:func:`ecoacc.planning.kernel.lookahead`): the ranges reach that much later.

        With a cost ``bound`` (an upper bound on the optimal cost from the start state), the
        ranges are also pruned by branch and bound: a path that reaches boundary ``k`` at time
        ``t`` has spent at least ``lambda sum dt^2 >= lambda (t - t0)^2 / (k - k0)``
        (Cauchy-Schwarz), so no path better than the bound can be later than
        ``t0 + sqrt(bound (k - k0) / lambda)``.
        """
        n = self.grid.n_stages
        lo = np.zeros(n + 1, dtype=np.int64)
        hi = np.zeros(n + 1, dtype=np.int64)
        fill_lo = np.zeros(n + 1, dtype=np.int64)
        fill_hi = np.zeros(n + 1, dtype=np.int64)
        # a start at rest (v = 0) may take 2 ds / v_min per stage for the first moves
        eco = self.scenario.eco
        t_hi = t0 + 4.0 * float(np.max(np.diff(self.grid.s_m))) / eco.min_speed_mps
        if v0 <= kernel.STANDSTILL_MPS:
            t_hi += eco.max_wait_s
        top = self._n_t - self._max_shift - 4
        # a row is read by every stage that moves into it: the one before, and up to
        # move_stages_max before (moves over several stages take at most the slowest one-stage
        # time, so the same shift bounds them)
        plan_kernels.time_ranges(int(k0), float(t0), t_hi, self._dt_min, self._dt_max, self._rem_min, self._rem_sq_min,
                                 float(self.t_f), -1.0 if bound is None else float(bound), float(self.lam),
                                 float(self.dt_grid), RANGE_MARGIN_CELLS, int(top), int(self.grid.move_stages_max),
                                 int(self._max_shift), int(self._n_t), lo, hi, fill_lo, fill_hi)
        return lo, hi, fill_lo, fill_hi

    def _set_range(self, k: int, lo, hi, fill_lo, fill_hi) -> None:
        self._lo[k], self._hi[k], self._fill_lo[k], self._fill_hi[k] = lo[k], hi[k], fill_lo[k], fill_hi[k]
        self._base[k] = fill_lo[k]

    # ------------------------------------------------------------------------------------
    def solve(self, state: PlannerState | None = None,
              forecasts: Sequence[SignalForecast] | None = None, *, diagnose: bool = True,
              relax: bool = True) -> PlanResult:
        """Solve from ``state`` (default: start of the road at rest at t = 0).

        ``diagnose``: an infeasible plan whose windows are violated is checked for whether the
        deadline is what rules them out (:meth:`_diagnose_deadline`, a solve of its own).
        ``relax``: an infeasible plan of the exact terminal is solved again with the relaxed
        one (module docstring: Terminal speed). The internal passes (the time budget's fastest
        pass, the relaxed planner itself) do neither: the solve that runs them does.

        ``forecasts`` (one per signal, default: the scenario's programs) carry what SPaT has
        revealed; stages beyond the last signal whose windows changed are reused.

        Exact penalty: the slope starts at ``PENALTY_PER_LAMBDA * max(lambda, LAMBDA_FLOOR)``
        (small, so its interpolation near window edges costs little accuracy) and is raised by
        ``PENALTY_ESCALATION`` and the problem re-solved whenever the re-simulated plan still
        violates a window or the deadline; past the multiplier of the constraint the penalised
        optimum is the constrained one. The raised slope is kept for later re-solves.
        """
        t_start = time.perf_counter()
        fastest = self._apply_time_budget(state or PlannerState(), forecasts)
        bound = self._cost_bound(state, forecasts)
        result = self._solve_once(state, forecasts, bound)
        if bound is not None and (not result.feasible or self._realised(result) > bound * (1.0 + 1e-9)):
            # the pruning is only exact when the plan found is within the bound: solve again in full
            self._valid_from = self.grid.n_stages + 2
            result = self._solve_once(state, forecasts, None)
        escalations = 0
        while self._escalate and self._can_escalate(result):
            self._raise_penalty()
            escalations += 1
            result = self._solve_once(state, forecasts, None)
        info = {**result.grid_info, "penalty_escalations": escalations}
        if fastest is not None:
            info["fastest_pass_s"] = fastest.solve_time_s
        result = dataclasses.replace(
            result, grid_info=info, trade_off=self.trade_off, deadline_s=self.t_f,
            fastest_travel_time_s=fastest.travel_time_s if fastest is not None else math.nan)
        if relax and not result.feasible and self.terminal == "exact":
            planner = self._relaxed_planner()
            relaxed = planner.solve(state, forecasts, diagnose=False) if planner is not None else None
            if relaxed is not None and relaxed.feasible:  # the terminal speed was out of reach (module docstring)
                result = relaxed
        if diagnose and not result.feasible and any(v.constraint == "window" for v in result.violations):
            result = self._diagnose_deadline(result, state or PlannerState())
        return dataclasses.replace(result, solve_time_s=time.perf_counter() - t_start)

    def _can_escalate(self, result: PlanResult) -> bool:
        """Whether a steeper penalty slope can still move ``result``: it violates a window or the
        deadline and the slope is below its cap."""
        return not result.feasible and self.penalty < self._penalty_cap * (1.0 - 1e-12) and any(
            v.constraint in ("window", "deadline") for v in result.violations)

    def _raise_penalty(self) -> None:
        """Escalate the slope by ``PENALTY_ESCALATION`` (up to its cap); every stored value used
        the old slope."""
        self.penalty = min(self.penalty * PENALTY_ESCALATION, self._penalty_cap)
        self._valid_from = self.grid.n_stages + 2

    def _relaxed_planner(self) -> EcoPlanner | None:
        """The planner with the relaxed terminal that takes over a solve the exact one finds
        infeasible (module docstring: Terminal speed), built on first use; None when it cannot
        be built (then the exact result stands: a solve never raises in the control loop)."""
        if self._relaxed is None:
            try:
                self._relaxed = EcoPlanner(self.scenario, lam=self.lam, reliability=self.reliability,
                                           dt_s=self.dt_grid, prune=self._use_bound, trade_off=self.trade_off,
                                           terminal="relaxed")
            except ConfigError:  # pragma: no cover - the same grid as this planner's, which was built
                return None
            self._relaxed._set_deadline(self.t_f)  # a moved deadline holds for it too (the time budget sets its own)
        return self._relaxed

    def _apply_time_budget(self, state: PlannerState, forecasts) -> PlanResult | None:
        """Time budget: solve the fastest pass from ``state`` and set this solve's deadline.

        The first solve sets ``deadline = t0 + (1 + max_delay_pct / 100) * fastest``; a re-solve
        keeps it while the fastest arrival from the new state is at least ``BUDGET_TOL_S``
        earlier, and otherwise (a delay in traffic, a later green) moves it to the same budget
        from the new state. It also moves it there when the fastest arrival is earlier than it was
        when the deadline was set by more than ``BUDGET_NEWS_FRACTION`` of the fastest trip then
        (and the budget). Following a plan never makes the fastest arrival earlier
        (every trip from the new state is one from the old); news does (the radar shows the lane
        empty where the learned queue delay had shut the green's first seconds, an earlier
        onset), and a kept deadline hands the energy pass that gain as slack. A gain of seconds
        is left to it (on the drawn corridors, setting the deadline again at every gain above
        the budget cost up to 9 points of saving at a few tenths of a per cent of time); a
        green window the news brings a cycle earlier is not (paired SUMO draw 160: its first
        plan, made at rest before the radar saw the lane, set a deadline 190 s past the fastest
        arrival of the next re-plan; the trip took 512 s, 417 s with the deadline set again).
        Otherwise the deadline is kept, so the budget is spent once over the trip, not granted
        again at every re-plan.
        With a live actuated signal (``SignalForecast.live``) it is set from
        every new state: the fastest arrival moves by whole cycles both ways as the broadcast
        changes, and a kept deadline would ratchet up to the latest pessimistic forecast and stay
        there. The fastest plan is itself a plan of this grid, so the energy pass
        always has a feasible schedule. Returns the fastest pass (None in ``lambda`` mode or
        when the fastest pass is infeasible: then the scenario's deadline applies).
        """
        if self.trade_off != "time-budget":
            return None
        if self._fastest is None:
            self._fastest = EcoPlanner(self.scenario, lam=LAMBDA_FASTEST, reliability=self.reliability,
                                       dt_s=self.dt_grid, trade_off="lambda", terminal=self.terminal)
        fast = self._fastest.solve(state, forecasts, diagnose=False, relax=False)
        max_tf = self.scenario.eco.max_travel_time_s
        if not fast.feasible:
            deadline = max_tf
        else:
            earliest = state.t_s + fast.travel_time_s
            deadline = self._budget_deadline_s
            live = forecasts is not None and any(fc.is_live for fc in forecasts)
            new = state.t_s + max(fast.travel_time_s * (1.0 + self.max_delay_pct / 100.0),
                                  fast.travel_time_s + BUDGET_TOL_S)
            news_s = max(new - earliest, BUDGET_TOL_S, BUDGET_NEWS_FRACTION * self._budget_trip_s)  # more: news
            keep = (deadline is not None and deadline >= earliest + BUDGET_TOL_S
                    and earliest >= self._budget_earliest_s - news_s
                    and (not live or abs(new - deadline) <= BUDGET_TOL_S))  # live: kept only within a second
            if not keep:
                deadline = self._budget_deadline_s = new
                self._budget_earliest_s, self._budget_trip_s = earliest, fast.travel_time_s
            deadline = min(deadline, max_tf)
        self._set_deadline(deadline)
        return fast if fast.feasible else None

    def _deadline_name(self) -> str:
        return "the time budget's deadline" if self.t_f < self.scenario.eco.max_travel_time_s else "max_travel_time_s"

    def _set_deadline(self, t_f: float) -> None:
        """Use ``t_f`` as the arrival deadline of the coming solves (every stored value is stale
        when it moves)."""
        if t_f == self.t_f:
            return
        self.t_f = float(t_f)
        self._valid_from = self.grid.n_stages + 2
        if isinstance(self._coarse, EcoPlanner):
            self._coarse._set_deadline(t_f)
        if self._relaxed is not None:
            self._relaxed._set_deadline(t_f)

    def _diagnose_deadline(self, result: PlanResult, state: PlannerState) -> PlanResult:
        """When windows are violated, tell whether the deadline is what makes them impossible:
        solve again with a generous deadline at the largest lambda (the fastest compliant plan)."""
        relaxed_tf = max(3.0 * self.t_f, self.t_f + 600.0)
        try:
            if self._probe is None or self._probe.scenario.eco.max_travel_time_s < relaxed_tf:
                # built once (re-plans that stay infeasible ask again), with a horizon to spare
                self._probe = EcoPlanner(self.scenario.with_eco(max_travel_time_s=relaxed_tf), lam=1000.0,
                                         reliability=self.reliability, dt_s=self.dt_grid, trade_off="lambda",
                                         terminal=self.terminal)
            self._probe._set_deadline(relaxed_tf)
            probe = self._probe._solve_once(state, self._forecasts)
        except ConfigError:  # pragma: no cover - the relaxed scenario is valid by construction
            return result
        if not probe.feasible:
            return result
        arrival = state.t_s + probe.travel_time_s
        if arrival <= self.t_f:
            return result
        v = Violation("deadline", float(self.scenario.road.length_m),
                      f"max_travel_time_s = {self.t_f:.1f} s is earlier than the fastest arrival that respects "
                      f"every crossing window ({arrival:.1f} s)", float(arrival - self.t_f))
        return dataclasses.replace(result, violations=(v, *result.violations),
                                   message=f"infeasible: {v.detail}; " + result.message.removeprefix("infeasible: "))

    def _realised(self, result: PlanResult) -> float:
        """Cost of the re-simulated plan (eq. 4, the energy term and a relaxed terminal's
        shortfall, without window and deadline penalties)."""
        energy_kj = result.wheel_energy_kwh * J_PER_KWH / J_PER_KJ
        short = max(result.target_final_speed_mps - result.final_speed_mps, 0.0) if self._shortfall_per_mps else 0.0
        return (result.torque_cost + self.lam * result.time_cost_s2 + self.scenario.eco.energy_weight * energy_kj
                + self._shortfall_per_mps * short)

    def _cost_bound(self, state: PlannerState | None, forecasts) -> float | None:
        """An upper bound on the optimal cost from ``state`` for the range pruning, or None.

        The cost of a feasible plan from the same state is one: that of a coarse pre-solve
        (speed step x the first of COARSE_DV_FACTORS that keeps the terminal speed on its grid,
        time step x COARSE_DT_FACTOR, same stages), times BOUND_SLACK so that states somewhat off the optimum
        (delays in traffic) stay inside the computed ranges.

        A coarse plan that still violates a window or the deadline has its slope escalated as
        :meth:`solve` escalates the fine one (kept for the coarse planner's later solves): on a
        1 s time grid a window can need a steeper slope than the fine grid does, and without a
        bound the fine solve computes every cell in range (3-5x the time on such corridors).
        The bound only prunes: a plan above it is solved again in full, so plans do not change.
        """
        if not self._use_bound or self.lam <= 0.0:
            return None
        coarse = self._coarse_planner()
        if coarse is None:
            return None
        res = coarse._solve_once(state, forecasts, None)
        while coarse._can_escalate(res):
            coarse._raise_penalty()
            res = coarse._solve_once(state, forecasts, None)
        if not res.feasible:
            return None
        return BOUND_SLACK * coarse._realised(res)

    def _coarse_planner(self) -> EcoPlanner | None:
        if self._coarse is False:
            return None
        if self._coarse is None:
            eco = self.scenario.eco
            v_end = self.scenario.final_speed_mps
            g = self.grid
            v_term = float(g.v_mps[g.terminal_j])  # the terminal speed on this grid
            sc = None
            # the coarsest speed step whose grid ends on the same terminal speed (that of a road
            # ending at 12.8 m/s is not a multiple of 0.6 m/s: 0.4, or the fine step itself)
            for factor in COARSE_DV_FACTORS:
                dv = eco.dv_mps * factor
                try:
                    cand = self.scenario.with_eco(dv_mps=dv, min_speed_mps=max(eco.min_speed_mps, dv))
                except ConfigError:
                    continue
                step = speed_grid_step_mps(cand)
                if abs(terminal_index(v_end, float(g.v_max_mps[-1]), step) * step - v_term) >= 1e-9:
                    continue
                sc = cand
                break
            if sc is None:
                self._coarse = False
                return None
            self._coarse = EcoPlanner(sc, lam=self.lam, reliability=self.reliability,
                                      dt_s=self.dt_grid * COARSE_DT_FACTOR, penalty_per_s=self.penalty,
                                      prune=False, trade_off="lambda", terminal=self.terminal)
            self._coarse._set_deadline(self.t_f)
        return self._coarse

    def _solve_once(self, state: PlannerState | None,
                    forecasts: Sequence[SignalForecast] | None, bound: float | None = None) -> PlanResult:
        state = state or PlannerState()
        for name, val in (("state.s_m", state.s_m), ("state.v_mps", state.v_mps), ("state.t_s", state.t_s)):
            if not math.isfinite(val):
                raise ConfigError(name, val, "a finite number")
        if not (0.0 <= state.s_m <= self.scenario.road.length_m):
            raise ConfigError("state.s_m", state.s_m, f"a position in [0, {self.scenario.road.length_m}]")
        if state.v_mps < 0.0:
            raise ConfigError("state.v_mps", state.v_mps, "a speed >= 0")
        if forecasts is None:
            forecasts = [SignalForecast(sg) for sg in self.scenario.signals]
        if len(forecasts) != len(self.scenario.signals):
            raise ConfigError("forecasts", len(forecasts), f"one forecast per signal ({len(self.scenario.signals)})")
        t_start = time.perf_counter()
        self._forecasts = list(forecasts)
        with self._lock:
            g = self.grid
            n = g.n_stages
            k0 = g.stage_of(state.s_m)
            windows = self._pack_windows(forecasts)
            lo, hi, fill_lo, fill_hi = self._ranges(k0, state.t_s, bound, state.v_mps)
            # deepest boundary whose value is still valid: after the last changed signal
            valid_from = self._valid_from
            for idx, sig in enumerate(windows[3]):
                if sig != self._win_sig[idx]:
                    b = int(np.flatnonzero(g.signal_at == idx)[0])
                    valid_from = max(valid_from, b)  # V[k] for k >= b does not see signal idx
            if int(np.max(fill_hi[k0:] - fill_lo[k0:])) + 1 > self._width:
                self._width = int(np.max(fill_hi[k0:] - fill_lo[k0:])) + 1 + WIDTH_SLACK_CELLS
                self._V = new_value_function((n + 1, len(g.v_mps), self._width))
                valid_from = n + 2
            for k in range(n, k0 - 1, -1):
                if k < valid_from:
                    break
                covered = (self._lo[k] <= lo[k] and self._hi[k] >= hi[k]
                           and self._fill_lo[k] <= fill_lo[k] and self._fill_hi[k] >= fill_hi[k])
                if not covered:
                    valid_from = k + 1
                    break
            valid_from = max(valid_from, k0)
            self._windows = windows
            terminal_computed = valid_from > n
            if terminal_computed:
                self._set_range(n, lo, hi, fill_lo, fill_hi)
                kernel.terminal_row(self._V, self._base[n], n, g.terminal_lo_j, g.terminal_j, fill_lo[n], fill_hi[n],
                                    self.dt_grid, self.t_f, self.penalty, g.v_mps, self._shortfall_per_mps)
                valid_from = n
            top = valid_from  # recompute stages k0 .. valid_from-1
            for k in range(k0, top):
                self._set_range(k, lo, hi, fill_lo, fill_hi)
            if top > k0:
                kernel.backward_pass(self._V, self._base, k0, top, g.j_lo, g.j_hi, g.cost, g.dt_s, g.m_ok,
                                     g.m_cost, g.m_dt_s, g.signal_at, windows[0], windows[1], windows[2], self._lo,
                                     self._hi, self._fill_lo, self._fill_hi, self.dt_grid, self.penalty)
            computed = top - k0 + int(terminal_computed)  # value rows (stages + terminal)
            reused = n + 1 - top - int(terminal_computed)
            self._valid_from = k0
            self._win_sig = list(windows[3])
            self._version += 1
            policy = Policy(self, self._version)
        solve_time = time.perf_counter() - t_start
        return self._evaluate(state, policy, solve_time, reused, computed)

    # ------------------------------------------------------------------------------------
    def _evaluate(self, state: PlannerState, policy: Policy, solve_time: float, reused: int,
                  computed: int) -> PlanResult:
        """Re-simulate the optimal trajectory with exact times and check every constraint."""
        g = self.grid
        ws, we, wp, _ = self._windows
        s, v, t = state.s_m, state.v_mps, state.t_s
        k = g.stage_of(s)
        violations: list[Violation] = []
        crossings: list[Crossing] = []
        length = g.s_m[-1]
        n_max = g.n_stages + 3  # the boundaries, the start and a wait's end
        out = [np.empty(n_max) for _ in range(4)]
        n_sig = len(self.scenario.signals) + 1
        cr = [np.empty(n_sig, dtype=np.int64), np.empty(n_sig), np.empty(n_sig), np.empty(n_sig),
              np.empty(n_sig, dtype=np.int64), np.empty(n_sig)]
        with self._lock:
            (n_pts, n_trq, n_cr, stuck, cost, energy_j, torque_cost, time_sq, s, v, t) = plan_kernels.evaluate_plan(
                *self._look_args(k, s, v, t), WINDOW_TOL_S, *out, *cr)
        for i in range(n_cr):
            sig, w = int(cr[0][i]), int(cr[4][i])
            pos, t_c = float(cr[1][i]), float(cr[2][i])
            win = (float(ws[w]), float(we[w])) if w >= 0 else None
            crossings.append(Crossing(sig, pos, t_c, float(cr[3][i]), win))
            if win is None:
                dist = float(cr[5][i])
                label = self.scenario.signals[sig].name or f"signal {sig}"
                violations.append(Violation(
                    "window", pos,
                    f"signals[{sig}] ({label}) at {pos:.0f} m crossed at {t_c:.1f} s, "
                    f"{dist:.1f} s outside every crossing window (eta = {self.reliability})",
                    dist))
        if stuck:
            violations.append(Violation("no_admissible_control", float(s),
                                        f"no admissible wheel torque from v = {v:.2f} m/s at s = {s:.1f} m"))
        s_l, t_l, v_l = out[0][:n_pts].tolist(), out[1][:n_pts].tolist(), out[2][:n_pts].tolist()
        T_l = out[3][:n_trq].tolist()
        cost, energy_j, torque_cost, time_sq, s, v, t = (float(x) for x in (cost, energy_j, torque_cost, time_sq,
                                                                            s, v, t))
        T_l.append(T_l[-1] if T_l else 0.0)
        if t > self.t_f + WINDOW_TOL_S and not any(x.constraint == "no_admissible_control" for x in violations):
            violations.append(Violation(
                "deadline", float(length),
                f"arrival at {t:.1f} s > {self._deadline_name()} = {self.t_f:.1f} s",
                float(t - self.t_f)))
        feasible = not violations
        v_end = float(g.v_mps[g.terminal_j])
        if feasible:
            message = f"optimal: {t - state.t_s:.1f} s, {energy_j / J_PER_KWH:.4f} kWh"
            if v < v_end - 1e-9:
                message += (f"; ends at {v:.2f} m/s, short of the terminal speed {v_end:.2f} m/s "
                            f"(out of reach with the exact terminal)")
        else:
            message = "infeasible: " + "; ".join(x.detail for x in violations)
        traj = Trajectory(np.asarray(s_l), np.asarray(t_l), np.asarray(v_l), np.asarray(T_l))
        return PlanResult(
            feasible=feasible, status="optimal" if feasible else "infeasible", message=message,
            violations=tuple(violations), cost=float(cost), torque_cost=float(torque_cost),
            time_cost_s2=float(time_sq), travel_time_s=float(t - state.t_s),
            wheel_energy_kwh=energy_j / J_PER_KWH, solve_time_s=solve_time, reused_stages=reused,
            computed_stages=computed, trajectory=traj, crossings=tuple(crossings), policy=policy,
            lam=self.lam, reliability=self.reliability, terminal=self.terminal, final_speed_mps=v,
            target_final_speed_mps=v_end,
            grid_info={"ds_m": self.scenario.eco.ds_m, "dv_mps": float(g.v_mps[1] - g.v_mps[0]), "dt_s": self.dt_grid,
                       "n_stages": g.n_stages, "n_speeds": len(g.v_mps), "n_times": self._n_t,
                       "penalty_per_s": self.penalty, "value_function_mb": self._V.nbytes / 1e6},
        )
