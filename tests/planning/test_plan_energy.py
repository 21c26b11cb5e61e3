"""The planner's reported energy against a work balance from physics along its own plan.

For each stage with positive wheel torque (the planner integrates a constant acceleration per
stage), the wheel work is m (v1^2 - v0^2) / 2 + F(v_mean) ds with
F = m g (cos(theta) C_r + sin(theta)) + rho C_d A v^2 / 2, written from the scenario's numbers.
Stages that brake contribute nothing. The planner evaluates the resistance at its own speed
within the stage; against the stage mean the difference is second order (measured 5e-5 on
arcadia), so 1e-3 catches any lost or scaled term (the smallest, aerodynamic work, is a few %).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ecoacc.config.scenario import GradeProfile, load_scenario
from ecoacc.planning.dp import EcoPlanner

G_MPS2 = 9.81
J_PER_KWH = 3.6e6


def _hilly():
    sc = load_scenario("arcadia")
    L = sc.road.length_m
    g = GradeProfile(positions_m=(0.0, 0.3 * L, 0.5 * L, 0.7 * L, L), grade_percent=(0.0, 3.0, -3.0, 2.0, 0.0))
    return sc.replace(road=dataclasses.replace(sc.road, grade=g))


@pytest.mark.parametrize("make", [lambda: load_scenario("arcadia"), _hilly], ids=["arcadia", "arcadia-hills"])
def test_reported_energy_is_the_work_along_the_plan(make):
    sc = make()
    plan = EcoPlanner(sc).solve()
    assert plan.feasible
    veh, tr = sc.vehicle, plan.trajectory
    s, v, torque = tr.s_m, tr.v_mps, tr.wheel_torque_nm
    ds, vm = np.diff(s), 0.5 * (v[1:] + v[:-1])
    theta = np.array([sc.road.grade_rad_at(x) for x in s[:-1] + 0.5 * ds])
    cr = veh.rolling_coef + veh.rolling_coef_speed_spm * vm
    force = veh.mass_kg * G_MPS2 * (np.cos(theta) * cr + np.sin(theta)) + (
        0.5 * veh.air_density_kgpm3 * veh.drag_coef * veh.frontal_area_m2 * vm**2)
    work = 0.5 * veh.mass_kg * (v[1:] ** 2 - v[:-1] ** 2) + force * ds
    driving = torque[: len(ds)] > 0.0
    assert driving.sum() > 0.5 * len(ds)
    oracle_j = float(np.sum(work[driving]))
    assert plan.wheel_energy_kwh * J_PER_KWH == pytest.approx(oracle_j, rel=1e-3)
