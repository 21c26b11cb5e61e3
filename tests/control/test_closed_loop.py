"""Closed-loop physical facts of the ACC with the plant (VehicleModel.step, dt 0.2 s).

Each check is a physical statement with its tolerance; comfort is |a| <= 2.5 m/s^2 (plus 0.4
m/s^2 for the plant's drag and the discrete torque steps) outside emergencies.
"""

from __future__ import annotations

import numpy as np
import pytest
from acc_loop import Lead, Maneuver, fixed_signal, run

from ecoacc.config.scenario import load_scenario
from ecoacc.models.signals import Phase

ACC = load_scenario("arcadia").acc
COMFORT_MPS2 = 2.5 + 0.4  # [m/s^2]
STOPPED_MPS = 0.05  # [m/s] counts as standing
MPC_SHARE = 0.95  # [-] at least this share of steps solved by the MPC itself


def _red_mask(tr):
    return tr.phase == Phase.RED


def _assert_never_past_line_on_red(tr, pos_m):
    """No step in red with the front bumper past the line, unless it was past before red began."""
    past = tr.s_m > pos_m
    red = _red_mask(tr)
    if not red.any():
        return
    first_red = int(np.argmax(red))
    crossed_before = past[first_red]
    if not crossed_before:
        assert not np.any(past & red), f"crossed on red at t={tr.t_s[np.argmax(past & red)]:.1f} s"


def test_red_light_stop_from_15mps():
    pos = 150.0
    tr = run(Maneuver("red ahead", 30.0, 15.0, signal=fixed_signal(pos, green_until_s=-5.0, red_s=60.0)))
    d_end = pos - tr.s_m[-1]
    assert tr.v_mps[-1] <= STOPPED_MPS
    assert 0.0 <= d_end <= 3.0, f"stopped {d_end:.2f} m before the line"
    _assert_never_past_line_on_red(tr, pos)
    assert tr.a_mps2.min() >= -COMFORT_MPS2 and tr.a_mps2.max() <= COMFORT_MPS2
    assert tr.sources.count("mpc") >= MPC_SHARE * len(tr.sources)


def test_green_light_is_crossed_without_braking():
    pos = 150.0
    tr = run(Maneuver("green", 15.0, 15.0, signal=fixed_signal(pos, green_until_s=60.0)))
    assert tr.s_m[-1] > pos
    assert tr.v_mps.min() >= 14.8  # cruising at the limit (within 0.2 m/s)
    assert tr.v_mps.max() <= 15.0 + 0.05


def test_red_turning_green_inside_horizon_needs_no_stop():
    """Red with 5 s left, 90 m ahead at 15 m/s: slow down (comfort envelope), never stop, never cross on red."""
    pos = 90.0
    sig = fixed_signal(pos, green_until_s=-30.0 + 5.0, red_s=30.0, yellow_s=4.0)  # red until t = 5 s
    tr = run(Maneuver("red to green", 15.0, 15.0, signal=sig))
    _assert_never_past_line_on_red(tr, pos)
    assert tr.s_m[-1] > pos
    assert tr.v_mps.min() > 2.0, f"slowed to {tr.v_mps.min():.2f} m/s"  # never came to a stop
    assert tr.v_mps[-1] >= 14.5  # back to the limit after the green


def test_yellow_with_room_to_stop_stops_before_line():
    pos = 60.0
    tr = run(Maneuver("yellow stop", 25.0, 15.0, signal=fixed_signal(pos, green_until_s=0.0)))
    assert tr.v_mps[-1] <= STOPPED_MPS
    assert 0.0 <= pos - tr.s_m[-1] <= 3.0
    _assert_never_past_line_on_red(tr, pos)


def test_yellow_too_close_to_stop_clears_before_red():
    pos = 20.0
    tr = run(Maneuver("yellow go", 8.0, 15.0, signal=fixed_signal(pos, green_until_s=0.0, yellow_s=4.0)))
    red = _red_mask(tr)
    assert np.all(tr.s_m[red] > pos), "still before the line when red began"
    assert tr.v_mps.min() >= 14.0  # it went on, no hesitation


@pytest.mark.parametrize("yellow_at_s", [5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 10.5, 11.0, 11.5, 12.0, 12.5])
def test_yellow_onset_sweep_never_crosses_on_red(yellow_at_s):
    """Approach at 15 m/s from 200 m; the light turns yellow at various times: stop or clear, never run the red."""
    pos = 200.0
    tr = run(Maneuver("yellow sweep", 25.0, 15.0, signal=fixed_signal(pos, green_until_s=yellow_at_s)))
    _assert_never_past_line_on_red(tr, pos)
    if tr.s_m[-1] < pos:  # it stopped: close to the line and gently enough
        assert pos - tr.s_m[-1] <= 3.0
    # the yellow rule stops only where acc.yellow_decel_mps2 (3.5) suffices, and the stop keeps
    # to it (measured: 2.42 at most); going on needs no braking at all
    assert tr.a_mps2.min() >= -ACC.yellow_decel_mps2


def test_follow_constant_speed_lead_at_design_gap():
    v_lead = 10.0
    tr = run(Maneuver("follow", 60.0, 15.0, lead=Lead(40.0, v_lead)))
    design_gap = ACC.d_min_m + ACC.stop_margin_m + ACC.time_gap_s * v_lead  # 14 m
    assert np.nanmin(tr.gap_m) >= ACC.d_min_m
    tail = tr.t_s >= 40.0
    assert np.all(np.abs(tr.gap_m[tail] - design_gap) <= 0.5), f"steady gap {tr.gap_m[-1]:.2f} m vs {design_gap} m"
    assert np.all(np.abs(tr.v_mps[tail] - v_lead) <= 0.05)
    assert tr.a_mps2.min() >= -COMFORT_MPS2


@pytest.mark.parametrize("decel", [3.0, 6.0])
def test_lead_brakes_to_stop_no_collision(decel):
    tr = run(Maneuver("lead brakes", 30.0, 15.0, lead=Lead(20.0, 15.0, lambda t: -decel if t > 5.0 else 0.0)))
    assert np.nanmin(tr.gap_m) >= ACC.d_min_m - 0.1, f"min gap {np.nanmin(tr.gap_m):.2f} m"
    assert tr.v_mps[-1] <= STOPPED_MPS
    if decel <= 3.0:
        assert tr.a_mps2.min() >= -4.0  # follows a 3 m/s^2 stop without an emergency stop


def test_cut_in_at_short_gap_no_collision():
    tr = run(Maneuver("cut in", 20.0, 15.0, lead=Lead(35.0, 12.0, appears_s=0.0)))
    tr2 = run(Maneuver("cut in close", 20.0, 15.0, lead=Lead(6.0, 12.0)))
    for t in (tr, tr2):
        assert np.nanmin(t.gap_m) > 0.0
        assert t.gap_m[-1] >= ACC.d_min_m  # recovered the minimum gap
    # 6 m cut-in closing at 3 m/s (1.5 m/s^2 keep d_min: a comfort case): braking builds up at
    # the ISO 15622 jerk limit and the gap bottoms out above d_min
    assert np.nanmin(tr2.gap_m) >= ACC.d_min_m + 0.5
