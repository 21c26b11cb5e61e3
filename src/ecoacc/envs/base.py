"""The environment contract shared by the built-in corridor and SUMO.

Every environment advances in fixed steps of ``dt_s`` seconds (0.2 s, the ACC period) with a
wheel-torque command for the ego and returns an :class:`Observation` (what the sensors see)
together with :class:`StepInfo` (ground truth for the metrics: never given to controllers).

An environment may also say where the other vehicles on the ego's lane are
(``surrounding_vehicles()``, :class:`ReportsSurrounding`), for the trip figures; read it with
:func:`surrounding_vehicles`, which gives ``None`` for an environment that does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.models.observation import Observation
from ecoacc.models.signals import Phase


def crossing_offset_s(d_m: float, v0_mps: float, v1_mps: float, dt_s: float) -> tuple[float, float]:
    """When and how fast a bumper covers ``d_m`` within a step of constant acceleration.

    The speed goes from ``v0_mps`` to ``v1_mps`` over ``dt_s``; returns ``(tau, v)`` with
    ``0 <= tau <= dt_s`` the time into the step and ``v`` the speed then.
    """
    acc = (v1_mps - v0_mps) / dt_s
    if abs(acc) > 1e-9 and v0_mps * v0_mps + 2.0 * acc * d_m >= 0.0:
        tau = (-v0_mps + math.sqrt(v0_mps * v0_mps + 2.0 * acc * d_m)) / acc
    else:
        tau = d_m / max(v0_mps, 1e-9)
    tau = min(max(tau, 0.0), dt_s)
    return tau, max(v0_mps + acc * tau, 0.0)


@dataclass(frozen=True, kw_only=True)
class SignalCrossing:
    """The ego's front bumper crossed a stop line during the step."""

    signal_index: int
    t_s: float  # interpolated crossing time [s]
    phase: Phase  # true phase at the crossing time
    v_mps: float  # speed at the crossing [m/s]


@dataclass(frozen=True, kw_only=True)
class StepInfo:
    """Ground truth after a step (for metrics and tests)."""

    t_s: float
    s_m: float
    v_mps: float
    applied_torque_nm: float  # torque actually delivered after actuator lag and limits [N*m]
    true_gap_m: float | None  # true bumper-to-bumper gap to the vehicle ahead (None: none)
    lead_v_mps: float | None  # true speed of the vehicle ahead
    crossings: tuple[SignalCrossing, ...] = ()
    collision: bool = False  # true gap <= 0 at the end of the step
    # the true state at the start of the step (NaN: the environment does not report it; the
    # recorder then takes the previous step's state, or the reset observation's)
    t_start_s: float = math.nan
    s_start_m: float = math.nan
    v_start_mps: float = math.nan


@runtime_checkable
class Environment(Protocol):
    """A corridor the ego drives through. ``reset`` before the first ``step``."""

    scenario: Scenario
    dt_s: float

    def reset(self, seed: int) -> Observation:
        """Start a new episode, fully determined by the scenario, the options and ``seed``."""
        ...

    def step(self, torque_nm: float) -> tuple[Observation, StepInfo]:
        """Apply ``torque_nm`` at the ego's wheels for ``dt_s`` seconds."""
        ...

    def red_windows(self, signal_index: int, t0_s: float, t1_s: float):
        """True red intervals of a signal within [t0_s, t1_s] (n, 2) array, for plots/metrics."""
        ...

    def diagnostics(self) -> dict:
        """The simulator's own counts of the current episode (``{}`` when it has none)."""
        ...

    def collision_reports(self) -> list[dict]:
        """Collisions involving the ego that the simulator itself reported in the current episode
        (beyond the true gap of ``StepInfo``; ``[]`` when it reports none)."""
        ...

    def close(self) -> None:
        """Release every resource (idempotent)."""
        ...


@dataclass(frozen=True)
class SurroundingVehicles:
    """The other vehicles on the ego's lane (sequence) at one time, ground truth (for figures only).

    ``vehicle_id`` names each vehicle for the episode (an int of the built-in traffic, SUMO's id
    string); ``s_m`` is its front bumper on the ego's route coordinate [m], ``v_mps`` its speed.
    """

    vehicle_id: tuple[Any, ...]
    s_m: np.ndarray
    v_mps: np.ndarray


@runtime_checkable
class ReportsSurrounding(Protocol):
    """An environment that can say where the other vehicles on the ego's lane are."""

    def surrounding_vehicles(self) -> SurroundingVehicles | None:
        """The other vehicles on the ego's lane now (``None``: no episode running)."""
        ...


def surrounding_vehicles(env: object) -> SurroundingVehicles | None:
    """``env.surrounding_vehicles()`` where the environment has it, else ``None`` (the default of
    the :class:`Environment` contract). Reads only: it never changes the episode."""
    fn = getattr(env, "surrounding_vehicles", None)
    return fn() if callable(fn) else None
