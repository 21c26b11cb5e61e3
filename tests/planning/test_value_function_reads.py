"""The DP reads its value function only where its backward pass wrote it.

``new_value_function`` leaves the storage uninitialised, which is only sound if no lookup or
interpolation ever reads a cell outside the rows' fill ranges. Oracle: the same planner with
the storage filled by an *attractive* sentinel (-1e30: a read of an unwritten cell would make
its move the cheapest and change the plan) gives exactly the plans of one filled with the
never-chosen ``BIG``, on arcadia and on random corridors (grades, speed zones), in both
trade-offs, for the first solve and for re-solves from mid-route states that arrive late.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.planning import dp, kernel
from ecoacc.planning.dp import EcoPlanner, PlannerState
from ecoacc.reliability.draws import random_corridor

BASE = load_scenario("arcadia")
_rng = np.random.default_rng(11)
SCENARIOS = [BASE, *(random_corridor(BASE, _rng)[0] for _ in range(3))]


def _plans(sc, trade_off):
    p = EcoPlanner(sc, trade_off=trade_off)
    first = p.solve()
    out = [first]
    traj = first.trajectory
    for frac in (0.3, 0.6):
        k = int(np.searchsorted(traj.s_m, frac * sc.road.length_m))
        out.append(p.solve(PlannerState(s_m=float(traj.s_m[k]), v_mps=float(traj.v_mps[k]),
                                        t_s=float(traj.t_s[k]) + 2.0)))
    return [(r.feasible, r.cost, r.travel_time_s, r.wheel_energy_kwh, r.trajectory.v_mps.tolist()) for r in out]


@pytest.mark.parametrize("trade_off", ["time-budget", "lambda"])
@pytest.mark.parametrize("index", range(len(SCENARIOS)))
def test_no_unwritten_value_cell_is_ever_read(monkeypatch, index, trade_off):
    sc = SCENARIOS[index]
    monkeypatch.setattr(dp, "new_value_function", lambda shape: np.full(shape, kernel.BIG, dtype=np.float32))
    safe = _plans(sc, trade_off)
    monkeypatch.setattr(dp, "new_value_function", lambda shape: np.full(shape, -1e30, dtype=np.float32))
    assert _plans(sc, trade_off) == safe
    assert safe[0][0]  # the first plan is feasible: the comparison is between real plans
