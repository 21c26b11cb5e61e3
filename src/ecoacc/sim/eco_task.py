"""The eco-driving task of the closed loop (paper §III-B): SPaT in, a published policy out.

:class:`SpatTracker` turns V2I SPaT into the planner's signal forecasts (observed green onsets);
:class:`EcoTask` owns the planner(s), decides when to re-solve and publishes the policies:

* it re-solves from the current state when SPaT reveals a change (a green onset that differs
  from the program, e.g. an adaptive signal's red extension) and every ``eco.replan_period_s``;
* deterministic mode: a solve requested at time t is published at ``t + eco.planner_latency_s``
  of *simulated* time, so the loop stays deterministic (the 200 ms task keeps using the previous
  policy meanwhile);
* realtime mode (``EcoTaskSettings.realtime``): the solve runs in a worker thread (the numba
  kernels release the GIL) on its own planner (double-buffered, so a query never waits for a
  solve).

:func:`offline_reference` is the reference of the offline controller (the initial plan's speed
as a function of time).
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.models.actuated import LiveTiming
from ecoacc.models.observation import Observation
from ecoacc.models.queue import QueueView, seen_queue_delay_s
from ecoacc.models.signals import Phase, SignalForecast, SignalTimeline, pmf_quantile
from ecoacc.planning.dp import EcoPlanner, PlannerState, PlanResult

ONSET_TOL_S = 1e-6  # [s] an observed onset this close to the program is not news
LIVE_REPLAN_TOL_S = 1.0  # [s] an actuated signal's broadcast end moving less than this is not news
QUEUE_REPLAN_TOL_S = 1.0  # [s] a seen queue delay moving less than this is not news


@dataclass(frozen=True, kw_only=True)
class EcoTaskSettings:
    """How the eco-driving task plans: lambda and eta overrides (None: the scenario's), and
    whether it solves concurrently in real time."""

    lam: float | None = None
    reliability: float | None = None
    realtime: bool = False
    # the learned history of each actuated signal (``ActuatedHistory``, None: plan it on its
    # timing sheet), given by an environment that knows its controllers: the tuple, or the
    # environment's ``signal_histories`` itself, called only by a controller that plans (a SUMO
    # history is learned on first use)
    signal_histories: tuple | Callable[[], tuple | None] | None = field(default=None, compare=False)
    # what the ego's radar shows of the queue at the next stop line (``ecoacc.models.queue.QueueView``:
    # its range and the traffic's discharge), given by the environment: the view, or the
    # environment's ``queue_view`` itself; None, or ``eco.see_queues = "off"``: the learned queue delay only
    queue_view: QueueView | Callable[[], QueueView | None] | None = field(default=None, compare=False)


class SpatTracker:
    """Turns V2I SPaT into planner forecasts: observed green onsets of the coming cycles, and
    for an actuated signal with a learned history its latest broadcast (``LiveTiming``).

    A live signal's broadcast is news (the planner re-solves at once) when its phase changes or
    its ``minEndTime`` / ``maxEndTime`` moves by more than ``LIVE_REPLAN_TOL_S`` from the one
    last planned on; every solve (the periodic ones too) plans on the latest broadcasts.

    With a ``queue_view`` it also keeps the queue delay the radar shows at the next signal
    (:func:`ecoacc.models.queue.seen_queue_delay_s`). A standing queue's delay is kept while it
    discharges (the lead moves off, and who is ahead of it is hidden again) until that signal's
    next red; otherwise what is seen now counts. A seen delay that appears, goes or moves by
    more than ``QUEUE_REPLAN_TOL_S`` is news. The windows open no earlier than
    ``Scenario.crossing_hold_s`` after an onset whatever the queue (approaching a red, the ACC holds the
    line that long), so with ``eco.see_queues = "shorter"`` (the default) a seen delay is kept
    only where it opens the green earlier than the learned ``eta`` quantile would, both held
    (never later); with ``"all"`` a long queue also delays it; ``"off"``: the learned delay alone.
    """

    def __init__(self, scenario: Scenario, histories: tuple | None = None,
                 queue_view: QueueView | None = None, *, reliability: float | None = None) -> None:
        self._nominal = [SignalTimeline(sg) for sg in scenario.signals]
        self._configs = scenario.signals
        self._known: list[dict[int, float]] = [{} for _ in scenario.signals]
        if histories is not None and len(histories) != len(scenario.signals):
            raise ValueError(f"{len(histories)} signal histories for {len(scenario.signals)} signals")
        self._histories = histories or (None,) * len(scenario.signals)
        self._live: list[LiveTiming | None] = [None] * len(scenario.signals)  # the latest broadcast
        self._planned: list[LiveTiming | None] = [None] * len(scenario.signals)  # the one last planned on
        self._view = queue_view if scenario.eco.see_queues != "off" else None
        self._queue_mode = scenario.eco.see_queues
        self._hold_s = scenario.crossing_hold_s
        eta = scenario.eco.reliability if reliability is None else reliability
        self._learned_s = [pmf_quantile(cfg.queue_delay_s, eta) for cfg in scenario.signals]  # the chance constraint's
        # the seen queue: (signal, delay [s], seen at [s], a standing queue) and the one planned on
        self._queue: tuple[int, float, float, bool] | None = None
        self._queue_planned: tuple[int, float, float, bool] | None = None
        self._queue_phase: Phase | None = None  # the next signal's phase at the last step

    def _update_live(self, msg) -> bool:
        """Keep ``msg`` as its signal's latest broadcast; True when it is news against the one
        planned on: another phase, a ``maxEndTime`` that appears, goes or moves, or a
        ``minEndTime`` that moves while a ``maxEndTime`` is known (in a green resting without a
        call ``minEndTime`` only follows the clock: the periodic re-plan takes it)."""
        hi = msg.max_time_to_change_s
        new = LiveTiming(msg.timestamp_s, msg.phase, msg.timestamp_s + msg.time_to_change_s,
                         None if hi is None or not math.isfinite(hi) else msg.timestamp_s + hi)
        i = msg.signal_index
        self._live[i] = new
        old = self._planned[i]
        if old is None or old.phase != new.phase or (old.max_end_s is None) != (new.max_end_s is None):
            return True
        if new.max_end_s is None:
            return False
        return abs(old.max_end_s - new.max_end_s) > LIVE_REPLAN_TOL_S or \
            abs(old.min_end_s - new.min_end_s) > LIVE_REPLAN_TOL_S

    def _update_queue(self, obs: Observation) -> bool:
        """Keep the queue delay ``obs`` shows at the next signal; True when it is news."""
        nxt = obs.next_signal()
        if nxt is None or nxt.synthetic:
            self._queue = None
        else:
            i, q = nxt.signal_index, seen_queue_delay_s(obs, self._view)
            kept = self._queue
            new_cycle = nxt.phase == Phase.RED and self._queue_phase not in (None, Phase.RED)
            self._queue_phase = nxt.phase
            if q is not None:  # the windows open no earlier than the ACC's hold, whatever the queue
                h = self._hold_s
                long_queue = self._queue_mode == "shorter" and max(q, h) >= max(self._learned_s[i], h)
                self._queue = None if long_queue else (i, q, obs.t_s, q > 0.0)  # "shorter": never later
            elif kept is None or kept[0] != i or not kept[3] or new_cycle:
                self._queue = None  # unknown now, and no standing queue of this cycle to keep
        old, new = self._queue_planned, self._queue
        if (old is None) != (new is None):
            return True
        return new is not None and (old[0] != new[0] or abs(old[1] - new[1]) > QUEUE_REPLAN_TOL_S)

    def update(self, obs: Observation, *, live_only: bool = False) -> bool:
        """Record what ``obs`` reveals; True when a forecast changed. ``live_only``: only the
        live signals' broadcasts (the initial plan's; the others' onsets come with the first step)."""
        changed = self._update_queue(obs) if self._view is not None else False
        for msg in obs.spat:
            if msg.synthetic or not math.isfinite(msg.time_to_change_s):
                continue  # a guard's "treat as red" reveals nothing about the program
            cfg = self._configs[msg.signal_index]
            if self._histories[msg.signal_index] is not None:
                changed |= self._update_live(msg)
                continue
            if live_only:
                continue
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
        """The forecasts to plan on now (a live signal's: its latest broadcast, from now on the one
        that news is measured against)."""
        self._planned = list(self._live)
        self._queue_planned = q = self._queue
        rows = zip(self._configs, self._known, self._live, self._histories, strict=True)
        out = [SignalForecast(cfg, tuple(sorted(known.items())), live if hist is not None else None, hist)
               for cfg, known, live, hist in rows]
        if q is not None:
            i, delay, t_seen, _ = q
            out[i] = dataclasses.replace(out[i], seen_queue_s=delay, seen_at_s=t_seen)
        return out


class EcoTask:
    """The eco-driving task: owns the planner(s), decides when to re-solve, publishes policies."""

    def __init__(self, scenario: Scenario, settings: EcoTaskSettings) -> None:
        self.scenario = scenario
        self.options = settings
        histories, view = settings.signal_histories, settings.queue_view
        view = (view() if callable(view) else view) if scenario.eco.see_queues != "off" else None
        self.tracker = SpatTracker(scenario, histories() if callable(histories) else histories, view,
                                   reliability=settings.reliability)
        make = lambda: EcoPlanner(scenario, lam=settings.lam, reliability=settings.reliability)  # noqa: E731
        self._planners = [make()] + ([make()] if settings.realtime else [])
        self._active = 0
        self.result: PlanResult | None = None
        self.solve_times_s: list[float] = []
        self.reused: list[int] = []
        self.computed: list[int] = []
        self.relaxed_terminal_plans = 0  # published plans of the relaxed terminal (PlanResult.terminal)
        self.version = 0
        self._pending: tuple[float, PlannerState, list[SignalForecast]] | None = None
        self._last_request_s = -math.inf
        self._worker: threading.Thread | None = None
        self._worker_result: PlanResult | None = None

    # -- deterministic mode -------------------------------------------------------------------
    def initial(self, state: PlannerState, obs: Observation | None = None) -> PlanResult:
        """The first plan, from ``state``; the live signals of ``obs`` (actuated, with a learned
        history) are planned on what they broadcast at the start."""
        if obs is not None:
            self.tracker.update(obs, live_only=True)
        res = self._planners[self._active].solve(state, self.tracker.forecasts())
        if self.options.realtime:
            self._planners[1].solve(state, self.tracker.forecasts())  # warm the second buffer
        self._publish(res)
        self._last_request_s = state.t_s
        return res

    def _publish(self, res: PlanResult) -> None:
        self.result = res
        self.version += 1
        self.solve_times_s.append(res.solve_time_s)
        self.reused.append(res.reused_stages)
        self.computed.append(res.computed_stages)
        self.relaxed_terminal_plans += int(res.feasible and res.terminal == "relaxed")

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
