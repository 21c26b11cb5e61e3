"""The one ego plant (envs/plant.py): torque clamps, actuator lag, mismatch; both environments use it."""

from __future__ import annotations

import math

import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv, EnvOptions
from ecoacc.envs.plant import EgoPlant, PlantOptions
from ecoacc.envs.sumo.corridor import SumoOptions
from ecoacc.envs.sumo.env import SumoCorridorEnv
from ecoacc.errors import ConfigError

DT_S = 0.2  # [s]


@pytest.fixture(scope="module")
def vehicle():
    return load_scenario("arcadia").vehicle


def test_without_lag_the_clamped_command_is_applied(vehicle):
    plant = EgoPlant(vehicle, PlantOptions(), DT_S)
    applied, ds, v1, a = plant.step(300.0, 0.0, 10.0, 0.0)
    assert applied == 300.0
    assert v1 == pytest.approx(10.0 + a * DT_S, abs=1e-12) and ds == pytest.approx(0.5 * (10.0 + v1) * DT_S)
    top = float(plant.model.torque_max_nm(10.0))
    assert plant.step(1e6, 0.0, 10.0, 0.0)[0] == top  # the tractive limit at 10 m/s
    assert plant.step(-1e6, 0.0, 10.0, 0.0)[0] == vehicle.wheel_torque_min_nm


def test_first_order_lag_is_exact(vehicle):
    tau = 0.5
    plant = EgoPlant(vehicle, PlantOptions(actuator_tau_s=tau), DT_S)
    applied = 0.0
    for k in range(1, 6):
        applied = plant.step(400.0, applied, 5.0, 0.0)[0]
        assert applied == pytest.approx(400.0 * (1.0 - math.exp(-k * DT_S / tau)), rel=1e-12)


def test_initial_torque_holds_the_speed_on_a_hill(vehicle):
    plant = EgoPlant(vehicle, PlantOptions(), DT_S)
    grade = math.atan(0.05)
    torque = plant.initial_torque_nm(12.0, grade)
    assert float(plant.model.accel_mps2(torque, 12.0, grade)) == pytest.approx(0.0, abs=1e-12)
    assert plant.initial_torque_nm(0.0, grade) == 0.0  # at rest: nothing applied


def test_mismatch_scales_mass_and_drag(vehicle):
    plant = EgoPlant(vehicle, PlantOptions(mass_factor=1.2, drag_factor=0.5), DT_S)
    assert plant.model.mass_kg == pytest.approx(1.2 * vehicle.mass_kg)
    assert plant.model.config.drag_coef == pytest.approx(0.5 * vehicle.drag_coef)
    with pytest.raises(ConfigError, match="options.actuator_tau_s"):
        PlantOptions(actuator_tau_s=-0.1)


def test_both_environments_drive_the_same_plant():
    sc = load_scenario("arcadia")
    assert issubclass(EnvOptions, PlantOptions) and issubclass(SumoOptions, PlantOptions)
    builtin = BuiltinCorridorEnv(sc, traffic="none", options=EnvOptions(mass_factor=1.1))
    sumo = SumoCorridorEnv(sc, options=SumoOptions(mass_factor=1.1))  # SUMO starts only at reset
    try:
        for env in (builtin, sumo):
            assert isinstance(env.plant, EgoPlant)
            assert env.plant.model.mass_kg == pytest.approx(1.1 * sc.vehicle.mass_kg)
    finally:
        builtin.close()
        sumo.close()
