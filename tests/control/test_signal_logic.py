"""The SPaT stop/go logic (module docstring of ``ecoacc.control.signal_logic``), case by case.

Every expected decision is worked out by hand from the rule and arcadia's numbers: stop margin
1 m, clear margin 1 m, yellow deceleration 3.5 m/s^2, dt 0.2 s, a 40-step horizon, the go margin
half of ``eco.yellow_margin_s`` (0.5 s) and a brake reserve of 0.9 x the brake limit
(6.24 m/s^2). With ``d`` the distance and ``v`` the speed: *go with margin* is
``d + 1 <= v (t_red - 0.5)``, *clear* is ``d + 1 <= v t_red``, a *comfortable stop* needs
``v^2 / (2 (d - 1)) <= 3.5`` and *the brakes make it* if ``v^2 / (2 (d - 0.1 v)) <= 6.24``.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.control.mpc import TL_GO, TL_HARD, TL_NONE, TL_SOFT
from ecoacc.control.signal_logic import DECISION_GO, DECISION_NONE, DECISION_STOP, SignalLogic, StopLinePlan
from ecoacc.models.observation import Observation, SpatMessage
from ecoacc.models.signals import Phase

G, Y, R = Phase.GREEN, Phase.YELLOW, Phase.RED


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("arcadia")


@pytest.fixture
def logic(scenario):
    return SignalLogic(scenario)


def test_the_numbers_the_cases_are_worked_out_with(scenario, logic):
    acc = scenario.acc
    assert (acc.stop_margin_m, acc.clear_margin_m, acc.yellow_decel_mps2, acc.dt_s, acc.horizon_steps) == (
        1.0, 1.0, 3.5, 0.2, 40)
    assert logic.go_margin_s == 0.5 and logic.brake_mps2 == pytest.approx(6.242, abs=1e-3)
    assert SignalLogic(scenario.with_eco(yellow_margin_s=2.0)).go_margin_s == 1.0


@pytest.mark.parametrize(("prev", "phase", "d", "v", "t_red", "expected", "why"), [
    ("none", R, 30.0, 10.0, 0.0, "stop", "red now"),
    ("none", R, 10.0, 15.0, 0.0, "stop", "red now, even too close to stop (225 / 17 = 13 > 6.24)"),
    ("none", Y, 24.0, 10.0, 3.0, "go", "25 <= 10 x 2.5, exactly: clears with the margin"),
    ("none", Y, 33.0, 15.0, 2.4, "go", "34 > 28.5; 225 / 64 = 3.52 > 3.5 (not comfortable); 34 <= 36 clears"),
    ("none", Y, 29.0, 14.0, 2.2, "stop", "30 > 23.8; 196 / 56 = 3.5 exactly: a comfortable stop"),
    ("stop", Y, 19.4, 15.0, 1.5, "go", "225 / (2 x 17.9) = 6.28 > 6.24: cannot stop; 20.4 <= 22.5 clears"),
    ("stop", Y, 19.6, 15.0, 1.5, "stop", "225 / (2 x 18.1) = 6.22 <= 6.24: the brakes still make it"),
    ("none", Y, 24.0, 10.0, 2.8, "stop", "25 > 23: no margin; 100 / 46 = 2.2: a comfortable stop"),
    ("none", Y, 20.0, 15.0, 2.0, "go", "21 <= 15 x 1.5: clears with the margin"),
    ("none", Y, 40.0, 15.0, 2.5, "stop", "41 > 30; 225 / 78 = 2.9 <= 3.5: a comfortable stop"),
    ("none", Y, 30.0, 15.0, 2.5, "go", "31 > 30 (no margin); 225 / 58 = 3.9 > 3.5; 31 <= 37.5: clears"),
    ("none", Y, 31.0, 15.0, 1.5, "stop", "32 > 22.5 (cannot clear); 225 / 59 = 3.8 <= 6.24: brakes make it"),
    ("none", Y, 18.0, 15.0, 1.0, "go", "the dilemma: 19 > 15 and 225 / 33 = 6.8 > 6.24"),
    ("none", G, 50.0, 15.0, 4.0, "go", "51 <= 52.5: clears with the margin"),
    ("none", G, 60.0, 15.0, 4.0, "stop", "61 > 52.5; 225 / 117 = 1.9: brakes make it"),
    ("none", G, 14.0, 15.0, 0.8, "go", "15 > 4.5 but 225 / 25 = 9 > 6.24: committed"),
    ("go", G, 60.0, 15.0, 4.0, "stop", "a go that no longer clears (61 > 60) and can still stop"),
    ("go", G, 59.0, 15.0, 4.0, "go", "a go that still clears (60 <= 60)"),
    ("go", Y, 14.0, 15.0, 0.5, "go", "cannot clear (15 > 7.5) but cannot stop either (9 > 6.24)"),
    ("stop", G, 50.0, 15.0, 4.0, "go", "still green and now clears with the margin"),
    ("stop", Y, 50.0, 15.0, 4.0, "stop", "yellow: a stop stays a stop while the brakes make it"),
    ("stop", Y, 18.0, 15.0, 1.5, "go", "the brakes no longer make it (6.8 > 6.24) and 19 <= 22.5 clears"),
    ("stop", Y, 18.0, 15.0, 1.0, "stop", "neither stops nor clears (19 > 15): stays a stop"),
])
def test_decisions(logic, prev, phase, d, v, t_red, expected, why):
    assert logic._decide(prev, phase, d, v, t_red) == expected, why


def _msg(phase, ttc_s, *, index=1, position_m=351.0, timestamp_s=100.0):
    return SpatMessage(signal_index=index, position_m=position_m, phase=phase, time_to_change_s=ttc_s,
                       timestamp_s=timestamp_s)


def test_the_red_interval_from_the_message(scenario, logic):
    """Arcadia's signal 1: yellow 4 s, red 40 s. The message's age is taken off its countdown."""
    assert logic.red_interval_s(_msg(G, 10.0), 100.4) == pytest.approx((9.6 + 4.0, 9.6 + 4.0 + 40.0))
    assert logic.red_interval_s(_msg(Y, 2.0), 100.0) == pytest.approx((2.0, 42.0))
    assert logic.red_interval_s(_msg(R, 5.0), 101.0) == pytest.approx((0.0, 4.0))
    assert logic.red_interval_s(_msg(R, 0.5), 103.0) == pytest.approx((0.0, 0.0))  # ran out: not negative
    assert logic.red_interval_s(_msg(G, 1.0, index=99), 100.0) == (5.0, 5.0 + 1e9)  # unknown: a long red
    n = len(scenario.signals)
    assert logic.red_interval_s(_msg(G, 1.0, index=n), 100.0) == (5.0, 5.0 + 1e9)
    assert logic.red_interval_s(_msg(Y, 1.0, index=0), 100.0) == pytest.approx((1.0, 1.0 + 38.0))  # signal 0


def test_an_adaptive_signal_counts_its_longest_extension(scenario):
    import dataclasses

    from ecoacc.config.scenario import Pmf

    sig = dataclasses.replace(scenario.signals[1], adaptive=True,
                              red_extension_s=Pmf(values=(0.0, 6.0), probs=(0.5, 0.5)))
    sc = scenario.replace(signals=(scenario.signals[0], sig, *scenario.signals[2:]))
    assert SignalLogic(sc).red_interval_s(_msg(Y, 2.0), 100.0) == pytest.approx((2.0, 48.0))
    fixed = dataclasses.replace(sig, adaptive=False)  # an extension PMF on a fixed signal does not count
    sc = scenario.replace(signals=(scenario.signals[0], fixed, *scenario.signals[2:]))
    assert SignalLogic(sc).red_interval_s(_msg(Y, 2.0), 100.0) == pytest.approx((2.0, 42.0))


def _obs(s_m, v_mps, *msgs, t_s=100.0):
    return Observation(t_s=t_s, s_m=s_m, v_mps=v_mps, a_mps2=0.0, radar=None, spat=tuple(msgs), done=False)


def test_a_stop_is_soft_before_the_red_hard_inside_it_and_terminal(logic):
    """Yellow for 2 s, 40 m ahead at 15 m/s (a comfortable stop): steps 1-9 soft, 10-40 hard
    (the red lasts 40 s, past the 8 s horizon), the terminal set imposed."""
    p = logic.plan(_obs(311.0, 15.0, _msg(Y, 2.0)))
    assert p.decision == DECISION_STOP and p.signal_index == 1 and p.distance_m == pytest.approx(40.0)
    assert p.tl_mode[0] == TL_NONE and np.all(p.tl_mode[1:10] == TL_SOFT) and np.all(p.tl_mode[10:] == TL_HARD)
    assert p.terminal_tl and (p.red_start_s, p.red_end_s) == pytest.approx((2.0, 42.0))


def test_a_red_is_hard_until_the_green_margin_after_its_end_then_free(logic):
    """Red for 5 more s: hard through the step that starts at 5 s + green_margin_s (2 s), i.e.
    steps 1-35, then no constraint; no terminal set (the horizon ends in green)."""
    p = logic.plan(_obs(300.0, 8.0, _msg(R, 5.0)))
    assert p.decision == DECISION_STOP
    assert np.all(p.tl_mode[1:36] == TL_HARD) and np.all(p.tl_mode[36:] == TL_NONE) and not p.terminal_tl


def test_a_go_must_be_past_the_line_from_the_last_step_before_red(logic):
    """Yellow for 2.5 s, 20 m ahead at 15 m/s (clears with the margin): past the line by the
    clear margin from step floor(2.5 / 0.2) = 12 on."""
    p = logic.plan(_obs(331.0, 15.0, _msg(Y, 2.5)))
    assert p.decision == DECISION_GO
    assert np.all(p.tl_mode[:12] == TL_NONE) and np.all(p.tl_mode[12:] == TL_GO) and not p.terminal_tl


def test_no_red_inside_the_horizon_is_no_constraint(logic):
    p = logic.plan(_obs(200.0, 15.0, _msg(G, 20.0)))  # red in 24 s > 8 s
    assert p.decision == DECISION_NONE and np.all(p.tl_mode == TL_NONE) and logic.current_decision == DECISION_NONE
    assert (p.signal_index, p.distance_m, p.terminal_tl, p.red_start_s, p.red_end_s) == (1, 151.0, False, 24.0, 64.0)
    edge = logic.plan(_obs(151.0, 15.0, _msg(G, 4.0)))  # red in exactly 8 s: inside the horizon
    assert edge.decision == DECISION_STOP  # 201 > 112.5; 225 / 397: the brakes make it
    assert logic.plan(_obs(200.0, 15.0)).signal_index is None  # no SPaT at all


def test_decisions_are_sticky_per_signal_and_forgotten_behind_the_car(logic):
    """A stop decided on yellow 40 m ahead stays a stop one step later (the car is 3 m nearer,
    still able to stop); once the signal is behind, its decision is gone."""
    assert logic.plan(_obs(311.0, 15.0, _msg(Y, 2.0))).decision == DECISION_STOP
    assert logic.current_decision == DECISION_STOP
    later = logic.plan(_obs(314.0, 15.0, _msg(Y, 1.8, timestamp_s=100.2), t_s=100.2))
    assert later.decision == DECISION_STOP  # 37 m at 15 m/s: 225 / 72 = 3.1, still a stop, not a go
    logic.plan(_obs(314.0, 15.0, _msg(G, 30.0, timestamp_s=100.2), t_s=100.2))  # (a new program) no red
    assert 1 not in logic._sticky  # in the horizon: the decision is dropped
    logic.plan(_obs(311.0, 15.0, _msg(Y, 2.0)))
    nxt = SpatMessage(signal_index=2, position_m=610.0, phase=G, time_to_change_s=60.0, timestamp_s=101.0)
    logic.plan(_obs(352.0, 10.0, nxt, t_s=101.0))
    assert 1 not in logic._sticky


def test_a_red_behind_a_green_binds_when_it_is_within_reach(logic):
    """Signal 1 green for long (no constraint), signal 2 red 30 m behind it: the QP stops before
    signal 2, unless a go at signal 1 would not clear it when braking for signal 2."""
    first = _msg(G, 30.0, index=1, position_m=351.0)
    second = SpatMessage(signal_index=2, position_m=381.0, phase=R, time_to_change_s=20.0, timestamp_s=100.0)
    p = logic.plan(_obs(300.0, 12.0, first, second))
    assert p.signal_index == 2 and p.decision == DECISION_STOP and p.distance_m == pytest.approx(81.0)
    far = SpatMessage(signal_index=2, position_m=900.0, phase=R, time_to_change_s=20.0, timestamp_s=100.0)
    assert logic.plan(_obs(300.0, 12.0, first, far)).signal_index == 1  # beyond 12 x 8 + 144 / 12.5 m


def test_a_short_red_inside_the_horizon_only_holds_the_car_until_green(scenario):
    """A 3 s red (yellow for 2 s more): soft for steps 1-9, hard for steps 10-25 (the step that
    starts at 5 s is the first after the green), nothing from step 26; no terminal set."""
    import dataclasses

    sig = dataclasses.replace(scenario.signals[1], red_s=3.0, cycle_s=60.0)
    sc = scenario.replace(signals=(scenario.signals[0], sig, *scenario.signals[2:]))
    p = SignalLogic(sc).plan(_obs(311.0, 15.0, _msg(Y, 2.0)))
    assert p.decision == DECISION_STOP and not p.terminal_tl
    assert np.all(p.tl_mode[1:10] == TL_SOFT) and np.all(p.tl_mode[10:26] == TL_HARD)
    assert np.all(p.tl_mode[26:] == TL_NONE)


def test_a_red_whose_countdown_ran_out_is_held_for_the_green_margin(logic):
    """Red, green due now: hard for the steps that start within green_margin_s (2 s), steps 1-10."""
    p = logic.plan(_obs(340.0, 0.0, _msg(R, 0.0)))
    assert p.decision == DECISION_STOP
    assert np.all(p.tl_mode[1:11] == TL_HARD) and np.all(p.tl_mode[11:] == TL_NONE)


def test_a_go_starts_at_the_last_step_before_red_on_the_step_grid(logic):
    """Red in 2.4 s = 12 steps exactly: past the line from step 12 on (not 11)."""
    p = logic.plan(_obs(331.0, 15.0, _msg(Y, 2.4)))
    assert p.decision == DECISION_GO and np.all(p.tl_mode[:12] == TL_NONE) and np.all(p.tl_mode[12:] == TL_GO)
    assert p.terminal_tl is False
    late = logic.plan(_obs(350.0, 15.0, _msg(Y, 0.2)))  # 1 m, red in one step: clears (2 <= 3)
    assert late.decision == DECISION_GO and np.all(late.tl_mode[1:] == TL_GO)
    logic.reset()
    dilemma = logic.plan(_obs(321.0, 15.0, _msg(Y, 2.5)))  # 30 m: 3.9 > 3.5 to stop, clears in 2.07 s
    assert dilemma.decision == DECISION_GO


def test_which_stop_lines_are_ahead(logic):
    """A line exactly at the bumper is still ahead (stop on red there); one 0.5 m behind it
    has been passed; with none ahead the plan is empty."""
    at_line = logic.plan(_obs(351.0, 0.0, _msg(R, 10.0)))
    assert at_line.signal_index == 1 and at_line.decision == DECISION_STOP
    logic.reset()
    passed = logic.plan(_obs(351.5, 3.0, _msg(R, 10.0)))
    assert passed.signal_index is None and passed.decision == DECISION_NONE and passed.distance_m == 0.0
    assert np.all(passed.tl_mode == TL_NONE) and len(passed.tl_mode) == 41 and not passed.terminal_tl
    assert passed.terminal_tl is False and passed.red_start_s == passed.red_end_s == float("inf")


def test_a_red_behind_a_green_binds_only_within_stopping_reach(logic):
    """At 12 m/s the reach is 12 x 8 s + 144 / (2 x 6.24) = 107.5 m: a red line 107 m ahead
    binds, one 108 m ahead does not (the green line before it does)."""
    first = _msg(G, 30.0, index=1, position_m=351.0)
    for ahead_m, binds in ((107.0, True), (108.0, False)):
        logic.reset()
        second = SpatMessage(signal_index=2, position_m=300.0 + ahead_m, phase=R, time_to_change_s=20.0,
                             timestamp_s=100.0)
        assert (logic.plan(_obs(300.0, 12.0, first, second)).signal_index == 2) is binds, ahead_m


@pytest.mark.parametrize(("second_m", "expected_index", "expected"), [
    (35.0, 2, "stop"),  # braking evenly for it (3.3 m/s^2) passes line 1 by 27.2 >= 26 m at its red
    (28.0, 1, "stop"),  # 4.2 m/s^2 passes only 24.5 < 26 m: stop at line 1 instead (4.8 <= 6.24)
])
def test_a_go_at_the_first_line_that_braking_for_the_second_would_spoil(logic, second_m, expected_index, expected):
    """15 m/s, line 1 25 m ahead turns red in 2.5 s (go: 26 <= 30), line 2 red: the QP stops
    before line 2 only if braking for it still clears line 1 before its red."""
    first = _msg(Y, 2.5, index=1, position_m=325.0)
    second = SpatMessage(signal_index=2, position_m=300.0 + second_m, phase=R, time_to_change_s=20.0,
                         timestamp_s=100.0)
    p = logic.plan(_obs(300.0, 15.0, first, second))
    assert (p.signal_index, p.decision) == (expected_index, expected)


def test_a_committed_go_stays_a_go_when_the_second_line_cannot_be_cleared(logic):
    """14 m to line 1 at 15 m/s, red in 1.5 s (go: 15 <= 15), line 2 red 17 m ahead: braking for
    it passes line 1 by 14.6 < 15 m, and line 1 cannot be stopped for (225 / 25 = 9 > 6.24):
    the go at line 1 stays."""
    first = _msg(Y, 1.5, index=1, position_m=314.0)
    second = SpatMessage(signal_index=2, position_m=317.0, phase=R, time_to_change_s=20.0, timestamp_s=100.0)
    p = logic.plan(_obs(300.0, 15.0, first, second))
    assert (p.signal_index, p.decision) == (1, DECISION_GO)


def test_the_brakes_counted_on_lose_the_steepest_downhill_before_the_line(scenario):
    """0.9 x (T_min / (m R) + g (cos(theta) C_r + sin(theta))) with theta the steepest grade
    between the ego and the line (here -6 %); flat: 0.9 x (T_min / (m R) + g C_r)."""
    import math

    from ecoacc.config.scenario import GradeProfile, RoadConfig

    veh = scenario.vehicle
    base = -veh.wheel_torque_min_nm / (veh.mass_kg * veh.wheel_radius_m)
    grade = GradeProfile(positions_m=(0.0, 200.0, 300.0, 400.0, 2600.0), grade_percent=(0.0, 0.0, -6.0, -6.0, 0.0))
    sc = scenario.replace(road=RoadConfig(length_m=2600.0, speed_limit_mps=15.0, grade=grade))
    logic = SignalLogic(sc)
    theta = math.atan(-0.06)
    expect = 0.9 * (base + 9.81 * (math.cos(theta) * veh.rolling_coef + math.sin(theta)))
    assert logic._brake_mps2(250.0, 351.0) == pytest.approx(expect, rel=1e-3)
    flat = 0.9 * (base + 9.81 * veh.rolling_coef)
    assert logic._brake_mps2(0.0, 100.0) == pytest.approx(flat, rel=1e-3)


def test_the_terminal_set_follows_the_red_at_the_horizon_end(scenario):
    """Red from 2 s to 7.8 s: the last step (8 s) starts after the green, so no terminal set;
    hard for steps 10-39."""
    import dataclasses

    sig = dataclasses.replace(scenario.signals[1], red_s=5.8, cycle_s=60.0)
    sc = scenario.replace(signals=(scenario.signals[0], sig, *scenario.signals[2:]))
    p = SignalLogic(sc).plan(_obs(311.0, 15.0, _msg(Y, 2.0)))
    assert p.decision == DECISION_STOP and p.terminal_tl is False
    assert np.all(p.tl_mode[10:40] == TL_HARD) and p.tl_mode[40] == TL_NONE


@pytest.mark.parametrize(("first_m", "expected"), [(19.6, DECISION_STOP), (19.4, DECISION_GO)])
def test_stopping_at_the_first_line_instead_needs_the_brakes_to_make_it(logic, first_m, expected):
    """15 m/s, line 1 turns red in 1.9 s (go: 20.6 <= 21 or 20.4 <= 21), line 2 red 22 m ahead:
    braking for it passes line 1 by only 18.8 m, so the QP stops at line 1 if the brakes make it:
    225 / (2 (19.6 - 1.5)) = 6.22 <= 6.24 yes, 225 / (2 (19.4 - 1.5)) = 6.28 no (the go stays)."""
    first = _msg(Y, 1.9, index=1, position_m=300.0 + first_m)
    second = SpatMessage(signal_index=2, position_m=322.0, phase=R, time_to_change_s=20.0, timestamp_s=100.0)
    p = logic.plan(_obs(300.0, 15.0, first, second))
    assert (p.signal_index, p.decision) == (1, expected)


@pytest.mark.parametrize(("second_m", "t_red1", "expected_index"), [
    (27.0, 2.5, 1),  # room 26 m is no more than line 1 + the clear margin: it cannot clear line 1
    (28.0, 6.0, 2),  # braking evenly stops 27 m ahead at 3.6 s, past line 1 (26 m) before its red
])
def test_braking_for_the_second_line_clears_the_first_only_past_it(logic, second_m, t_red1, expected_index):
    first = _msg(Y, t_red1, index=1, position_m=325.0)
    second = SpatMessage(signal_index=2, position_m=300.0 + second_m, phase=R, time_to_change_s=20.0,
                         timestamp_s=100.0)
    p = logic.plan(_obs(300.0, 15.0, first, second))
    assert (p.signal_index, p.decision) == (expected_index, DECISION_STOP)


def test_a_red_third_line_binds_behind_two_that_need_nothing(logic):
    near = _msg(G, 30.0, index=1, position_m=320.0)
    mid = SpatMessage(signal_index=2, position_m=340.0, phase=G, time_to_change_s=30.0, timestamp_s=100.0)
    far = SpatMessage(signal_index=3, position_m=360.0, phase=R, time_to_change_s=20.0, timestamp_s=100.0)
    assert logic.plan(_obs(300.0, 10.0, near, mid, far)).signal_index == 3


def test_a_creeping_car_looks_only_as_far_as_it_can_stop(logic):
    """At 0.5 m/s the reach is 0.5 x 8 + 0.25 / 12.5 = 4.0 m: a red 6 m ahead behind a green 3 m
    ahead does not bind yet."""
    near = _msg(G, 30.0, index=1, position_m=303.0)
    red = SpatMessage(signal_index=2, position_m=306.0, phase=R, time_to_change_s=20.0, timestamp_s=100.0)
    assert logic.plan(_obs(300.0, 0.5, near, red)).signal_index == 1


def test_on_a_downhill_the_decision_counts_on_less_brake(scenario):
    """A stop decided earlier, now 19.6 m before the line at 15 m/s, red in 1.5 s: on the flat
    the brakes still make it (6.22 <= 6.24: the stop stays); on a 6 % descent they give 5.7 m/s^2,
    and the car clears (20.6 <= 22.5): go."""
    from ecoacc.config.scenario import GradeProfile, RoadConfig

    grade = GradeProfile(positions_m=(0.0, 200.0, 300.0, 400.0, 2600.0), grade_percent=(0.0, 0.0, -6.0, -6.0, 0.0))
    hilly = scenario.replace(road=RoadConfig(length_m=2600.0, speed_limit_mps=15.0, grade=grade))
    obs = _obs(311.8, 15.0, _msg(Y, 1.5, position_m=331.4))
    decisions = []
    for sc in (scenario, hilly):
        logic = SignalLogic(sc)
        logic._sticky[1] = DECISION_STOP
        decisions.append(logic.plan(obs).decision)
    assert decisions == [DECISION_STOP, DECISION_GO]


# ---- edges by hand (mutation testing) ------------------------------------------------------------

def _grade_logic(scenario, positions, percents):
    from ecoacc.config.scenario import GradeProfile, RoadConfig

    grade = GradeProfile(positions_m=positions, grade_percent=percents)
    return SignalLogic(scenario.replace(road=RoadConfig(length_m=2600.0, speed_limit_mps=15.0, grade=grade)))


def _brake_at(scenario, grade_percent):
    import math

    veh = scenario.vehicle
    base = -veh.wheel_torque_min_nm / (veh.mass_kg * veh.wheel_radius_m)
    th = math.atan(grade_percent / 100.0)
    return 0.9 * (base + 9.81 * (math.cos(th) * veh.rolling_coef + math.sin(th)))


def test_a_downhill_behind_the_ego_does_not_count(scenario):
    logic = _grade_logic(scenario, (0.0, 100.0, 200.0, 300.0, 2600.0), (0.0, -10.0, -10.0, 0.0, 0.0))
    assert logic._brake_mps2(400.0, 500.0) == pytest.approx(_brake_at(scenario, 0.0), rel=1e-9)
    assert logic._brake_mps2(150.0, 500.0) == pytest.approx(_brake_at(scenario, -10.0), rel=1e-9)


def test_the_grade_counts_from_the_ego_also_in_the_first_metre(scenario):
    """-10 % at 0 m rising to 0 % at 2 m: from 0.5 m the steepest is -7.5 %; a line at 0.8 m
    before a drop to -10 % from 0.85 m to 1 m sees only the flat."""
    logic = _grade_logic(scenario, (0.0, 2.0, 2600.0), (-10.0, 0.0, 0.0))
    assert logic._brake_mps2(0.5, 100.0) == pytest.approx(_brake_at(scenario, -7.5), rel=1e-9)
    logic = _grade_logic(scenario, (0.0, 0.85, 1.0, 2600.0), (0.0, 0.0, -10.0, -10.0))
    assert logic._brake_mps2(0.2, 0.8) == pytest.approx(_brake_at(scenario, 0.0), rel=1e-9)


def _line(distance_m, red_start_s, decision="go"):
    return StopLinePlan(1, distance_m, decision, np.zeros(41, dtype=int), False, red_start_s, red_start_s + 30.0)


def test_clearing_the_first_line_when_braking_for_the_later_one(logic):
    """Braking evenly to stop 1 m before the later line (room = d - 1), is the ego 1 m past the
    first line (target = d + 1) when it turns red? 10 m/s with 20 m of room: a = 2.5 m/s^2."""
    first, later = _line(14.0, 2.0), _line(21.0, 100.0, "stop")
    assert logic._clears_first(first, later, 10.0) is True  # at 2 s: 20 - 5 = 15 m = target exactly
    assert logic._clears_first(_line(14.5, 2.0), later, 10.0) is False
    assert logic._clears_first(_line(19.0, 100.0), later, 10.0) is False  # room = target: never past it
    assert logic._clears_first(first, later, 0.0) is False  # standing: never
    assert logic._clears_first(first, _line(1.0, 100.0, "stop"), 10.0) is False  # no room at all
    assert logic._clears_first(_line(0.2, 100.0), _line(30.0, 100.0, "stop"), 0.5) is True  # slow but early


def test_a_required_deceleration_of_exactly_the_brakes_still_stops(logic):
    """10 m/s, 11 m from the line (10 m after half a step's travel): 100 / 20 = 5.0 m/s^2 with
    5.0 counted on. Green for 1 s more: it cannot clear, so it stops."""
    assert logic._decide("none", G, 11.0, 10.0, 1.0, brake_mps2=5.0) == "stop"
    assert logic._decide("none", G, 11.0, 10.0, 1.0, brake_mps2=4.99) == "go"
    obs = _obs(300.0, 10.0, _msg(R, 5.0, position_m=311.0))
    logic.brake_mps2 = 5.0  # arcadia is flat: the counted brake is this number
    assert logic._plan_for(obs.spat[0], obs, force_stop=True) is not None
    logic.brake_mps2 = 4.99
    assert logic._plan_for(obs.spat[0], obs, force_stop=True) is None


def test_a_later_line_at_exactly_the_stopping_reach_is_looked_at(logic):
    """With 5 m/s^2 counted on, 10 m/s reaches 10 x 8 s + 100 / 10 = 90 m: a red line exactly
    there is considered (and binds), one a metre farther is not."""
    logic.brake_mps2 = 5.0
    first = SpatMessage(signal_index=1, position_m=350.0, phase=G, time_to_change_s=60.0, timestamp_s=100.0)
    for pos, binding in ((390.0, 2), (391.0, 1)):
        logic.reset()
        later = SpatMessage(signal_index=2, position_m=pos, phase=R, time_to_change_s=30.0, timestamp_s=100.0)
        p = logic.plan(_obs(300.0, 10.0, first, later))
        assert p.signal_index == binding, pos


def _ramp(a_mps2, v0=0.0, n=40, dt=0.2, cap=15.0):
    return np.minimum(v0 + a_mps2 * dt * np.arange(n + 1), cap)


def test_a_car_standing_at_the_line_goes_on_the_green_its_reference_takes(scenario, logic):
    """Standing 0.6 m before signal 1 (a SPaT outage stopped it there), green for 2.5 s more and
    4 s of yellow: red in 6.5 s. Its reference ramps up at 2 m/s^2; rolled out at half of
    accel_max (1 m/s^2, 0.2 m/s a step) it covers 0.02 k^2 m by step k (trapezoids), so it is
    1 m past the line at step 9 (1.62 m >= 1.6 m), 1.8 s from now, within 6.5 - 0.5 s: go.
    The current-speed test alone (0 m/s) never clears, so without the reference it is a stop,
    and a reference that stays at rest keeps it one."""
    msg = _msg(G, 2.5)
    assert logic.plan(_obs(350.4, 0.0, msg)).decision == DECISION_STOP
    assert logic.plan(_obs(350.4, 0.0, msg), np.zeros(41)).decision == DECISION_STOP
    go = logic.plan(_obs(350.4, 0.0, msg), _ramp(2.0))
    assert go.decision == DECISION_GO  # the sticky stop lifts on the green
    assert np.all(go.tl_mode[32:] == TL_GO)  # past the line from the last step before red (6.4 s) on
    assert SignalLogic(scenario).plan(_obs(350.4, 0.0, msg), _ramp(2.0)).decision == DECISION_GO


def test_the_reference_go_needs_the_margin_before_red_and_a_green(scenario):
    """10 m before the line at rest, a ramp reference: 1 m past it at step 24 (0.02 x 24^2 =
    11.52 m >= 11 m), 4.8 s from now. Green with red in 5.2 s: 4.8 > 5.2 - 0.5, a stop; red in
    5.4 s: 4.8 <= 4.9, a go. A fresh decision on yellow stays with the current-speed rules: at
    rest, red in 4.1 s 0.6 m before the line (clear at step 9, 1.8 s), a stop."""
    assert SignalLogic(scenario).plan(_obs(341.0, 0.0, _msg(G, 1.2)), _ramp(2.0)).decision == DECISION_STOP
    assert SignalLogic(scenario).plan(_obs(341.0, 0.0, _msg(G, 1.4)), _ramp(2.0)).decision == DECISION_GO
    assert SignalLogic(scenario).plan(_obs(350.4, 0.0, _msg(Y, 4.1)), _ramp(2.0)).decision == DECISION_STOP
    assert SignalLogic(scenario).plan(_obs(350.4, 0.0, _msg(G, 0.1)), _ramp(2.0)).decision == DECISION_GO


def test_a_slow_reference_or_a_standing_lead_keeps_the_stop(scenario, logic):
    """10 m before the line at rest, red in 6.5 s: a reference creeping at 0.2 m/s covers
    1.58 m (0.02 + 0.04 x 39; not 11 m): stop. A ramp would clear (0.02 k^2 >= 11 at k = 24, 4.8 s), but a
    lead standing 3.5 m ahead leaves 0.5 m of room (3.5 - d_min 3 m): stop."""
    from ecoacc.models.observation import RadarTrack

    assert logic.plan(_obs(341.0, 0.0, _msg(G, 2.5)), np.full(41, 0.2)).decision == DECISION_STOP
    assert SignalLogic(scenario).plan(_obs(341.0, 0.0, _msg(G, 2.5)), _ramp(2.0)).decision == DECISION_GO
    lead = Observation(t_s=100.0, s_m=341.0, v_mps=0.0, a_mps2=0.0, radar=RadarTrack(gap_m=3.5, rel_speed_mps=0.0),
                       spat=(_msg(G, 2.5),), done=False)
    assert SignalLogic(scenario).plan(lead, _ramp(2.0)).decision == DECISION_STOP


def test_a_go_taken_on_the_reference_stays_a_go_while_the_reference_clears(scenario, logic):
    """A go at rest 0.6 m before the line; a step later, on yellow, 0.5 m before it at 0.4 m/s
    with red in 2.5 s: at its speed it does not clear (1.5 m > 0.4 x 2.5) and it could stop,
    which alone would turn the go into a stop. Rolled out from 0.4 m/s (0.08 k + 0.02 k^2) it is
    1.5 m on at step 7 (1.54 m), 1.4 s <= 2.5 s: it stays a go. Without the reference: stop."""
    assert logic.plan(_obs(350.4, 0.0, _msg(G, 2.5)), _ramp(2.0)).decision == DECISION_GO
    later = _obs(350.5, 0.4, _msg(Y, 2.5, timestamp_s=100.2), t_s=100.2)
    assert logic.plan(later, _ramp(2.0, v0=0.4)).decision == DECISION_GO
    other = SignalLogic(scenario)
    assert other.plan(_obs(350.4, 0.0, _msg(G, 2.5)), _ramp(2.0)).decision == DECISION_GO
    assert other.plan(later).decision == DECISION_STOP


def test_a_plan_creeping_through_the_end_of_the_green_is_not_stopped_for_its_clear_margin(scenario, logic):
    """6 m before the line at 1.1 m/s, red in 6.5 s, the plan's reference creeping on at
    1.1 m/s: at its speed it is not 1 m past the line with the margin (7 m > 1.1 x 6 = 6.6 m),
    a stop by the current-speed rule, though the plan crosses at 5.5 s. Its reference reaches
    the line at step 28 (0.22 k >= 6 m: 5.6 s <= 6.0 s) and accelerating at 1 m/s^2 it is 1 m
    past it at step 14 (1.1 t + t^2 / 2 >= 7: 2.8 s): a go. 8 m before the line the reference
    reaches it only at step 37 (7.4 s): a stop."""
    creep = np.full(41, 1.1)
    assert SignalLogic(scenario).plan(_obs(345.0, 1.1, _msg(G, 2.5))).decision == DECISION_STOP
    assert logic.plan(_obs(345.0, 1.1, _msg(G, 2.5)), creep).decision == DECISION_GO
    assert SignalLogic(scenario).plan(_obs(343.0, 1.1, _msg(G, 2.5)), creep).decision == DECISION_STOP


def test_a_stop_for_a_made_up_red_is_decided_afresh_when_spat_comes_back(logic):
    """A campaign draw's numbers: creeping at 2.17 m/s, 2.9 m before the line, the guard makes up
    a red (stale SPaT within stopping reach: 2.17^2 = 4.7 <= 2 x 3.5 x 2.9): stop. 0.2 s later
    the broadcast yellow is back, red in 2.3 s, 2.5 m at 2.07 m/s: 3.5 <= 2.07 x 1.8 = 3.73
    clears with the margin, so go; a sticky stop would have stayed one (4.28 / (2 x 2.29) =
    0.93 <= 6.24: the brakes make it) and stood through the red."""
    made_up = SpatMessage(signal_index=1, position_m=351.0, phase=R, time_to_change_s=1e3, timestamp_s=100.0,
                          synthetic=True)
    assert logic.plan(_obs(348.1, 2.17, made_up)).decision == DECISION_STOP
    back = logic.plan(_obs(348.5, 2.07, _msg(Y, 2.3, timestamp_s=100.2), t_s=100.2))
    assert back.decision == DECISION_GO
    # the same stop decided on a broadcast phase stays a stop (the sticky rule)
    assert logic._decide(DECISION_STOP, Y, 2.5, 2.07, 2.3) == DECISION_STOP


def test_a_made_up_red_that_persists_keeps_the_stop(logic):
    """Two made-up reds in a row: the stop stays (the second is no broadcast phase); the
    broadcast red that follows keeps it too (decided afresh, red now: stop)."""
    for k in range(2):
        made_up = SpatMessage(signal_index=1, position_m=351.0, phase=R, time_to_change_s=1e3,
                              timestamp_s=100.0 + 0.2 * k, synthetic=True)
        assert logic.plan(_obs(340.0, 5.0, made_up, t_s=100.0 + 0.2 * k)).decision == DECISION_STOP
    assert logic.plan(_obs(341.0, 4.0, _msg(R, 10.0, timestamp_s=100.4), t_s=100.4)).decision == DECISION_STOP
    assert 1 not in logic._made_up
