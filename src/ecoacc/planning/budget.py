"""Size of the planner before it is built: refuse a grid that cannot fit, with one line.

The DP's memory is dominated by two arrays (:mod:`ecoacc.planning.grid`,
:mod:`ecoacc.planning.dp`): the per-stage transition tables while they are built
(``n_stages x n_v x n_v`` of a bool and three float64: 25 bytes per cell, plus the packed
tables ``n_stages x n_v x width``, 24 bytes per cell, ``width <= n_v``, and the moves over
several stages, ``n_stages x n_v x 2 (move_stages_max - 1)`` of a bool and two float64) and the value function
(``(n_stages + 1) x n_v x n_t`` float32, ``n_t`` the time cells up to the deadline). The
estimate uses ``width = n_v`` and the whole time axis, so it bounds what is allocated
(arcadia: 0.25 GiB estimated, 0.2 GiB peak measured).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ecoacc.config.scenario import EcoConfig, Scenario
from ecoacc.errors import ConfigError
from ecoacc.planning.grid import speed_grid_count

BYTES_PER_GIB = 2**30
BUILD_BYTES_PER_CELL = 25 + 24  # [B] bool + 3 float64 per move while building, 3 float64 packed
VALUE_BYTES_PER_CELL = 4  # [B] float32
MULTI_BYTES_PER_MOVE = 1 + 8 + 8  # [B] admissible, cost, time of a move over several stages


@dataclass(frozen=True)
class PlannerSize:
    """Cells and bytes of the planner's grid and value function (upper bounds)."""

    n_stages: int
    n_speeds: int
    n_times: int
    bytes: int

    @property
    def gib(self) -> float:
        return self.bytes / BYTES_PER_GIB


def planner_size(scenario: Scenario, dt_s: float | None = None) -> PlannerSize:
    """The planner's size for ``scenario`` (``dt_s`` overrides ``eco.dt_s``), without building it."""
    eco, road = scenario.eco, scenario.road
    n = int(math.ceil(road.length_m / eco.ds_m)) + len(scenario.signals)
    n_v = speed_grid_count(scenario)
    dt = eco.dt_s if dt_s is None else dt_s
    # the deadline plus the slowest stage (2 ds / v_min) of slack
    n_t = int(math.ceil((eco.max_travel_time_s + 2.0 * eco.ds_m / eco.min_speed_mps) / dt)) + 8
    size = (n * n_v * n_v * BUILD_BYTES_PER_CELL + (n + 1) * n_v * n_t * VALUE_BYTES_PER_CELL
            + n * n_v * 2 * (eco.move_stages_max - 1) * MULTI_BYTES_PER_MOVE)
    return PlannerSize(n, n_v, n_t, int(size))


def check_planner_size(scenario: Scenario, dt_s: float | None = None) -> PlannerSize:
    """Raise a one-line :class:`ConfigError` if the planner would exceed ``eco.memory_limit_gib``.

    The error names the grid field furthest below its default (``eco.ds_m``, ``eco.dv_mps`` or
    ``eco.dt_s``), else ``road.length_m`` or ``eco.max_travel_time_s``, with the estimate and
    the limit.
    """
    size = planner_size(scenario, dt_s)
    limit = scenario.eco.memory_limit_gib
    if size.gib <= limit:
        return size
    eco, defaults = scenario.eco, EcoConfig()
    dt = eco.dt_s if dt_s is None else dt_s
    ratios = {"eco.ds_m": eco.ds_m / defaults.ds_m, "eco.dv_mps": eco.dv_mps / defaults.dv_mps,
              "eco.dt_s": dt / defaults.dt_s}
    name = min(ratios, key=ratios.get)
    if ratios[name] >= 1.0:
        name = ("road.length_m" if scenario.road.length_m / eco.ds_m >= eco.max_travel_time_s / dt
                else "eco.max_travel_time_s")
    value = {"eco.ds_m": eco.ds_m, "eco.dv_mps": eco.dv_mps, "eco.dt_s": dt,
             "road.length_m": scenario.road.length_m, "eco.max_travel_time_s": eco.max_travel_time_s}[name]
    raise ConfigError(
        name, value,
        f"a planner grid within eco.memory_limit_gib = {limit:g} GiB (this one needs about {size.gib:.3g} GiB: "
        f"{size.n_stages} stages x {size.n_speeds} speeds x {size.n_times} time cells); coarsen the grid, "
        "shorten the road or the deadline, or raise eco.memory_limit_gib",
    )
