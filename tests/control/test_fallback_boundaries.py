"""The fallback chain's decisions at their boundaries (``ecoacc.control.fallback``).

The shifted previous plan is used only while it is consistent with the measurement and safe for
the coming step; each rule is checked on both sides of its boundary and on the boundary itself,
where the rule says which side it belongs to:

- the plan is advanced by ``k = round((t - t_plan) / dt)`` steps and usable for
  ``1 <= k <= N - 1`` (the last torque of an ``N``-step plan is still a plan, step 0 is the
  step the plan was made for, not a shifted one);
- consistency is *within* the tolerance: a deviation equal to ``plan_v_tol_mps`` or
  ``plan_gap_tol_m`` is accepted (0.5 m/s and 1 m here, exact in binary);
- with the light red now, a plan whose front bumper is *past* the line after the coming step
  (``d_tl < 0``) is refused; reaching the line exactly (``d_tl = 0``) is not crossing it;
- a lead closer than ``d_min`` now or after the coming step refuses the plan; exactly ``d_min``
  is allowed (the constraint of ``C_f`` is ``d_f >= d_min``).

The braking profile's boundaries use arcadia's numbers (brake 4 m/s^2, dt 0.2 s): the trigger
distance at 10 m/s is ``100 / 8 + 10 * 0.2 = 14.5`` m exactly, the half step of travel 1 m.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.control.fallback import (
    REQUIRED_MARGIN,
    StoredPlan,
    braking_decel_mps2,
    braking_torque_nm,
    shifted_plan_torque,
)
from ecoacc.models.kinematics import MIN_DISTANCE_M
from ecoacc.models.vehicle import VehicleModel

LIMIT = 8.0
CTX_SIGNAL = (0, "go", False)
CTX_LEAD = (None, "none", True)


@pytest.fixture(scope="module")
def acc():
    a = load_scenario("arcadia").acc
    assert (a.plan_v_tol_mps, a.plan_gap_tol_m, a.d_min_m, a.dt_s, a.brake_decel_mps2) == (0.5, 1.0, 3.0, 0.2, 4.0)
    return a


def _plan(acc, *, v=14.0, d_tl=None, d_f=None, context=CTX_SIGNAL):
    """An N-step plan made at t = 0: torque k is 100 + k (so the step used is visible)."""
    n = acc.horizon_steps
    return StoredPlan(0.0, 100.0 + np.arange(n, dtype=float), np.full(n + 1, v),
                      np.full(n + 1, 200.0) if d_tl is None else np.asarray(d_tl, dtype=float),
                      np.full(n + 1, 50.0) if d_f is None else np.asarray(d_f, dtype=float), context)


def _use(plan, acc, *, k=1, v=14.0, d_tl=None, gap=None, context=None, **kw):
    return shifted_plan_torque(plan, t_s=k * acc.dt_s, dt_s=acc.dt_s, v_mps=v,
                               d_tl_m=float(plan.d_tl_m[min(k, len(plan.d_tl_m) - 1)]) if d_tl is None else d_tl,
                               gap_m=gap, context=plan.context if context is None else context, acc=acc, **kw)


# ---- which step of the plan ------------------------------------------------------------------

def test_step_0_is_not_a_shifted_plan(acc):
    assert _use(_plan(acc), acc, k=0) is None


def test_the_first_and_the_last_step_of_the_plan_are_used(acc):
    n = acc.horizon_steps
    first = _use(_plan(acc), acc, k=1)
    last = _use(_plan(acc), acc, k=n - 1)
    assert first is not None and first[0] == 101.0 and len(first[1]) == n
    assert last is not None and last[0] == 100.0 + n - 1 and len(last[1]) == 2 and len(last[2]) == 1


def test_a_plan_with_no_step_left_is_not_used(acc):
    assert _use(_plan(acc), acc, k=acc.horizon_steps) is None


def test_another_context_refuses_the_plan_at_any_step(acc):
    for k in (1, 3):
        assert _use(_plan(acc), acc, k=k, context=(0, "stop", False)) is None
        assert _use(_plan(acc), acc, k=k, context=(1, "go", False)) is None


# ---- consistency with the measurement --------------------------------------------------------

@pytest.mark.parametrize(("dv", "used"), [(0.5, True), (-0.5, True), (0.625, False), (-0.625, False)])
def test_speed_consistency_is_within_the_tolerance(acc, dv, used):
    assert (_use(_plan(acc), acc, v=14.0 + dv) is not None) is used


@pytest.mark.parametrize(("dd", "used"), [(1.0, True), (-1.0, True), (1.25, False)])
def test_stop_line_consistency_is_within_the_tolerance(acc, dd, used):
    assert (_use(_plan(acc), acc, d_tl=200.0 + dd) is not None) is used


def test_without_a_signal_the_stop_line_distance_is_not_compared(acc):
    plan = _plan(acc, context=(None, "none", False))
    assert _use(plan, acc, d_tl=0.0) is not None


@pytest.mark.parametrize(("dg", "used"), [(1.0, True), (-1.0, True), (1.25, False), (-1.25, False)])
def test_gap_consistency_is_within_the_tolerance(acc, dg, used):
    plan = _plan(acc, context=CTX_LEAD)
    assert (_use(plan, acc, gap=50.0 + dg) is not None) is used


# ---- no crossing on red ----------------------------------------------------------------------

def _crossing(acc, after):
    """A plan 0.5 m before the line at k = 1, at ``after`` metres of it after the coming step."""
    n = acc.horizon_steps
    d = np.full(n + 1, -20.0)
    d[:2] = (5.0, 0.5)
    d[2] = after
    return _plan(acc, v=5.0, d_tl=d)


@pytest.mark.parametrize(("after", "used"), [(-0.25, False), (0.0, True), (0.5, True)])
def test_red_refuses_a_plan_past_the_line_after_the_coming_step(acc, after, used):
    assert (_use(_crossing(acc, after), acc, v=5.0, red_now=True) is not None) is used


def test_the_red_check_is_off_by_default_and_on_green(acc):
    plan = _crossing(acc, -0.25)
    assert _use(plan, acc, v=5.0) is not None  # red_now defaults to False
    assert _use(plan, acc, v=5.0, red_now=False) is not None


def test_red_refuses_a_plan_crossing_in_its_last_step(acc):
    n = acc.horizon_steps
    d = np.full(n + 1, 1.0)
    d[n] = -0.5
    plan = _plan(acc, v=5.0, d_tl=d)
    assert _use(plan, acc, k=n - 1, v=5.0, red_now=True) is None
    assert _use(plan, acc, k=n - 1, v=5.0, red_now=False) is not None


def test_red_without_a_signal_in_the_context_does_not_look_at_the_line(acc):
    n = acc.horizon_steps
    plan = _plan(acc, d_tl=np.full(n + 1, -1.0), context=(None, "none", False))
    assert _use(plan, acc, red_now=True) is not None


# ---- never closer than d_min -----------------------------------------------------------------

def _closing(acc, now, nxt, before=None):
    n = acc.horizon_steps
    d = np.full(n + 1, 10.0)
    d[0] = now + 0.25 if before is None else before
    d[1], d[2] = now, nxt
    return _plan(acc, d_f=d, context=CTX_LEAD)


@pytest.mark.parametrize(("now", "nxt", "used"), [
    (3.0, 3.0, True),      # exactly d_min now and next: allowed
    (2.875, 3.0, False),   # closer than d_min now
    (3.25, 2.875, False),  # at d_min + 0.25 now, closer than d_min after the coming step
    (3.25, 3.0, True),
])
def test_the_lead_at_d_min_boundary(acc, now, nxt, used):
    assert (_use(_closing(acc, now, nxt), acc, gap=now) is not None) is used


def test_the_lead_check_looks_at_the_coming_step_not_the_previous_one(acc):
    """d_f 10 m one step ago, 3.25 m now, 2.875 m after the coming step: refused."""
    assert _use(_closing(acc, 3.25, 2.875, before=10.0), acc, gap=3.25) is None
    assert _use(_closing(acc, 3.25, 10.0, before=2.875), acc, gap=3.25) is not None


def test_the_lead_closing_in_the_plans_last_step_refuses_it(acc):
    n = acc.horizon_steps
    d = np.full(n + 1, 10.0)
    d[n] = 2.5
    plan = _plan(acc, d_f=d, context=CTX_LEAD)
    assert _use(plan, acc, k=n - 1, gap=10.0) is None


# ---- the braking profile at its boundaries ---------------------------------------------------

def _decel(acc, v, **kw):
    args = dict(stop_distance_m=None, gap_m=None, lead_speed_mps=None)
    args.update(kw)
    return braking_decel_mps2(v, acc=acc, brake_limit_mps2=LIMIT, **args)


def test_at_exactly_the_trigger_distance_it_brakes(acc):
    """d = 15.5 - 1 = 14.5 m = the trigger at 10 m/s; 1.1 x 100 / 29 = 3.79 < 4: brake at 4."""
    assert 100.0 / (2.0 * acc.brake_decel_mps2) + 10.0 * acc.dt_s == 14.5
    assert _decel(acc, 10.0, stop_distance_m=15.5) == 4.0
    assert _decel(acc, 10.0, stop_distance_m=15.5 + 2 ** -40) == 0.0  # just beyond: coast


def test_a_requirement_of_exactly_the_profile_brakes(acc):
    """Far beyond the trigger (at 20 m/s, 1.1 v^2 / 8 = 55 > 50 + 4) the requirement alone
    decides: the distance at which 1.1 v^2 / (2 d) is exactly 4 brakes, one ulp further coasts."""
    v = 20.0
    d = REQUIRED_MARGIN * v * v / (2.0 * 4.0)
    while REQUIRED_MARGIN * v * v / (2.0 * d) != 4.0:
        d = math.nextafter(d, 0.0)
    assert d > v * v / 8.0 + v * acc.dt_s
    overshoot = 0.5 * acc.dt_s * v
    assert (d + overshoot) - overshoot == d
    assert _decel(acc, v, stop_distance_m=d + overshoot) == 4.0
    far = math.nextafter(d + overshoot, math.inf)
    while REQUIRED_MARGIN * v * v / (2.0 * (far - overshoot)) >= 4.0:
        far = math.nextafter(far, math.inf)
    assert _decel(acc, v, stop_distance_m=far) == 0.0


def test_an_obstacle_at_exactly_the_distance_floor_takes_the_full_brake(acc):
    """At 0.1 m/s the half step is 0.01 m: a line 0.06 m ahead leaves d = 0.05 m = the floor,
    where the profile brakes at its limit (the quotient would ask only 1.1 x 0.01 / 0.1)."""
    v = 0.1
    stop = MIN_DISTANCE_M + 0.5 * acc.dt_s * v
    assert stop - 0.5 * acc.dt_s * v == MIN_DISTANCE_M
    assert _decel(acc, v, stop_distance_m=stop) == LIMIT


def test_a_speed_target_at_exactly_the_distance_floor_is_the_limit_here(acc):
    """(d_z = 0.05 m, 6 m/s) at 10 m/s: the excess 4 m/s is removed within 1 s, 4 m/s^2 (the
    distance formula would ask 1.1 x 64 / 0.1 = 704, clipped to the limit 8)."""
    assert _decel(acc, 10.0, speed_targets=((MIN_DISTANCE_M, 6.0),)) == 4.0


def test_a_speed_target_at_exactly_its_trigger_distance_brakes(acc):
    """A 6 m/s zone at 10 m/s: trigger (100 - 36) / 8 + 2 = 10 m; at 10 m it asks
    1.1 x 64 / 20 = 3.52 m/s^2, beyond it nothing."""
    assert _decel(acc, 10.0, speed_targets=((10.0, 6.0),)) == pytest.approx(REQUIRED_MARGIN * 64.0 / 20.0, rel=1e-12)
    assert _decel(acc, 10.0, speed_targets=((10.0 + 2 ** -40, 6.0),)) == 0.0


def test_zero_deceleration_coasts_even_downhill():
    """No deceleration asked is zero torque (coast), also on a 6 % descent where holding the
    speed would take brake torque."""
    veh = VehicleModel(load_scenario("arcadia").vehicle)
    assert veh.torque_for_accel_nm(0.0, 10.0, math.atan(-0.06)) < 0.0
    assert braking_torque_nm(veh, 10.0, 0.0, math.atan(-0.06)) == 0.0
    assert braking_torque_nm(veh, 10.0, 1.0, math.atan(-0.06)) < 0.0
