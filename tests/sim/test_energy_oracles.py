"""The loop's wheel energy against a work balance written from physics (not from the project's
models): constant speed on the flat and uphill, and a start from rest.

Oracle: positive wheel work = rolling + aerodynamic + grade work along the path (+ kinetic
energy gained), with m, C_r, C_d, A, rho, R_w read from the scenario and
F = m g (cos(theta) C_r + sin(theta)) + rho C_d A v^2 / 2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecoacc.config.scenario import GradeProfile, RoadConfig, load_scenario
from ecoacc.control.controller import AccController, ControlResult
from ecoacc.envs.builtin import BuiltinCorridorEnv, EnvOptions
from ecoacc.models.vehicle import VehicleModel
from ecoacc.sim.loop import LoopOptions, run_episode

G_MPS2 = 9.81
J_PER_KWH = 3.6e6


def resistance_n(veh, v, theta=0.0):
    cr = veh.rolling_coef + veh.rolling_coef_speed_spm * v
    return veh.mass_kg * G_MPS2 * (math.cos(theta) * cr + math.sin(theta)) + (
        0.5 * veh.air_density_kgpm3 * veh.drag_coef * veh.frontal_area_m2 * v * v)


class HoldSpeed(AccController):
    """Holds its speed (the plant's own resistance torque at the local grade)."""

    def step(self, obs, v_ref, *, planned=False):
        grade = self.scenario.road.grade_rad_at(max(obs.s_m, 0.0))
        torque = VehicleModel(self.scenario.vehicle).torque_for_accel_nm(0.0, max(obs.v_mps, 0.0), grade)
        return ControlResult(torque_nm=float(torque), success=True, status="solved", source="mpc",
                             solve_time_s=0.0)


class ConstantTorque(AccController):
    TORQUE_NM = 900.0

    def step(self, obs, v_ref, *, planned=False):
        return ControlResult(torque_nm=self.TORQUE_NM, success=True, status="solved", source="mpc",
                             solve_time_s=0.0)


def _drive(sc, acc, v0):
    env = BuiltinCorridorEnv(sc, traffic="none", options=EnvOptions(initial_v_mps=v0))
    return run_episode(sc, env, seed=0, acc=acc, options=LoopOptions(controller="acc-only", max_time_s=60.0))


def _scenario(grade_pct: float = 0.0):
    grade = None if grade_pct == 0.0 else GradeProfile(positions_m=(0.0, 5000.0), grade_percent=(grade_pct, grade_pct))
    return load_scenario("arcadia").replace(
        road=RoadConfig(length_m=5000.0, speed_limit_mps=30.0, grade=grade), signals=())


@pytest.mark.parametrize("grade_pct", [0.0, 4.0])
def test_constant_speed_energy_is_the_resistive_work(grade_pct):
    sc = _scenario(grade_pct)
    v = 12.0
    res = _drive(sc, HoldSpeed(sc), v)
    assert np.allclose(res.trace.array("v_mps"), v, atol=1e-6)
    theta = math.atan(grade_pct / 100.0)
    work_j = resistance_n(sc.vehicle, v, theta) * res.summary.distance_m
    # rounding only: the speed is exact, so is the force (uphill: m g h with h = d sin(theta) included)
    assert res.summary.wheel_energy_kwh * J_PER_KWH == pytest.approx(work_j, rel=1e-6)
    assert res.summary.counter_mismatches == {}  # the loop's live energy is the evaluator's


def test_start_from_rest_energy_is_kinetic_plus_resistive_work():
    """Constant torque from rest for 60 s on the flat: T / R_w * distance (all positive) equals
    m v_end^2 / 2 + the resistive work along the trace, to the integration error of a 0.2 s
    step: the trapezoidal resistive work differs from the plant's RK2 by O(dt^2 F''), measured
    1.2e-6 relative; 1e-4 leaves room for a changed integrator, not for a lost term (the
    smallest, aerodynamic work, is several % of the total)."""
    sc = _scenario()
    res = _drive(sc, ConstantTorque(sc), 0.0)
    tr = res.trace
    s, v = tr.array("s_m"), tr.array("v_mps")
    s = np.append(s, res.summary.distance_m)
    v = np.append(v, res.summary.final_speed_mps)
    assert v[-1] > 15.0  # a real start, not a crawl
    f = resistance_n(sc.vehicle, v)
    resistive_j = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(s)))
    kinetic_j = 0.5 * sc.vehicle.mass_kg * v[-1] ** 2
    assert res.summary.wheel_energy_kwh * J_PER_KWH == pytest.approx(
        ConstantTorque.TORQUE_NM / sc.vehicle.wheel_radius_m * res.summary.distance_m, rel=1e-9)
    assert res.summary.wheel_energy_kwh * J_PER_KWH == pytest.approx(kinetic_j + resistive_j, rel=1e-4)
