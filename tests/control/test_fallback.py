"""Each link of the ACC fallback chain: shifted plan, braking profile, bad inputs, logging."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from acc_loop import Lead, Maneuver, fixed_signal, run, scenario_with_signal

from ecoacc.control.controller import AccController
from ecoacc.control.mpc import AccMpc, MpcResult
from ecoacc.models.observation import Observation, RadarTrack

STOP_TOL_M = 0.0  # [m] the braking profile must stop at or before the line


class FlakyMpc(AccMpc):
    """An AccMpc whose solves fail from step ``fail_from`` on (``None``: never). No solve
    deadline: a slow solve on a loaded machine would come back "late" before ``fail_from``."""

    def __init__(self, scenario, fail_from=None, status="solver_failed"):
        super().__init__(scenario, enforce_deadline=False)
        self.fail_from = fail_from
        self.status = status
        self.calls = 0
        self.forgets = 0

    def forget(self):  # the warm start dropped (after a failed solve)
        self.forgets += 1
        super().forget()

    def solve(self, inp):
        self.calls += 1
        if self.fail_from is not None and self.calls > self.fail_from:
            return MpcResult(success=False, status=self.status, message="injected", solve_time_s=0.0)
        return super().solve(inp)


def _v_ref(sc):
    return np.full(sc.acc.horizon_steps + 1, sc.road.speed_limit_mps)


def test_shifted_plan_then_braking():
    sig = fixed_signal(120.0, green_until_s=-1.0)  # red
    sc = scenario_with_signal(sig)
    mpc = FlakyMpc(sc, fail_from=10)
    ctrl = AccController(sc, mpc=mpc)
    tr = run(Maneuver("fail", 20.0, 15.0, signal=sig), controller=ctrl)
    assert tr.sources[:10] == ["mpc"] * 10
    assert tr.sources[10] == "shifted" and tr.statuses[10] == "solver_failed"
    first_brake = tr.sources.index("braking")
    assert all(s == "shifted" for s in tr.sources[10:first_brake])
    assert first_brake < 10 + sc.acc.horizon_steps  # the plan runs out at the latest
    assert mpc.forgets >= 1  # the warm start forgotten after the failure
    # the shifted plan applies exactly the stored torques
    assert tr.torque_nm[10] == pytest.approx(tr.results[9].predicted_torque_nm[1])


def test_inconsistent_plan_is_not_used():
    """A lead that suddenly appears changes the context: straight to braking."""
    sc = scenario_with_signal(None)
    mpc = FlakyMpc(sc, fail_from=5)
    ctrl = AccController(sc, mpc=mpc)
    tr = run(Maneuver("cut in on failure", 3.0, 15.0, lead=Lead(20.0, 10.0, appears_s=1.0)), controller=ctrl)
    assert tr.sources[5] == "braking"


@pytest.mark.parametrize("distance_m", [40.0, 80.0, 150.0])
def test_braking_profile_stops_before_red_line(distance_m):
    sig = fixed_signal(distance_m, green_until_s=-1.0)
    sc = scenario_with_signal(sig)
    ctrl = AccController(sc, mpc=FlakyMpc(sc, fail_from=0))
    tr = run(Maneuver("brake to line", 40.0, 15.0, signal=sig), controller=ctrl)
    assert set(tr.sources) == {"braking"}
    d_end = distance_m - tr.s_m[-1]
    assert tr.v_mps[-1] == 0.0
    assert d_end >= STOP_TOL_M, f"stopped {-d_end:.2f} m past the line"
    # it aims at acc.stop_margin_m before the line (measured 0.54-0.67 m): 1 m more is early
    assert d_end <= sc.acc.stop_margin_m + 1.0, f"stopped {d_end:.1f} m before the line (too early)"
    # the profile brakes at acc.brake_decel_mps2 (4) plus its closed-loop correction (measured 4.38)
    assert tr.a_mps2.min() >= -(sc.acc.brake_decel_mps2 + 0.5)


def test_braking_profile_keeps_d_min_behind_braking_lead():
    sc = scenario_with_signal(None)
    ctrl = AccController(sc, mpc=FlakyMpc(sc, fail_from=0))
    tr = run(Maneuver("lead brakes", 20.0, 15.0, lead=Lead(30.0, 15.0, lambda t: -6.0 if t > 1.0 else 0.0)),
             controller=ctrl)
    assert np.nanmin(tr.gap_m) >= sc.acc.d_min_m - 0.05


def test_late_solve_falls_back():
    sc = scenario_with_signal(None, max_solve_ms=1e-6)
    ctrl = AccController(sc)
    obs = Observation(t_s=0.0, s_m=0.0, v_mps=10.0, a_mps2=0.0, radar=None, spat=(), done=False)
    res = ctrl.step(obs, _v_ref(sc))
    assert not res.success and res.status == "late" and res.source == "braking"


@pytest.mark.parametrize("bad", [
    dict(v_mps=float("nan")), dict(v_mps=-1.0), dict(s_m=float("inf")),
    dict(radar=RadarTrack(gap_m=float("nan"), rel_speed_mps=0.0)),
    dict(radar=RadarTrack(gap_m=-2.0, rel_speed_mps=0.0)),
])
def test_bad_sensor_values_never_raise(bad):
    sc = scenario_with_signal(None)
    ctrl = AccController(sc)
    kw = dict(t_s=0.0, s_m=0.0, v_mps=10.0, a_mps2=0.0, radar=None, spat=(), done=False)
    kw.update(bad)
    res = ctrl.step(Observation(**kw), _v_ref(sc))
    assert res.status == "invalid_input" and res.source in ("shifted", "braking")
    assert np.isfinite(res.torque_nm) and res.torque_nm <= 0.0


def test_bad_reference_and_solver_exception_never_raise(monkeypatch):
    sc = scenario_with_signal(None)
    ctrl = AccController(sc)
    obs = Observation(t_s=0.0, s_m=0.0, v_mps=10.0, a_mps2=0.0, radar=None, spat=(), done=False)
    assert ctrl.step(obs, np.ones(3)).status == "invalid_input"

    def boom(_inp):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(ctrl.mpc, "solve", boom)
    res = ctrl.step(obs, _v_ref(sc))
    assert res.status == "error" and "exploded" in res.message and np.isfinite(res.torque_nm)


def test_fallback_logging_is_rate_limited(caplog):
    sig = fixed_signal(150.0, green_until_s=-1.0)
    sc = scenario_with_signal(sig)
    ctrl = AccController(sc, mpc=FlakyMpc(sc, fail_from=0))
    with caplog.at_level(logging.WARNING, logger="ecoacc.control.controller"):
        run(Maneuver("log", 20.0, 15.0, signal=sig), controller=ctrl)  # 100 failed steps
    lines = [r for r in caplog.records if "fallback" in r.getMessage()]
    assert 1 <= len(lines) <= 20.0 / sc.acc.log_period_s + 1


def test_a_shifted_plan_is_not_used_closer_than_d_min():
    """A lead 3.6 m ahead (d_min 3 m) closing at 2 m/s; the solver fails once the gap is below
    d_min: the braking profile takes over at once (a shifted comfort plan let the gap fall to
    2.62 m in a campaign run), and it brakes at least at acc.brake_decel_mps2."""
    from ecoacc.control.fallback import StoredPlan, shifted_plan_torque

    sc = scenario_with_signal(None)
    acc = sc.acc
    n = acc.horizon_steps
    v = np.full(n + 1, 14.0)
    plan = StoredPlan(0.0, np.full(n, -500.0), v, np.zeros(n + 1), np.full(n + 1, acc.d_min_m - 0.1),
                      (None, "none", True))
    kw = dict(t_s=0.2, dt_s=acc.dt_s, v_mps=14.0, d_tl_m=0.0, context=(None, "none", True), acc=acc)
    assert shifted_plan_torque(plan, gap_m=acc.d_min_m - 0.1, **kw) is None
    ok = StoredPlan(0.0, np.full(n, -500.0), v, np.zeros(n + 1), np.full(n + 1, 10.0), (None, "none", True))
    assert shifted_plan_torque(ok, gap_m=10.0, **kw) is not None  # a plan with room is still used


def test_a_shifted_plan_across_a_red_line_is_not_used():
    """Pinned campaign fix: with the light red now, a stored plan that passes the stop line in
    the coming step was made for a green that has not come (actuated timing running late); it
    is refused, while the same plan on a green is used as stored."""
    from ecoacc.control.fallback import StoredPlan, shifted_plan_torque

    sc = scenario_with_signal(None)
    acc = sc.acc
    n, dt = acc.horizon_steps, acc.dt_s
    v = np.full(n + 1, 5.0)
    d_tl = 1.6 - 5.0 * dt * np.arange(n + 1)  # at k = 1 (now) 0.6 m before the line, past it at k = 2
    plan = StoredPlan(0.0, np.full(n, 300.0), v, d_tl, np.full(n + 1, 50.0), (0, "go", False))
    kw = dict(t_s=dt, dt_s=dt, v_mps=5.0, d_tl_m=float(d_tl[1]), gap_m=None, context=(0, "go", False), acc=acc)
    assert d_tl[1] > 0.0 > d_tl[2]  # the coming step (from k = 1) crosses the line
    assert shifted_plan_torque(plan, red_now=True, **kw) is None
    used = shifted_plan_torque(plan, red_now=False, **kw)
    assert used is not None and used[0] == pytest.approx(300.0)
