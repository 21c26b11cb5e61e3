"""A plan's reference that crosses a red line after the ACC's hold is not slowed by the stop
line's comfort envelope (``AccController.step(..., planned=True)``); a cruise reference, or a plan
that would reach the line while the ACC still holds it, is (``ecoacc.control.controller``, step 3).

The maneuver: 15 m/s, a signal 120 m ahead that is red until 5.5 s. At a constant 15 m/s the
reference reaches the line (less the 1 m stop margin) at 8.0 s, after the hold (onset + 2 s =
7.5 s). The envelope would have the car able to stop at 2 m/s^2 at the onset, so at most
``sqrt(2 b (d - 1))`` there: 12.1 m/s if it had kept 15 m/s (37.5 m before the line)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from acc_loop import Maneuver, run, scenario_with_signal

from ecoacc.config.scenario import SignalConfig
from ecoacc.models.signals import Phase, SignalTimeline

ONSET_S = 5.5
SIG = SignalConfig(position_m=120.0, cycle_s=90.0, red_s=30.0, yellow_s=4.0, offset_s=ONSET_S)  # red until 5.5 s
MANEUVER = Maneuver("a red ending before the planned crossing", 12.0, 15.0, signal=SIG)


def _crossing_s(tr) -> float:
    i = int(np.flatnonzero(tr.s_m >= SIG.position_m)[0])
    return float(tr.t_s[i])


def test_a_plan_that_crosses_after_the_hold_keeps_its_speed_and_a_cruise_reference_brakes():
    sc = scenario_with_signal(SIG)
    assert SignalTimeline(SIG).phase_at(0.0) == Phase.RED and SignalTimeline(SIG).time_to_change_s(0.0) == ONSET_S
    plan, cruise = run(MANEUVER, planned=True), run(MANEUVER)
    # the plan: no braking, the line crossed on green, after the ACC's hold
    assert plan.v_mps.min() >= 15.0 - 0.1, plan.v_mps.min()
    assert _crossing_s(plan) >= ONSET_S + sc.acc.green_margin_s
    phase_at_cross = SignalTimeline(SIG).phase_at(_crossing_s(plan) - 0.2)
    assert phase_at_cross == Phase.GREEN
    # the cruise reference: capped by the envelope, the car brakes (measured: to 13.8 m/s at
    # -620 N*m) and speeds up again, to cross at the same step at the same speed: wasted work
    assert cruise.v_mps.min() < 15.0 - 1.0 and cruise.torque_nm.min() < -300.0 < 0.0 < plan.torque_nm.min()
    assert _crossing_s(cruise) == _crossing_s(plan)

    def work_j(tr):
        return float(np.sum(np.maximum(tr.torque_nm * tr.v_mps / sc.vehicle.wheel_radius_m, 0.0)) * 0.2)

    assert work_j(plan) < work_j(cruise) * 0.9


def test_the_mpc_is_given_the_plan_unshaped_and_the_cruise_reference_under_the_envelope():
    """What the MPC tracks at the first step, 120 m from the line: the plan's 15 m/s over the
    whole horizon; the cruise reference capped by ``sqrt(2 b (d - 1 - s))`` along its own
    roll-out until the onset (``s``: its travel to the step before)."""
    from ecoacc.control.controller import AccController

    sc = scenario_with_signal(SIG)
    seen = {}
    for planned in (True, False):
        ctrl = AccController(sc, realtime=False)
        solve = ctrl.mpc.solve

        def spy(inp, *a, _solve=solve, _planned=planned, **kw):
            seen[_planned] = np.array(inp.v_ref_mps)
            return _solve(inp, *a, **kw)

        ctrl.mpc.solve = spy
        run(Maneuver("first step", 0.2, 15.0, signal=SIG), controller=ctrl, planned=planned)
    np.testing.assert_array_equal(seen[True], np.full(sc.acc.horizon_steps + 1, 15.0))
    ref, dt, b = seen[False], sc.acc.dt_s, sc.acc.comfort_decel_mps2
    travel = np.concatenate(([0.0], np.cumsum(0.5 * dt * (ref[1:] + ref[:-1]))))  # to step k
    held = [k for k in range(1, len(ref)) if (k - 1) * dt < ONSET_S]
    cap = np.array([math.sqrt(2.0 * b * (SIG.position_m - sc.acc.stop_margin_m - travel[k - 1])) for k in held])
    assert ref.max() <= 15.0 and np.all(ref[held] <= cap + 1e-9)
    assert np.isclose(ref[held], cap, rtol=0, atol=1e-9).sum() >= 5  # the envelope binds


@pytest.mark.parametrize("onset_s", [6.5, 7.0])
def test_a_plan_that_would_reach_the_line_during_the_hold_is_capped_as_a_cruise_reference(onset_s):
    """Onset + hold (8.5 s, 9.0 s) after the reference's arrival (8.0 s): the envelope applies,
    and the planned trip is the cruise trip, step for step."""
    sig = SignalConfig(position_m=120.0, cycle_s=90.0, red_s=30.0, yellow_s=4.0, offset_s=onset_s)
    m = Maneuver("a plan too early for the hold", 12.0, 15.0, signal=sig)
    plan, cruise = run(m, planned=True), run(m)
    np.testing.assert_array_equal(plan.torque_nm, cruise.torque_nm)
    assert plan.v_mps.min() < 15.0 - 1.0


def test_only_an_exact_broadcast_gives_way():
    """The plan's 15 m/s reaches the line 8.0 s in, after the hold of a red ending at 5.5 s. An
    exact broadcast of that red (min = max end) gives way; the same red with a later latest end
    (an actuated signal), with no latest end, made stale by a fault (its time to change moved,
    its ``maxEndTime`` not), or made up by an observation guard keeps the envelope; and an exact
    red does not give way to a plan that would reach the line during the hold."""
    from dataclasses import replace

    from ecoacc.control.controller import AccController
    from ecoacc.models.observation import Observation, SpatMessage

    sc = scenario_with_signal(SIG)
    ctrl = AccController(sc, realtime=False)
    msg = SpatMessage(signal_index=0, position_m=SIG.position_m, phase=Phase.RED, time_to_change_s=ONSET_S,
                      timestamp_s=0.0, min_time_to_change_s=ONSET_S, max_time_to_change_s=ONSET_S)
    obs = Observation(t_s=0.0, s_m=0.0, v_mps=15.0, a_mps2=0.0, radar=None, spat=(msg,), done=False)
    stop = ctrl.signal_logic.plan(obs)
    assert stop.decision == "stop" and stop.red_end_s == pytest.approx(ONSET_S)
    ref = np.full(sc.acc.horizon_steps + 1, 15.0)
    assert ctrl.planned_crossing_after_hold(ref, stop, msg)
    assert not ctrl.planned_crossing_after_hold(ref, stop, replace(msg, max_time_to_change_s=7.0))
    assert not ctrl.planned_crossing_after_hold(ref, stop, replace(msg, max_time_to_change_s=None))
    assert not ctrl.planned_crossing_after_hold(ref, stop, replace(msg, time_to_change_s=5.0))
    assert not ctrl.planned_crossing_after_hold(ref, stop, replace(msg, synthetic=True))
    assert not ctrl.planned_crossing_after_hold(ref, stop, None)
    assert not ctrl.planned_crossing_after_hold(np.full_like(ref, 17.0), stop, msg)  # 7.0 s: during the hold
