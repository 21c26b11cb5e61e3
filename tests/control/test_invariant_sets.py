"""Robust control invariance of the terminal sets C_TL and C_f (sampled, independent of the certificate)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import linprog

from ecoacc.config.scenario import load_scenario
from ecoacc.control.invariant_sets import build_sets
from ecoacc.errors import ConfigError
from ecoacc.models.vehicle import VehicleModel
from ecoacc.units import GRAVITY_MPS2

V_MAX = 15.0  # [m/s] arcadia speed limit
N_SAMPLES = 1500
MEMBER_TOL = 1e-7  # [m] membership tolerance of the successor


@pytest.fixture(scope="module")
def sets():
    sc = load_scenario("arcadia")
    stop, front = build_sets(sc.vehicle, sc.acc, V_MAX)
    return sc, stop, front


def _torque_exists(sc, successors) -> bool:
    """Is there a wheel torque within the limits with every successor inside its polytope?

    ``successors(u) -> [(polytope, (d+, v+)), ...]`` is affine in the net acceleration
    ``u = T/(m R) - g C_r``; the question is a 1-D LP, solved by scipy (independently of the
    interval certificate in the module).
    """
    c = sc.vehicle
    veh = VehicleModel(c)
    mr = c.mass_kg * c.wheel_radius_m
    roll = GRAVITY_MPS2 * c.rolling_coef
    lo = c.wheel_torque_min_nm / mr - roll
    hi = float(veh.torque_max_nm(V_MAX)) / mr - roll
    A, b = [], []
    for (poly, x0), (_, x1) in zip(successors(0.0), successors(1.0), strict=True):
        x0, g = np.asarray(x0, float), np.asarray(x1, float) - np.asarray(x0, float)
        A.extend(poly.H @ g)
        b.extend(poly.h - poly.H @ x0 + MEMBER_TOL)
    res = linprog([0.0], A_ub=np.array(A)[:, None], b_ub=np.array(b), bounds=[(lo, hi)], method="highs")
    return res.status == 0


def test_stop_set_is_robust_invariant(sets):
    sc, stop, _ = sets
    rng = np.random.default_rng(0)
    v = rng.uniform(0.0, V_MAX, N_SAMPLES)
    v[:20] = np.linspace(0.0, V_MAX, 20)
    d = stop.stopping_distance_m(v) + np.where(np.arange(N_SAMPLES) < 200, 0.0, rng.uniform(0, 40, N_SAMPLES))
    assert np.all(stop.polytope.contains(np.column_stack([d, v])))
    model = stop.model

    for di, vi in zip(d, v, strict=True):
        def succ(u, di=di, vi=vi):
            return [(stop.polytope, model.successor(di, vi, u, th)) for th in model.theta_vertices]

        assert _torque_exists(sc, succ), f"no admissible torque keeps ({di:.3f} m, {vi:.3f} m/s) in C_TL"


def test_stop_set_rejects_unstoppable_state(sets):
    sc, stop, _ = sets
    plant = VehicleModel(sc.vehicle)
    v0 = 12.0
    d0 = 0.8 * v0**2 / (2.0 * -plant.max_decel_mps2)  # closer than the full-brake stopping distance
    assert not stop.polytope.contains(np.array([d0, v0]))
    # the plant cannot stop before the line from there even with full braking
    s, v = 0.0, v0
    while v > 0.0:
        ds, v, _ = plant.step(v, sc.vehicle.wheel_torque_min_nm, sc.acc.dt_s)
        s += ds
    assert s > d0


def test_stop_set_inside_physical_stopping_region(sets):
    """Every state of C_TL can stop before the line in the plant with the set's braking."""
    sc, stop, _ = sets
    plant = VehicleModel(sc.vehicle)
    for v0 in np.linspace(0.5, V_MAX, 15):
        d0 = float(stop.stopping_distance_m(v0))
        s, v = 0.0, v0
        torque = float(plant.torque_for_accel_nm(-sc.acc.terminal_decel_mps2, 0.0))
        while v > 0.0:
            ds, v, _ = plant.step(v, torque, sc.acc.dt_s)
            s += ds
        assert s <= d0 + 1e-9, f"from {v0:.2f} m/s braking at the design deceleration overruns C_TL"


def test_front_set_is_robust_invariant_against_lead_braking(sets):
    sc, stop, front = sets
    a_lead = sc.acc.lead_decel_max_mps2
    lead_accels = (-a_lead, 0.0, 2.0)  # vertices of the lead's behaviour (+ a neutral one)
    rng = np.random.default_rng(1)
    model = stop.model
    ts = sc.acc.dt_s
    for _ in range(600):
        v = rng.uniform(0.0, V_MAX)
        vl = rng.uniform(0.0, V_MAX)
        poly = front.polytope(vl)
        d_low = max(sc.acc.d_min_m, float(stop.stopping_distance_m(v)) + front.offset_m(vl))
        d = d_low + (0.0 if rng.random() < 0.3 else rng.uniform(0.0, 30.0))
        assert poly.contains(np.array([d, v]))

        def succ(u, d=d, v=v, vl=vl):
            out = []
            for theta in model.theta_vertices:
                _, vn = model.successor(0.0, v, u, theta)
                ego_travel = 0.5 * ts * (v + vn)
                for al in lead_accels:
                    vln = max(vl + al * ts, 0.0)
                    lead_travel = 0.5 * ts * (vl + vln) if vl + al * ts >= 0 else vl * vl / (2 * -al)
                    out.append((front.polytope(vln), (d + lead_travel - ego_travel, vn)))
            return out

        assert _torque_exists(sc, succ), f"no torque keeps (d_f={d:.2f}, v={v:.2f}, v_L={vl:.2f}) in C_f"


def test_front_set_rejects_state_too_close(sets):
    _, stop, front = sets
    assert not front.polytope(10.0).contains(np.array([2.0, 0.0]))  # inside d_min
    # lead stopped, ego at 10 m/s, 6 m behind: cannot stop d_min behind it
    assert not front.polytope(0.0).contains(np.array([6.0, 10.0]))


def test_design_deceleration_beyond_brakes_is_a_config_error():
    sc = load_scenario("arcadia")
    bad = dataclasses.replace(sc.acc, terminal_decel_mps2=7.5)
    with pytest.raises(ConfigError, match="terminal_decel_mps2"):
        build_sets(sc.vehicle, bad, V_MAX)


def test_a_steep_downhill_derates_the_design_deceleration_and_stays_invariant():
    """30 m/s and -10 % grade: gravity eats part of the brake reserve, so the configured 5 m/s^2
    cannot be certified; the sets use a lower design deceleration (not below half of it), and
    braking at the downhill brake limit keeps sampled states inside C_TL for both drag vertices."""
    import math

    sc = load_scenario("arcadia")
    grades = (math.atan(-0.10), math.atan(0.10))
    stop, _ = build_sets(sc.vehicle, sc.acc, 30.0, grades)
    assert 0.5 * sc.acc.terminal_decel_mps2 <= stop.decel_mps2 < sc.acc.terminal_decel_mps2
    model = stop.model
    assert model.u_min_mps2 > -(-sc.vehicle.wheel_torque_min_nm / (sc.vehicle.mass_kg * sc.vehicle.wheel_radius_m))
    rng = np.random.default_rng(1)
    v = rng.uniform(0.0, 30.0, 400)
    d = stop.stopping_distance_m(v)
    for di, vi in zip(d, v, strict=True):
        for th in model.theta_vertices:
            inside = False
            for u in np.linspace(model.u_min_mps2, model.u_max_mps2, 200):
                dn, vn = model.successor(di, vi, u, th)
                if stop.polytope.contains(np.array([[dn, vn]]), tol=MEMBER_TOL)[0]:
                    inside = True
                    break
            assert inside, (di, vi, th)
    flat, _ = build_sets(sc.vehicle, sc.acc, 30.0)
    assert flat.decel_mps2 == sc.acc.terminal_decel_mps2  # flat: nothing derated
