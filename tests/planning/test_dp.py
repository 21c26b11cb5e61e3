"""Eco-driving DP (paper eq. 3-12): exactness, window handling, trade-off, re-solve, errors."""

from __future__ import annotations

import dataclasses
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


def tiny_scenario(arcadia: Scenario, *, window_s: tuple[float, float, float], dt_s: float,
                  move_stages_max: int = 1, energy_weight: float = 0.0, max_wait_s: float = 120.0) -> Scenario:
    """60 m road, 1 signal at 30 m, coarse speed grid: small enough to enumerate."""
    cycle, red, offset = window_s
    sig = SignalConfig(position_m=30.0, cycle_s=cycle, red_s=red, yellow_s=2.0, offset_s=offset,
                       queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))
    eco = EcoConfig(lam=20.0, reliability=0.0, ds_m=10.0, dv_mps=1.0, dt_s=dt_s, trade_off="lambda",
                    max_travel_time_s=60.0, min_speed_mps=1.0, final_speed_mps=4.0,
                    move_stages_max=move_stages_max, energy_weight=energy_weight, max_wait_s=max_wait_s,
                    crossing_hold_s=0.0)  # the windows of the program alone (the hold: test_dp_reference)
    road = RoadConfig(length_m=60.0, speed_limit_mps=6.0)
    return arcadia.replace(road=road, signals=(sig,), eco=eco)


def brute_force(sc: Scenario) -> tuple[float, tuple[float, ...] | None, float]:
    """Enumerate every trip of constant-acceleration moves; exact times, exact window check.

    A move goes one stage to any grid speed, or 2 .. ``move_stages_max`` stages to the next
    grid speed down or up without passing the stop line; each stage it passes is charged
    ``T^2 ds^2 + lambda dt^2 + energy_weight * max(T, 0) ds [kJ]``. The trip starts at rest and
    may first wait any time ``w`` in ``[0, eco.max_wait_s]`` (continuous), charged as a first
    stage ``w`` longer, ``lambda ((dt_1 + w)^2 - dt_1^2)``: for each trip and window the least
    such ``w`` that crosses inside it and arrives by the deadline. Independent of the DP code:
    the moves are rebuilt from the vehicle model. Returns the least cost, the speeds of that
    trip at every stage boundary after the start, and its wait.
    """
    eco, veh = sc.eco, sc.vehicle
    model = VehicleModel(veh)
    v = np.arange(0, int(sc.road.speed_limit_mps / eco.dv_mps + 1e-9) + 1) * eco.dv_mps
    s = np.arange(0.0, sc.road.length_m + 1e-9, eco.ds_m)
    n = len(s) - 1
    sig = sc.signals[0]
    sig_k = int(np.argmin(np.abs(s - sig.position_m)))
    windows = SignalForecast(sig).crossing_windows(-200, 200, eco.reliability, eco.yellow_margin_s,
                                                   sc.crossing_hold_s)  # as the planner's windows
    j_end = int(round(sc.final_speed_mps / eco.dv_mps))
    choices = [j for j in range(len(v)) if v[j] >= eco.min_speed_mps]

    def move(k: int, m: int, vi: float, vj: float):
        """(dt, cost, boundary speeds) of the constant-acceleration move, or None."""
        a = (vj**2 - vi**2) / (2 * (s[k + m] - s[k]))
        if not (veh.accel_min_mps2 <= a <= veh.accel_max_mps2):
            return None
        dt, cost, speeds, v0 = 0.0, 0.0, [], vi
        for b in range(k, k + m):
            ds = s[b + 1] - s[b]
            v1 = vj if b + 1 == k + m else math.sqrt(vi**2 + 2 * a * (s[b + 1] - s[k]))
            vm = 0.5 * (v0 + v1)
            f_res = model.resistance_force_n(vm) - model.drag_k * vm**2 + model.drag_k * 0.5 * (v0**2 + v1**2)
            torque = veh.wheel_radius_m * (veh.mass_kg * a + f_res)
            if not (veh.wheel_torque_min_nm <= torque <= float(model.torque_max_nm(max(v0, v1)))):
                return None
            dtb = 2 * ds / (v0 + v1)
            dt += dtb
            cost += (torque / NM_PER_KNM) ** 2 * ds**2 + eco.lam * dtb**2
            cost += eco.energy_weight * max(torque, 0.0) / veh.wheel_radius_m * ds / 1000.0
            speeds.append(v1)
            v0 = v1
        return dt, cost, speeds

    best: list = [math.inf, None, 0.0]

    def dfs(k: int, j: int, vi: float, t: float, cost: float, speeds: tuple[float, ...],
            t_line: float = math.nan, dt_1: float = math.nan) -> None:
        if k == n:
            if j != j_end:
                return
            for a0, b0 in windows:
                w = min(max(a0 - t_line, 0.0), eco.max_wait_s)  # the least wait that reaches the window
                if not (a0 <= t_line + w <= b0) or t + w > eco.max_travel_time_s:
                    continue
                c = cost + eco.lam * (w * w + 2.0 * w * dt_1)
                if c < best[0]:
                    best[0], best[1], best[2] = c, speeds, w
            return
        moves = [(1, jj) for jj in (choices if k + 1 < n else [j_end])]
        for m in range(2, eco.move_stages_max + 1):
            if k + m > n or k < sig_k < k + m:
                break
            for jj in (j - 1, j + 1):
                if jj in choices and (k + m < n or jj == j_end) and min(vi, v[jj]) >= eco.min_speed_mps:
                    moves.append((m, jj))
        for m, jj in moves:
            mv = move(k, m, vi, v[jj])
            if mv is None:
                continue
            dt, c, sp = mv
            # a one-stage move into the stop line: exact crossing time (before any wait)
            t_cross = t + dt if k < sig_k <= k + m else t_line
            dfs(k + m, jj, v[jj], t + dt, cost + c, (*speeds, *sp), t_cross, dt if k == 0 else dt_1)

    dfs(0, 0, 0.0, 0.0, 0.0, ())
    return best[0], best[1], best[2]


@pytest.mark.parametrize("max_wait_s", [0.0, 120.0])
@pytest.mark.parametrize(("window", "move_stages_max", "energy_weight"), [
    ((30.0, 20.0, 2.0), 1, 0.0), ((20.0, 12.0, 15.0), 1, 0.0), ((40.0, 30.0, 31.0), 1, 0.0),
    ((30.0, 20.0, 2.0), 4, 30.0), ((20.0, 12.0, 15.0), 3, 0.0), ((40.0, 30.0, 31.0), 4, 100.0),
])
def test_dp_equals_brute_force_on_a_tiny_grid(arcadia, window, move_stages_max, energy_weight, max_wait_s):
    sc = tiny_scenario(arcadia, window_s=window, dt_s=0.005, move_stages_max=move_stages_max,
                       energy_weight=energy_weight, max_wait_s=max_wait_s)
    best, speeds, wait = brute_force(sc)
    assert speeds is not None, "the tiny problem must be feasible"
    res = EcoPlanner(sc).solve()
    assert res.feasible, res.message
    realised = res.torque_cost + sc.eco.lam * res.time_cost_s2 + energy_weight * res.wheel_energy_kwh * 3600.0
    # the DP re-simulated plan is a feasible trip, so it cannot beat the enumeration (whose wait
    # is continuous, the DP's a multiple of its time step); with a 5 ms time grid it must match
    # it to 0.1 %
    assert realised >= best * (1 - 1e-9)
    assert realised == pytest.approx(best, rel=1e-3)
    tr = res.trajectory
    waited = len(tr.s_m) > 1 and tr.s_m[1] == tr.s_m[0]  # a wait: a second point at the start
    assert (tr.t_s[1] - tr.t_s[0] if waited else 0.0) == pytest.approx(wait, abs=2 * sc.eco.dt_s)
    np.testing.assert_allclose(tr.v_mps[1 + int(waited):], speeds, atol=1e-9)
    # the value function at the start agrees with the optimum up to the interpolation of the
    # penalty kinks at the window edges (at most penalty * dt / 4 per kink)
    assert res.cost == pytest.approx(best, rel=5e-2)


def test_moves_over_several_stages_are_used_and_cut_braking(arcadia):
    """On a 2 % descent a plan that can only move stage by stage holds its speed by braking;
    with moves over several stages it rolls (lower wheel energy, and still every window)."""
    from ecoacc.config.scenario import GradeProfile

    road = RoadConfig(length_m=1500.0, speed_limit_mps=14.0,
                      grade=GradeProfile(positions_m=(200.0, 1300.0), grade_percent=(-2.0, 0.0)))
    base = arcadia.replace(road=road, signals=arcadia.signals[:2])
    energies = {}
    for m in (1, 4):
        res = EcoPlanner(base.with_eco(move_stages_max=m, trade_off="lambda", energy_weight=0.0)).solve()
        assert res.feasible, res.message
        energies[m] = res.wheel_energy_kwh
        if m == 4:  # some boundary speed is off the grid: a move over several stages was taken
            off = np.abs(res.trajectory.v_mps / 0.2 - np.round(res.trajectory.v_mps / 0.2))
            assert off.max() > 1e-3
    assert energies[4] < energies[1] * 0.97, energies


def test_windows_are_not_eroded_by_interpolation(arcadia):
    """A 3 s green window that the plan can only just reach stays usable at dt = 0.5 s and ds = 5 m."""
    # signal with a 3 s green at 300 m; the only green before the deadline that avoids a long crawl
    sig = SignalConfig(position_m=300.0, cycle_s=60.0, red_s=53.0, yellow_s=4.0, offset_s=31.3,
                       queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))
    for ds, dt in ((10.0, 0.5), (5.0, 0.5), (10.0, 0.25)):
        # yellow_margin_s = yellow_s: no part of the yellow is usable, the window is the green alone
        eco = dataclasses.replace(arcadia.eco, ds_m=ds, dt_s=dt, reliability=0.0, max_travel_time_s=120.0,
                                  yellow_margin_s=4.0, crossing_hold_s=0.0)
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
@pytest.mark.parametrize("seed", range(6))
def test_default_time_grid_does_not_miss_tight_windows(arcadia, seed):
    """Default dt (0.25 s) against a 0.1 s grid on random signal settings of this corridor
    (6 of them here; 3.5 s each).

    Measured on 20 seeds: cost within 1 % in 19, 2.7 % in one; energy within 1.1 %. (At dt 0.5 s
    with a large fixed penalty the same check lost up to 90 % in cost: window-edge bias.)
    """
    sc = random_corridor(arcadia, 100 + seed)
    fine_planner = EcoPlanner(sc, dt_s=0.1)
    fine = fine_planner.solve()
    dflt_planner = EcoPlanner(sc)
    dflt = dflt_planner.solve()
    assert fine.feasible and dflt.feasible
    # the whole stage cost (eq. 4 and the energy term) of each re-simulated plan
    j_fine = fine_planner._realised(fine)
    j_dflt = dflt_planner._realised(dflt)
    assert j_dflt <= j_fine * 1.03
    assert dflt.wheel_energy_kwh == pytest.approx(fine.wheel_energy_kwh, rel=0.02)


def test_lambda_trade_off_is_monotone(arcadia):
    """Parametric optimality: the time term falls and the torque term rises with lambda."""
    lams = [1.0, 20.0, 50.0, 300.0, 1000.0]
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
    # a fresh planner with the same time budget's deadline (a fresh one would set its own from
    # this state) must find the same plan
    fresh_planner = EcoPlanner(arcadia)
    fresh_planner._budget_deadline_s = planner._budget_deadline_s
    fresh_planner._budget_earliest_s = planner._budget_earliest_s
    fresh_planner._budget_trip_s = planner._budget_trip_s
    fresh = fresh_planner.solve(state, fcs)
    assert fresh.deadline_s == again.deadline_s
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


def test_energy_term_never_raises_the_planned_energy(arcadia):
    """Exchange argument: x0 minimises J0 (eq. 4), x1 minimises J0 + w E. Then
    J0(x1) + w E(x1) <= J0(x0) + w E(x0) and J0(x0) <= J0(x1), so E(x1) <= E(x0) and J0(x0) <= J0(x1);
    on a descent followed by an ascent the energy term must lower the plan's wheel energy."""
    from ecoacc.config.scenario import GradeProfile

    road = RoadConfig(length_m=1500.0, speed_limit_mps=14.0,
                      grade=GradeProfile(positions_m=(200.0, 700.0, 1300.0), grade_percent=(-3.0, 2.0, 0.0)))
    base = arcadia.replace(road=road, signals=arcadia.signals[:2]).with_eco(trade_off="lambda", lam=20.0)
    plans = {}
    for w in (0.0, 30.0):
        planner = EcoPlanner(base.with_eco(energy_weight=w))
        res = planner.solve()
        assert res.feasible, res.message
        plans[w] = (res.torque_cost + base.eco.lam * res.time_cost_s2, res.wheel_energy_kwh)
    (j0_x0, e_x0), (j0_x1, e_x1) = plans[0.0], plans[30.0]
    # tolerance: the DP's time interpolation (each plan is optimal to about 0.1 %)
    assert e_x1 <= e_x0 * (1 + 1e-3)
    assert j0_x0 <= j0_x1 * (1 + 1e-3)
    assert e_x1 < e_x0 * 0.99, (e_x0, e_x1)  # and it does lower it here, by more than 1 %
