"""The receding-horizon warm start changes where OSQP starts, not the answer.

Oracle: the same QP solved from zero by a fresh MPC. Along a closed-loop maneuver (a lead that
brakes, then a red stop) every QP the controller's MPC solved from its shifted previous solution
is solved again by a new ``AccMpc`` from zero, with the same linearisation speeds (and the drag
slope refreshed every solve, so both hold the same matrix). At eps 1e-7 with polishing both land
on the optimum: the applied torque agrees within ``TORQUE_TOL_NM`` (1 N*m of 4,500, 2e-4 of an
m/s^2) and the predicted speeds within ``SPEED_TOL_MPS``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from acc_loop import Lead, Maneuver, fixed_signal, run, scenario_with_signal

from ecoacc.control.controller import AccController
from ecoacc.control.mpc import AccMpc

TORQUE_TOL_NM = 1.0  # [N*m]
SPEED_TOL_MPS = 1e-3  # [m/s]
MANEUVERS = [
    Maneuver("lead brakes", 14.0, 15.0, lead=Lead(25.0, 15.0, lambda t: -3.0 if 4.0 < t < 8.0 else 0.0)),
    Maneuver("red stop", 14.0, 15.0, signal=fixed_signal(120.0, green_until_s=-2.0, red_s=60.0)),
]


@pytest.mark.parametrize("maneuver", MANEUVERS, ids=lambda m: m.title)
def test_every_warm_started_solve_equals_a_solve_from_zero(maneuver):
    sc = scenario_with_signal(maneuver.signal, drag_slope_refresh_mps=0.0)
    mpc = AccMpc(sc, eps=1e-7, polish=True, enforce_deadline=False)
    solved = []
    original = mpc.solve

    def recording(inp):
        vbar = inp.v_lin_mps if inp.v_lin_mps is not None else mpc.linearisation_speeds(float(inp.x0[2]))
        res = original(inp)
        solved.append((dataclasses.replace(inp, v_lin_mps=np.array(vbar, dtype=float)), res))
        return res

    mpc.solve = recording
    run(maneuver, controller=AccController(sc, mpc=mpc))
    checked = 0
    for inp, res in solved[1:]:  # the first solve started from zero anyway
        if not res.success:
            continue
        fresh = AccMpc(sc, eps=1e-7, polish=True, enforce_deadline=False).solve(inp)
        assert fresh.success
        assert abs(fresh.torque_nm[0] - res.torque_nm[0]) <= TORQUE_TOL_NM
        np.testing.assert_allclose(fresh.v_mps, res.v_mps, atol=SPEED_TOL_MPS)
        checked += 1
    assert checked >= 60  # 70 steps of 0.2 s, a handful may be fallbacks


@pytest.mark.parametrize("maneuver", MANEUVERS, ids=lambda m: m.title)
def test_a_reset_controller_replays_an_episode_as_a_fresh_one(maneuver):
    """``reset()`` starts a new episode: after one whole maneuver and a reset, the same maneuver
    again gives the fresh controller's torques to the bit (same QPs from the same solver state:
    no linearisation, drag slope or OSQP step size carried over from the first episode)."""
    sc = scenario_with_signal(maneuver.signal)
    used = AccController(sc, realtime=False)
    run(maneuver, controller=used)
    used.reset()
    again = run(maneuver, controller=used)
    fresh = run(maneuver, controller=AccController(sc, realtime=False))
    assert again.sources == fresh.sources
    np.testing.assert_array_equal(again.torque_nm, fresh.torque_nm)
