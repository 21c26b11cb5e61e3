"""Eco-driving DP (paper eq. 3-12): exactness, window handling, trade-off, re-solve, errors."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from ecoacc.config.scenario import (
    EcoConfig,
    Pmf,
    RoadConfig,
    Scenario,
    SignalConfig,
    load_scenario,
)
from ecoacc.errors import ConfigError
from ecoacc.models.signals import SignalForecast, pmf_quantile
from ecoacc.models.vehicle import VehicleModel
from ecoacc.planning.dp import EcoPlanner, PlannerState
from ecoacc.units import NM_PER_KNM


@pytest.fixture(scope="module")
def arcadia() -> Scenario:
    return load_scenario("arcadia")


def random_corridor(base: Scenario, seed: int) -> Scenario:
    """Arcadia with seeded random offsets (the "random signal settings of this corridor")."""
    rng = np.random.default_rng(seed)
    sigs = tuple(
        dataclasses.replace(s, offset_s=float(rng.uniform(0.0, s.cycle_s))) for s in base.signals
    )
    return base.replace(signals=sigs)


def tiny_scenario(arcadia: Scenario, *, window_s: tuple[float, float, float], dt_s: float) -> Scenario:
    """60 m road, 1 signal at 30 m, coarse speed grid: small enough to enumerate."""
    cycle, red, offset = window_s
    sig = SignalConfig(position_m=30.0, cycle_s=cycle, red_s=red, yellow_s=2.0, offset_s=offset,
                       queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))
    eco = EcoConfig(lam=20.0, reliability=0.0, ds_m=10.0, dv_mps=1.0, dt_s=dt_s,
                    max_travel_time_s=60.0, min_speed_mps=1.0, final_speed_mps=4.0)
    road = RoadConfig(length_m=60.0, speed_limit_mps=6.0)
    return arcadia.replace(road=road, signals=(sig,), eco=eco)


def brute_force(sc: Scenario) -> tuple[float, tuple[int, ...] | None]:
    """Enumerate every sequence of next grid speeds; exact times, exact window check.

    Independent of the DP code: transitions are rebuilt from the vehicle model.
    """
    eco, veh = sc.eco, sc.vehicle
    model = VehicleModel(veh)
    v = np.arange(0, int(sc.road.speed_limit_mps / eco.dv_mps + 1e-9) + 1) * eco.dv_mps
    s = np.arange(0.0, sc.road.length_m + 1e-9, eco.ds_m)
    n = len(s) - 1
    sig = sc.signals[0]
    windows = SignalForecast(sig).crossing_windows(-200, 200, eco.reliability)
    best, best_seq = math.inf, None
    choices = [j for j in range(len(v)) if v[j] >= eco.min_speed_mps]
    for seq in itertools.product(choices, repeat=n - 1):
        seq = (*seq, int(round(sc.final_speed_mps / eco.dv_mps)))
        vi, t, cost, ok = 0.0, 0.0, 0.0, True
        for k, j in enumerate(seq):
            vj = v[j]
            ds = s[k + 1] - s[k]
            a = (vj**2 - vi**2) / (2 * ds)
            if not (veh.accel_min_mps2 <= a <= veh.accel_max_mps2):
                ok = False
                break
            f_res = model.resistance_force_n(0.5 * (vi + vj)) - model.drag_k * (0.5 * (vi + vj)) ** 2
            f_res += model.drag_k * 0.5 * (vi**2 + vj**2)
            torque = veh.wheel_radius_m * (veh.mass_kg * a + f_res)
            if not (veh.wheel_torque_min_nm <= torque <= float(model.torque_max_nm(max(vi, vj)))):
                ok = False
                break
            dt = 2 * ds / (vi + vj)
            t += dt
            cost += (torque / NM_PER_KNM) ** 2 * ds**2 + eco.lam * dt**2
            if abs(s[k + 1] - sig.position_m) < 1e-9 and not any(a0 <= t <= b0 for a0, b0 in windows):
                ok = False
                break
            vi = vj
        if ok and t <= eco.max_travel_time_s and cost < best:
            best, best_seq = cost, seq
    return best, best_seq


@pytest.mark.parametrize("window", [(30.0, 20.0, 2.0), (20.0, 12.0, 15.0), (40.0, 30.0, 31.0)])
def test_dp_equals_brute_force_on_a_tiny_grid(arcadia, window):
    sc = tiny_scenario(arcadia, window_s=window, dt_s=0.005)
    best, seq = brute_force(sc)
    assert seq is not None, "the tiny problem must be feasible"
    res = EcoPlanner(sc).solve()
    assert res.feasible, res.message
    realised = res.torque_cost + sc.eco.lam * res.time_cost_s2
    # the DP re-simulated plan is a feasible sequence, so it cannot beat the enumeration;
    # with a 5 ms time grid it must match it to 0.1 %
    assert realised >= best * (1 - 1e-9)
    assert realised == pytest.approx(best, rel=1e-3)
    v_plan = np.round(res.trajectory.v_mps[1:] / sc.eco.dv_mps).astype(int)
    assert tuple(v_plan) == seq
    # the value function at the start agrees with the optimum up to the interpolation of the
    # penalty kinks at the window edges (at most penalty * dt / 4 per kink)
    assert res.cost == pytest.approx(best, rel=5e-2)


def test_windows_are_not_eroded_by_interpolation(arcadia):
    """A 3 s green window that the plan can only just reach stays usable at dt = 0.5 s and ds = 5 m."""
    # signal with a 3 s green at 300 m; the only green before the deadline that avoids a long crawl
    sig = SignalConfig(position_m=300.0, cycle_s=60.0, red_s=53.0, yellow_s=4.0, offset_s=31.3,
                       queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))
    for ds, dt in ((10.0, 0.5), (5.0, 0.5), (10.0, 0.25)):
        # yellow_margin_s = yellow_s: no part of the yellow is usable, the window is the green alone
        eco = dataclasses.replace(arcadia.eco, ds_m=ds, dt_s=dt, reliability=0.0, max_travel_time_s=120.0,
                                  yellow_margin_s=4.0)
        sc = arcadia.replace(road=RoadConfig(length_m=600.0, speed_limit_mps=15.0), signals=(sig,), eco=eco)
        res = EcoPlanner(sc).solve()
        assert res.feasible, f"ds={ds} dt={dt}: {res.message}"
        (c,) = res.crossings
        assert c.window is not None and c.window[1] - c.window[0] == pytest.approx(3.0)


def test_fine_space_grid_keeps_arcadia_feasible(arcadia):
    """The prototype's pitfall: with huge-cost infeasibility, ds = 5 m made the route infeasible."""
    sc = arcadia.with_eco(ds_m=5.0)
    res = EcoPlanner(sc).solve()
    assert res.feasible, res.message
    assert all(c.window is not None for c in res.crossings)


@pytest.mark.parametrize("seed", range(6))
def test_windows_respected_at_the_largest_lambda(arcadia, seed):
    """The exact penalty dominates the value of time at lambda = 1000 (the largest allowed)."""
    sc = random_corridor(arcadia, seed)
    res = EcoPlanner(sc, lam=1000.0).solve()
    assert res.feasible, res.message
    for c in res.crossings:
        assert c.window is not None
        assert c.window[0] - 1e-6 <= c.time_s <= c.window[1] + 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8))
def test_default_time_grid_does_not_miss_tight_windows(arcadia, seed):
    """Default dt (0.25 s) against a 0.1 s grid on random signal settings of this corridor.

    Measured on 20 seeds: cost within 1 % in 19, 2.7 % in one; energy within 1.1 %. (At dt 0.5 s
    with a large fixed penalty the same check lost up to 90 % in cost: window-edge bias.)
    """
    sc = random_corridor(arcadia, 100 + seed)
    lam = sc.eco.lam
    fine = EcoPlanner(sc, dt_s=0.1).solve()
    dflt = EcoPlanner(sc).solve()
    assert fine.feasible and dflt.feasible
    j_fine = fine.torque_cost + lam * fine.time_cost_s2
    j_dflt = dflt.torque_cost + lam * dflt.time_cost_s2
    assert j_dflt <= j_fine * 1.03
    assert dflt.wheel_energy_kwh == pytest.approx(fine.wheel_energy_kwh, rel=0.02)


def test_lambda_trade_off_is_monotone(arcadia):
    """Parametric optimality: the time term falls and the torque term rises with lambda."""
    lams = [1.0, 5.0, 20.0, 50.0, 100.0, 300.0, 1000.0]
    res = [EcoPlanner(arcadia, lam=lam).solve() for lam in lams]
    assert all(r.feasible for r in res)
    time_terms = [r.time_cost_s2 for r in res]
    torque_terms = [r.torque_cost for r in res]
    tol = 1e-3  # relative: the DP optimum is exact up to the time-grid interpolation
    for a, b in zip(time_terms, time_terms[1:], strict=False):
        assert b <= a * (1 + tol)
    for a, b in zip(torque_terms, torque_terms[1:], strict=False):
        assert b >= a * (1 - tol)
    # on arcadia the physical quantities follow: travel time does not grow, energy does not fall
    times = [r.travel_time_s for r in res]
    energy = [r.wheel_energy_kwh for r in res]
    for a, b in zip(times, times[1:], strict=False):
        assert b <= a + 0.5
    for a, b in zip(energy, energy[1:], strict=False):
        assert b >= a - 0.002


def test_reliability_widens_the_margin_after_green_onset(arcadia):
    margins = {}
    for eta in (0.0, 0.5, 0.9, 0.99):
        res = EcoPlanner(arcadia, reliability=eta).solve()
        assert res.feasible, res.message
        for c in res.crossings:
            sig = arcadia.signals[c.signal_index]
            q = pmf_quantile(sig.queue_delay_s, eta)
            n = math.floor((c.time_s - sig.offset_s) / sig.cycle_s)
            onset = sig.offset_s + n * sig.cycle_s
            assert c.time_s - onset >= q - 1e-6, f"eta={eta}: crossed {c.time_s - onset:.2f} s after onset < q={q}"
        margins[eta] = [pmf_quantile(s.queue_delay_s, eta) for s in arcadia.signals]
    assert margins[0.0] <= margins[0.5] <= margins[0.9] <= margins[0.99]
    assert margins[0.99] > margins[0.0]


def test_impossible_deadline_is_reported_not_raised(arcadia):
    sc = arcadia.with_eco(max_travel_time_s=180.0)  # > 2600/15 = 173 s, but not with the signals
    res = EcoPlanner(sc).solve()
    assert not res.feasible
    assert res.status == "infeasible"
    kinds = {v.constraint for v in res.violations}
    assert kinds & {"deadline", "window"}
    assert "max_travel_time_s" in res.message or "window" in res.message


def test_plan_ends_at_the_terminal_speed(arcadia):
    res = EcoPlanner(arcadia).solve()
    assert res.trajectory.s_m[-1] == pytest.approx(arcadia.road.length_m)
    assert res.trajectory.v_mps[-1] == pytest.approx(arcadia.final_speed_mps)


def test_plan_respects_speed_acceleration_and_torque_bounds(arcadia):
    res = EcoPlanner(arcadia).solve()
    tr = res.trajectory
    veh = arcadia.vehicle
    assert np.all(tr.v_mps <= arcadia.road.speed_limit_mps + 1e-9)
    assert np.all(tr.v_mps[1:] >= arcadia.eco.min_speed_mps - 1e-9)
    a = np.diff(tr.v_mps**2) / (2 * np.diff(tr.s_m))
    assert np.all(a <= veh.accel_max_mps2 + 1e-9) and np.all(a >= veh.accel_min_mps2 - 1e-9)
    assert np.all(tr.wheel_torque_nm <= veh.wheel_torque_max_nm + 1e-6)
    assert np.all(tr.wheel_torque_nm >= veh.wheel_torque_min_nm - 1e-6)


def test_resolve_reuses_stages_beyond_the_changed_signal(arcadia):
    planner = EcoPlanner(arcadia)
    first = planner.solve()
    # mid-route state taken from the plan, then SPaT reveals a later green onset at the next signal
    i = int(np.searchsorted(first.trajectory.s_m, 400.0))
    state = PlannerState(float(first.trajectory.s_m[i]), float(first.trajectory.v_mps[i]),
                         float(first.trajectory.t_s[i]))
    nxt = next(k for k, s in enumerate(arcadia.signals) if s.position_m > state.s_m)
    sig = arcadia.signals[nxt]
    n = math.floor((state.t_s - sig.offset_s) / sig.cycle_s) + 1
    fcs = [SignalForecast(s) for s in arcadia.signals]
    fcs[nxt] = SignalForecast(sig, known_onsets_s=((n, sig.offset_s + n * sig.cycle_s + 3.0),))
    again = planner.solve(state, fcs)
    assert again.reused_stages > 0
    boundary = int(np.flatnonzero(planner.grid.signal_at == nxt)[0])
    assert again.computed_stages <= boundary - planner.grid.stage_of(state.s_m) + 1
    fresh = EcoPlanner(arcadia).solve(state, fcs)
    np.testing.assert_allclose(again.trajectory.v_mps, fresh.trajectory.v_mps, atol=1e-9)
    np.testing.assert_allclose(again.trajectory.t_s, fresh.trajectory.t_s, atol=1e-6)


def test_policy_queries_between_grid_points(arcadia):
    res = EcoPlanner(arcadia).solve()
    pol = res.policy
    veh = arcadia.vehicle
    for s, v, t in ((123.4, 7.31, 20.7), (500.0, 10.05, 55.2), (1000.1, 12.9, 90.0)):
        v_next, a, torque = pol.control(s, v, t)
        assert veh.accel_min_mps2 - 1e-9 <= a <= veh.accel_max_mps2 + 1e-9
        assert veh.wheel_torque_min_nm - 1e-6 <= torque <= veh.wheel_torque_max_nm + 1e-6
        assert math.isfinite(pol.value(s, v, t))
    ref = pol.reference(0.0, 0.0, 0.0, 0.2, 40)
    assert ref.shape == (41,)
    assert ref[0] == 0.0 and np.all(np.diff(ref) <= veh.accel_max_mps2 * 0.2 + 1e-9)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"lam": -1.0}, "lambda"), ({"reliability": 1.5}, "reliability"), ({"dt_s": 0.0}, "dt_s")],
)
def test_bad_planner_options_name_the_field(arcadia, kwargs, field):
    with pytest.raises(ConfigError, match=field):
        EcoPlanner(arcadia, **kwargs)


def test_bad_state_is_a_config_error(arcadia):
    planner = EcoPlanner(arcadia)
    with pytest.raises(ConfigError, match="state.v_mps"):
        planner.solve(PlannerState(0.0, float("nan"), 0.0))
    with pytest.raises(ConfigError, match="state.s_m"):
        planner.solve(PlannerState(3000.0, 1.0, 0.0))


def test_policy_never_asks_to_stop_just_before_the_road_end(arcadia):
    """Held up 3.3 m before the end at rest (the terminal speed is out of reach there), the
    reference still moves the ego on (a SUMO trip once stood at 2596.7 m until the time limit)."""
    pol = EcoPlanner(arcadia).solve().policy
    for s, v in ((2596.7, 0.0), (2599.5, 0.5), (2590.0, 0.0)):
        ref = pol.reference(s, v, 300.0, 0.2, 40)
        assert ref[5] > v + 0.5, (s, v, ref[:6])
        v_next, a, _ = pol.control(s, v, 300.0)
        assert a > 0.0
