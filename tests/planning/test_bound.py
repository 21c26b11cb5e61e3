"""The clairvoyant energy bound: brute force, physics, signals, the curve, convergence, the planner.

Each test states the fact it checks and its tolerance. The bound is an oracle for the planner,
so these tests check it against independent references: an enumeration of every trip on a tiny
road, closed-form energies, and (the planner allowed to be worse only) the planner itself.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ecoacc.config.scenario import EcoConfig, GradeProfile, RoadConfig, Scenario, SignalConfig, load_scenario
from ecoacc.errors import ConfigError
from ecoacc.models.signals import Phase, SignalTimeline
from ecoacc.planning.bound import (
    DEFAULT_GRIDS,
    MOVE_STAGES_MAX,
    BoundGrid,
    clairvoyant_bound,
    clairvoyant_curve,
)
from ecoacc.units import GRAVITY_MPS2, J_PER_KWH

EXACT_REL = 1e-9  # [-] same physics, same trips: agreement up to float rounding
GRID_TOL = 0.005  # [-] measured grid error on arcadia at 262 s and 300 s: 0.02-0.03 %
ORACLE_TOL = 0.005  # [-] bound <= planner x (1 + this); measured ratio 0.998


@pytest.fixture(scope="module")
def arcadia() -> Scenario:
    return load_scenario("arcadia")


@pytest.fixture(scope="module")
def arcadia_curve(arcadia):
    return clairvoyant_curve(arcadia, grid=BoundGrid())


def corridor(base: Scenario, *, length_m: float, limit_mps: float, signals=(), grade=None,
             max_travel_time_s: float, final_speed_mps: float | None = None, vehicle=None) -> Scenario:
    road = RoadConfig(length_m=length_m, speed_limit_mps=limit_mps, grade=grade)
    eco = EcoConfig(max_travel_time_s=max_travel_time_s, min_speed_mps=0.1, final_speed_mps=final_speed_mps)
    return base.replace(road=road, signals=tuple(signals), eco=eco, vehicle=vehicle or base.vehicle)


# -- 1. brute force ---------------------------------------------------------------------------
def _move(sc: Scenario, s: np.ndarray, k: int, m: int, vi: float, vj: float):
    """(time, positive work) of constant acceleration vi -> vj over boundaries k .. k+m, or None.

    Written from the vehicle parameters, not from the module: per stage, rolling at the exact
    space mean of v and aero at the space mean of v^2 under constant acceleration.
    """
    veh = sc.vehicle
    dist = s[k + m] - s[k]
    a = (vj * vj - vi * vi) / (2 * dist)
    if not (veh.accel_min_mps2 - 1e-9 <= a <= veh.accel_max_mps2 + 1e-9):
        return None
    drag_k = 0.5 * veh.air_density_kgpm3 * veh.frontal_area_m2 * veh.drag_coef
    energy = 0.0
    for q in range(k, k + m):
        u0 = math.sqrt(max(vi * vi + 2 * a * (s[q] - s[k]), 0.0))
        u1 = math.sqrt(max(vi * vi + 2 * a * (s[q + 1] - s[k]), 0.0))
        v_mean = 2 / 3 * (u0 * u0 + u0 * u1 + u1 * u1) / (u0 + u1)
        th = sc.road.grade_rad_at(0.5 * (s[q] + s[q + 1]))
        force = (veh.mass_kg * a + drag_k * 0.5 * (u0 * u0 + u1 * u1) + veh.mass_kg * GRAVITY_MPS2
                 * (math.cos(th) * (veh.rolling_coef + veh.rolling_coef_speed_spm * v_mean) + math.sin(th)))
        torque = force * veh.wheel_radius_m
        t_max = min(veh.wheel_torque_max_nm, veh.power_max_w * veh.wheel_radius_m / max(u0, u1, 1e-3))
        if not (veh.wheel_torque_min_nm - 1e-6 <= torque <= t_max + 1e-6):
            return None
        energy += max(force, 0.0) * (s[q + 1] - s[q])
    return 2 * dist / (vi + vj), energy


def brute_force_front(sc: Scenario, ds_m: float, dv_mps: float) -> list[tuple[float, float]]:
    """Every trip of the bound's move set (one stage to any grid speed; 2..M stages to the next
    speed up or down, never through a stop line), enumerated; legal ones (not red at the line
    by SignalTimeline.phase_at, terminal speed reached); their (arrival, energy) Pareto front."""
    s = np.arange(0.0, sc.road.length_m + 1e-9, ds_m)
    n = len(s) - 1
    v = np.arange(0.0, sc.road.speed_limit_mps + 1e-9, dv_mps)
    lines = {int(round(sg.position_m / ds_m)): SignalTimeline(sg) for sg in sc.signals}
    j_end = int(round(sc.final_speed_mps / dv_mps))
    trips = []

    def walk(k: int, i: int, t: float, e: float) -> None:
        if k in lines and lines[k].phase_at(t) == Phase.RED:
            return
        if k == n:
            if i == j_end:
                trips.append((t, e))
            return
        options = [(1, j) for j in range(1, len(v))]
        options += [(m, i + d) for m in range(2, MOVE_STAGES_MAX + 1) for d in (-1, 1)
                    if k + m <= n and 1 <= i + d < len(v) and not any(q in lines for q in range(k + 1, k + m))]
        for m, j in options:
            if k + m == n and j != j_end:
                continue
            r = _move(sc, s, k, m, v[i], v[j])
            if r is not None and t + r[0] <= sc.eco.max_travel_time_s:
                walk(k + m, j, t + r[0], e + r[1])

    walk(0, 0, 0.0, 0.0)
    front, best = [], math.inf
    for t, e in sorted(trips):
        if e < best:
            front.append((t, e))
            best = e
    return front


def test_bound_equals_brute_force_on_a_tiny_road(arcadia):
    """80 m, 4 stages, a signal at 40 m (red [20, 30) s of each 30 s cycle), grades 2 % up to 1 %
    down, speeds 0.5 m/s apart: E*(T) of the bound and of the enumeration agree at every point
    of either curve (1 ms buckets: no two useful trips share one; tolerance: float rounding)."""
    sig = SignalConfig(position_m=40.0, cycle_s=30.0, red_s=10.0, yellow_s=2.0, offset_s=0.0)
    grade = GradeProfile(positions_m=(0.0, 80.0), grade_percent=(2.0, -1.0))
    sc = corridor(arcadia, length_m=80.0, limit_mps=4.0, signals=[sig], grade=grade, max_travel_time_s=60.0)
    grid = BoundGrid(ds_m=20.0, dv_mps=0.5, dt_s=1e-3)
    front = brute_force_front(sc, grid.ds_m, grid.dv_mps)
    curve = clairvoyant_curve(sc, grid=grid, horizon_s=60.0)
    assert len(front) >= 10  # a real trade-off, not a single trip

    def brute(t: float) -> float:
        return min((e for tf, e in front if tf <= t), default=math.inf)

    for t, e in front:
        assert curve.energy_kwh_by(t) * J_PER_KWH == pytest.approx(e, rel=EXACT_REL), t
    for t, e in zip(curve.arrival_s, curve.energy_kwh * J_PER_KWH, strict=True):
        assert brute(t) == pytest.approx(e, rel=EXACT_REL), t
    assert curve.fastest_arrival_s == pytest.approx(front[0][0], rel=EXACT_REL)
    assert curve.energy_kwh_by(front[0][0] - 1e-6) == math.inf  # before the fastest trip: none
    # the crossing at the red end (t = 30 s exactly) is legal, as SignalTimeline.phase_at says
    trip = curve.trajectory_by(45.0)
    assert trip.t_s[2] == 30.0 and SignalTimeline(sig).phase_at(30.0) == Phase.GREEN


# -- 2. physics ---------------------------------------------------------------------------------
def test_without_losses_the_bound_is_the_kinetic_energy(arcadia):
    """Flat, no signals, no rolling, drag ~ 0 (C_d = 1e-9): any trip that never brakes spends
    exactly m v_end^2 / 2 and none spends less, so the whole curve is that value (1e-9)."""
    veh = dataclasses.replace(arcadia.vehicle, rolling_coef=0.0, drag_coef=1e-9)
    sc = corridor(arcadia, length_m=300.0, limit_mps=10.0, max_travel_time_s=200.0, vehicle=veh)
    curve = clairvoyant_curve(sc, grid=BoundGrid(ds_m=10.0, dv_mps=0.5, dt_s=0.25))
    ke = 0.5 * veh.mass_kg * 10.0**2
    np.testing.assert_allclose(curve.energy_kwh * J_PER_KWH, ke, rtol=1e-6)
    assert curve.energy_kwh_by(150.0) * J_PER_KWH == pytest.approx(ke, rel=1e-6)


def test_rolling_and_aero_bound_the_energy_from_below(arcadia):
    """sum max(F, 0) ds >= sum F ds = m v^2/2 + m g C_r L + aero work, and the aero work of a trip
    of duration T is >= k L^3 / T^2 (Hoelder): each curve point obeys it; with drag ~ 0 the
    optimum (never brake) attains m v^2/2 + m g C_r L exactly, coasting allowed or not."""
    veh = arcadia.vehicle
    sc = corridor(arcadia, length_m=300.0, limit_mps=10.0, max_travel_time_s=200.0)
    curve = clairvoyant_curve(sc, grid=BoundGrid(ds_m=10.0, dv_mps=0.5, dt_s=0.25))
    drag_k = 0.5 * veh.air_density_kgpm3 * veh.frontal_area_m2 * veh.drag_coef
    base = 0.5 * veh.mass_kg * 10.0**2 + veh.mass_kg * GRAVITY_MPS2 * veh.rolling_coef * 300.0
    lower = base + drag_k * 300.0**3 / curve.arrival_s**2
    assert np.all(curve.energy_kwh * J_PER_KWH >= lower * (1 - EXACT_REL))
    assert len(curve.arrival_s) > 10  # later is cheaper: a real front
    no_drag = sc.replace(vehicle=dataclasses.replace(veh, drag_coef=1e-9))
    flat = clairvoyant_curve(no_drag, grid=BoundGrid(ds_m=10.0, dv_mps=0.5, dt_s=0.25))
    np.testing.assert_allclose(flat.energy_kwh * J_PER_KWH, base, rtol=1e-6)


def test_a_terminal_speed_below_the_limit_is_reported_both_ways(arcadia):
    """v_end = 5 m/s under a 10 m/s limit: raw energy m 5^2/2 (lossless car), comparable figure
    + m (10^2 - 5^2)/2, as the simulator's wheel_energy_kwh_at_equal_final_speed adds."""
    veh = dataclasses.replace(arcadia.vehicle, rolling_coef=0.0, drag_coef=1e-9)
    sc = corridor(arcadia, length_m=300.0, limit_mps=10.0, max_travel_time_s=200.0, vehicle=veh,
                  final_speed_mps=5.0)
    grid = BoundGrid(ds_m=10.0, dv_mps=0.5, dt_s=0.25)
    res = clairvoyant_bound(sc, 150.0, grids=(grid,))
    missing = 0.5 * veh.mass_kg * (10.0**2 - 5.0**2) / J_PER_KWH
    assert res.final_speed_mps == 5.0
    assert res.energy_kwh == pytest.approx(0.5 * veh.mass_kg * 25.0 / J_PER_KWH, rel=1e-6)
    assert res.missing_kinetic_kwh == pytest.approx(missing, rel=EXACT_REL)
    assert res.energy_kwh_at_equal_final_speed == pytest.approx(res.energy_kwh + missing, rel=EXACT_REL)
    assert math.isnan(res.grid_error)  # one grid: no grid error


# -- 3. signals ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def blocked(arcadia):
    """400 m at 12 m/s; a signal at 200 m whose red covers the fastest free trip's crossing."""
    grid = BoundGrid(ds_m=10.0, dv_mps=0.25, dt_s=0.1)
    free = corridor(arcadia, length_m=400.0, limit_mps=12.0, max_travel_time_s=120.0)
    free_curve = clairvoyant_curve(free, grid=grid)
    fast = free_curve.trajectory_by(free_curve.fastest_arrival_s)
    t_cross = float(np.interp(200.0, fast.s_m, fast.t_s))
    # cycle 60 s: green 37 s, yellow 3 s, red 20 s from t_cross - 3 s
    sig = SignalConfig(position_m=200.0, cycle_s=60.0, red_s=20.0, yellow_s=3.0, offset_s=t_cross - 43.0)
    red = free.replace(signals=(sig,))
    return grid, free_curve, red, clairvoyant_curve(red, grid=grid), sig


def test_a_red_forces_more_energy_or_a_later_arrival(blocked):
    """The red delays the fastest trip by more than 1 s, and no arrival time gets cheaper than
    without the signal (tolerance 0.1 %: bucket artefacts), and before the red-free fastest
    arrival + 2 s there is no trip at all."""
    _, free_curve, _, red_curve, _ = blocked
    assert red_curve.fastest_arrival_s > free_curve.fastest_arrival_s + 1.0
    for t, e in zip(red_curve.arrival_s, red_curve.energy_kwh, strict=True):
        assert e >= free_curve.energy_kwh_by(t) * (1 - 1e-3)
    assert red_curve.energy_kwh_by(free_curve.fastest_arrival_s + 2.0) == math.inf


@pytest.mark.parametrize("slack_s", [0.0, 5.0, 30.0])
def test_the_optimal_trip_crosses_on_green_or_yellow_by_the_deadline(blocked, slack_s):
    """The rebuilt trip: not red at the stop line (SignalTimeline.phase_at at its exact time),
    arrival <= T, its energy and arrival are the curve's (exact), speeds within [dv, limit]."""
    grid, _, red, red_curve, sig = blocked
    deadline = red_curve.fastest_arrival_s + slack_s
    trip = red_curve.trajectory_by(deadline)
    line = np.flatnonzero(np.isclose(trip.s_m, sig.position_m))
    assert len(line) == 1  # moves never pass through a stop line: it is a point of the trip
    assert SignalTimeline(sig).phase_at(float(trip.t_s[line[0]])) != Phase.RED
    assert trip.arrival_s <= deadline
    assert trip.energy_kwh == red_curve.energy_kwh_by(deadline)
    assert trip.s_m[-1] == red.road.length_m and trip.v_mps[-1] == red.final_speed_mps
    assert np.all(trip.v_mps[1:] >= grid.dv_mps - 1e-12) and np.all(trip.v_mps <= 12.0 + 1e-12)


def test_red_windows_of_a_realised_timeline_are_obeyed(blocked):
    """Passing the program's red intervals gives the same curve (exact); a realised timeline
    whose red is 10 s longer is obeyed by the trip it yields, and delays the fastest arrival."""
    grid, _, red, red_curve, sig = blocked
    horizon = red.eco.max_travel_time_s + 10.0
    same = clairvoyant_curve(red, grid=grid, red_windows=[SignalTimeline(sig).red_windows(0.0, horizon)])
    np.testing.assert_array_equal(same.energy_kwh, red_curve.energy_kwh)
    adaptive = dataclasses.replace(sig, adaptive=True)
    realised = SignalTimeline(adaptive, dict.fromkeys(range(-3, 5), 10.0))  # every red 10 s longer
    longer = clairvoyant_curve(red, grid=grid, red_windows=[realised.red_windows(0.0, horizon)])
    assert longer.fastest_arrival_s > red_curve.fastest_arrival_s
    trip = longer.trajectory_by(longer.fastest_arrival_s + 10.0)
    t_line = float(trip.t_s[np.flatnonzero(np.isclose(trip.s_m, sig.position_m))[0]])
    assert realised.phase_at(t_line) != Phase.RED


# -- 4. the curve, infeasible arrivals, bad input ----------------------------------------------
def test_the_curve_is_a_pareto_front(arcadia_curve):
    """Arrivals strictly increase, energies strictly decrease, E*(T) is non-increasing in T."""
    c = arcadia_curve
    assert np.all(np.diff(c.arrival_s) > 0) and np.all(np.diff(c.energy_kwh) < 0)
    e = [c.energy_kwh_by(t) for t in np.linspace(c.fastest_arrival_s, c.horizon_s, 200)]
    assert np.all(np.diff(e) <= 0)


def test_an_arrival_before_the_fastest_is_infeasible_not_an_error(blocked):
    grid, _, red, red_curve, _ = blocked
    res = clairvoyant_bound(red, red_curve.fastest_arrival_s - 1.0, grids=(grid,))
    assert res.status == "infeasible" and not res.success
    assert res.energy_kwh == math.inf
    assert f"{red_curve.fastest_arrival_s:.1f} s" in res.message
    assert res.fastest_arrival_s == red_curve.fastest_arrival_s


@pytest.mark.parametrize("arrival", [0.0, -1.0, math.nan, math.inf, True, "300"])
def test_bad_arrival_is_a_config_error(blocked, arrival):
    _, _, red, _, _ = blocked
    with pytest.raises(ConfigError, match="arrival_s"):
        clairvoyant_bound(red, arrival, grids=(BoundGrid(),))


@pytest.mark.parametrize(("field", "value"), [("ds_m", 0.0), ("dv_mps", -0.1), ("dt_s", math.nan), ("ds_m", 101.0)])
def test_bad_grid_is_a_config_error(field, value):
    with pytest.raises(ConfigError, match=field):
        BoundGrid(**{field: value})


def test_bad_red_windows_are_a_config_error(blocked):
    grid, _, red, _, _ = blocked
    with pytest.raises(ConfigError, match="red_windows"):
        clairvoyant_curve(red, grid=grid, red_windows=[])
    with pytest.raises(ConfigError, match=r"red_windows\[0\]"):
        clairvoyant_curve(red, grid=grid, red_windows=[[(10.0, 5.0)]])


# -- 5. convergence on arcadia -----------------------------------------------------------------
@pytest.mark.slow
def test_the_two_default_grids_agree_on_arcadia(arcadia):
    """ds 10 m / dv 0.2 m/s / dt 0.25 s against the finer default at 262 s and 300 s: within
    GRID_TOL (measured 0.02-0.03 %), fastest arrivals within 0.1 s. (One horizon, 410 s, for
    both arrivals: the second is read off the same curves.)"""
    res = clairvoyant_bound(arcadia, 262.0)
    assert res.success, res.message
    assert res.grids == DEFAULT_GRIDS
    assert res.grid_error < GRID_TOL
    assert abs(res.fastest_arrivals_s[0] - res.fastest_arrivals_s[1]) < 0.1
    coarse, fine = (c.energy_kwh_by(300.0) for c in res.curves)
    assert abs(fine - coarse) / fine < GRID_TOL


# -- 6. the planner is allowed to be worse only --------------------------------------------------
def test_the_planner_is_never_below_the_bound(arcadia, arcadia_curve):
    """At eta = 0 the planner's plan crosses in green (no queue margin) on the same grid, so it is
    a trip of the bound's problem: bound(T_plan) <= plan energy x (1 + ORACLE_TOL)."""
    from ecoacc.planning.dp import EcoPlanner

    plan = EcoPlanner(arcadia, reliability=0.0).solve()
    assert plan.feasible
    bound = arcadia_curve.energy_kwh_by(plan.travel_time_s)
    assert bound <= plan.wheel_energy_kwh * (1 + ORACLE_TOL), (bound, plan.wheel_energy_kwh)


def test_arcadia_trip_is_legal(arcadia, arcadia_curve):
    """The optimal trip by 300 s: every stop line outside red, arrival <= 300 s, accelerations
    within the vehicle's bounds, speed <= 15 m/s, the curve's energy."""
    trip = arcadia_curve.trajectory_by(300.0)
    assert trip.arrival_s <= 300.0 and trip.energy_kwh == arcadia_curve.energy_kwh_by(300.0)
    for sig in arcadia.signals:
        at = np.flatnonzero(np.isclose(trip.s_m, sig.position_m))
        assert len(at) == 1
        assert SignalTimeline(sig).phase_at(float(trip.t_s[at[0]])) != Phase.RED, sig.name
    a = np.diff(trip.v_mps**2) / (2 * np.diff(trip.s_m))
    veh = arcadia.vehicle
    assert np.all(a <= veh.accel_max_mps2 + 1e-9) and np.all(a >= veh.accel_min_mps2 - 1e-9)
    assert np.all(trip.v_mps <= 15.0 + 1e-12)
