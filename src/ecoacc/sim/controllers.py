"""The reference controllers of the closed loop: what hands the ACC its speed reference.

One object per controller name (:data:`~ecoacc.choices.CONTROLLERS`), chosen once by
:func:`make_controller`; the loop (:func:`ecoacc.sim.loop.run_episode`) only calls the
:class:`ReferenceController` protocol.

- ``eco-acc`` (:class:`OnlineEcoController`, the paper's ECO-ACC): the eco-driving task
  (:class:`~ecoacc.sim.eco_task.EcoTask`) re-solves the DP online; the reference is the latest
  policy, forward-simulated over the MPC horizon. While its current plan is infeasible (no
  crossing schedule meets every chance constraint and the deadline, as when actuated signals run
  far from the programmed timing) it drives the cruise reference of ``acc-only`` and counts the
  steps (``planner_infeasible_steps``): an infeasible, penalised policy can crawl at the minimum
  speed for minutes. A plan that misses only by the DP's time cell
  (:attr:`~ecoacc.planning.dp.PlanResult.near_miss`) is followed, and its steps counted
  (``planner_near_miss_steps``).
- ``acc-only`` (:class:`AccOnlyController`, the paper's baseline): a constant reference equal to
  the speed limit at the ego's position.
- ``eco-offline`` (:class:`OfflineEcoController`): plan once at the start; the reference is the
  planned speed *as a function of time*, open loop, never re-planned, so delays are not absorbed.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from ecoacc.choices import CONTROLLERS
from ecoacc.config.scenario import Scenario
from ecoacc.errors import ConfigError
from ecoacc.models.observation import Observation
from ecoacc.planning.dp import PlannerState, PlanResult
from ecoacc.sim.eco_task import EcoTask, EcoTaskSettings, offline_reference
from ecoacc.sim.summary import PlannerStats


@runtime_checkable
class ReferenceController(Protocol):
    """Makes the ACC's speed reference, every ``acc.dt_s``, from valid observations only."""

    name: str

    @property
    def started(self) -> bool:
        """Ready to give references (a planner has its initial plan)."""
        ...

    def start(self, obs: Observation) -> None:
        """Begin from the first valid observation (a planner solves its initial plan)."""
        ...

    def reference(self, obs: Observation, dt_s: float, n: int) -> np.ndarray:
        """``n + 1`` reference speeds [m/s] at ``obs.t_s + k dt_s``, k = 0..n."""
        ...

    @property
    def reference_planned(self) -> bool:
        """The last reference is a feasible plan's, whose crossings respect the ACC's hold of red
        lines (``AccController.step(..., planned=True)``), not the cruise reference."""
        ...

    @property
    def planner_version(self) -> int:
        """Count of the plans published so far (0 without a planner)."""
        ...

    @property
    def initial_plan(self) -> PlanResult | None:
        ...

    def planner_stats(self) -> PlannerStats:
        ...

    def close(self) -> None:
        """Stop any worker (idempotent)."""
        ...


def cruise_reference(scenario: Scenario, obs: Observation, n: int) -> np.ndarray:
    """The speed limit at the ego's position, ``n + 1`` times (ACC-only's reference)."""
    length = scenario.road.length_m
    return np.full(n + 1, scenario.road.speed_limit_at(min(max(obs.s_m, 0.0), length)))


class AccOnlyController:
    """``acc-only``: the cruise reference (module docstring)."""

    name = "acc-only"
    started = True
    planner_version = 0
    initial_plan = None

    def __init__(self, scenario: Scenario, settings: EcoTaskSettings) -> None:
        self.scenario = scenario

    def start(self, obs: Observation) -> None:
        return None

    def reference(self, obs: Observation, dt_s: float, n: int) -> np.ndarray:
        return cruise_reference(self.scenario, obs, n)

    reference_planned = False

    def planner_stats(self) -> PlannerStats:
        return PlannerStats()

    def close(self) -> None:
        return None


class _EcoController:
    """What the two planner-based controllers share: the eco task and its initial plan."""

    name = ""

    def __init__(self, scenario: Scenario, settings: EcoTaskSettings) -> None:
        self.scenario = scenario
        self.eco = EcoTask(scenario, settings)
        self.initial_plan: PlanResult | None = None
        self.cruise_steps = 0
        self.near_miss_steps = 0  # steps on a plan infeasible only within the DP's time cell (PlanResult.near_miss)
        self.reference_planned = False  # the last reference is the plan's (not the cruise reference)

    @property
    def started(self) -> bool:
        return self.initial_plan is not None

    def start(self, obs: Observation) -> None:
        self.initial_plan = self.eco.initial(PlannerState(obs.s_m, obs.v_mps, obs.t_s), obs)

    @property
    def planner_version(self) -> int:
        return self.eco.version

    def planner_stats(self) -> PlannerStats:
        eco = self.eco
        return PlannerStats(
            solve_times_s=tuple(eco.solve_times_s), infeasible_steps=self.cruise_steps,
            near_miss_steps=self.near_miss_steps,
            relaxed_terminal_plans=eco.relaxed_terminal_plans,
            reused_stages=tuple(eco.reused), computed_stages=tuple(eco.computed),
            initial_plan_feasible=self.initial_plan.feasible if self.initial_plan is not None else None,
        )

    def close(self) -> None:
        self.eco.close()


class OnlineEcoController(_EcoController):
    """``eco-acc``: the policy re-solved online, the cruise reference while it is infeasible."""

    name = "eco-acc"

    def reference(self, obs: Observation, dt_s: float, n: int) -> np.ndarray:
        self.eco.on_step(obs)
        res = self.eco.result
        self.reference_planned = bool(res.followable)
        if self.reference_planned:
            self.near_miss_steps += int(res.near_miss)
            return self.eco.reference(obs, dt_s, n)
        self.cruise_steps += 1  # an infeasible plan is not followed
        return cruise_reference(self.scenario, obs, n)


class OfflineEcoController(_EcoController):
    """``eco-offline``: the initial plan's speed as a function of time, never re-planned."""

    name = "eco-offline"

    def reference(self, obs: Observation, dt_s: float, n: int) -> np.ndarray:
        self.reference_planned = bool(self.initial_plan.feasible)
        return offline_reference(self.initial_plan, obs.t_s, obs.v_mps, dt_s, n)


CONTROLLER_TYPES: dict[str, type] = {
    "eco-acc": OnlineEcoController,
    "acc-only": AccOnlyController,
    "eco-offline": OfflineEcoController,
}


def make_controller(name: str, scenario: Scenario, settings: EcoTaskSettings) -> ReferenceController:
    """The reference controller called ``name`` (one of :data:`~ecoacc.choices.CONTROLLERS`)."""
    if name not in CONTROLLER_TYPES:
        raise ConfigError("controller", name, "one of " + ", ".join(CONTROLLERS))
    return CONTROLLER_TYPES[name](scenario, settings)
