"""The ego plant: the one longitudinal vehicle every environment drives (paper eq. 1-2).

:class:`~ecoacc.models.vehicle.VehicleModel` built from the scenario's vehicle with optional
model mismatch (``mass_factor``, ``drag_factor``: the plant differs from what the controllers
assume), the wheel-torque command clamped to ``[T_w^min, min(T_w^max, P_max R_w / v)]`` and
passed through a first-order actuator lag

    T_a(k+1) = T_a(k) + (1 - exp(-dt / tau)) (T_cmd(k) - T_a(k))      (tau = 0: no lag),

then clamped again, and integrated over one step with constant torque
(:meth:`VehicleModel.step <ecoacc.models.vehicle.VehicleModel.step>`). The built-in corridor
and the SUMO corridor both drive the ego through :class:`EgoPlant`; their option classes share
the fields of :class:`PlantOptions`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ecoacc.config.scenario import VehicleConfig
from ecoacc.config.schema import check_field_bounds, field
from ecoacc.errors import ConfigError
from ecoacc.models.vehicle import VehicleModel


@dataclass(frozen=True, kw_only=True)
class PlantOptions:
    """Plant mismatch and actuator dynamics of the ego (fields shared by every environment's options)."""

    mass_factor: float = field(1.0, doc="plant mass / scenario mass (model mismatch) [-]", gt=0.2, le=5.0)
    drag_factor: float = field(1.0, doc="plant drag coefficient / scenario drag coefficient [-]", gt=0.0,
                               le=5.0)
    actuator_tau_s: float = field(0.0, doc="first-order actuator lag time constant (0: none) [s]", ge=0.0,
                                  le=5.0)

    def __post_init__(self) -> None:
        check_field_bounds(self, "options.")


def plant_model(vehicle: VehicleConfig, options: PlantOptions) -> VehicleModel:
    """The vehicle model of the plant: ``vehicle`` with the options' mass and drag factors."""
    try:
        cfg = dataclasses.replace(vehicle, mass_kg=vehicle.mass_kg * options.mass_factor,
                                  drag_coef=vehicle.drag_coef * options.drag_factor)
    except ConfigError as exc:
        raise ConfigError("options.mass_factor", options.mass_factor,
                          f"a factor giving a valid plant ({exc})") from None
    return VehicleModel(cfg)


class EgoPlant:
    """The ego's longitudinal plant (module docstring); stateless: the caller keeps the applied
    torque between steps.

    Parameters
    ----------
    vehicle : VehicleConfig
        The scenario's vehicle.
    options : PlantOptions
        Mismatch and actuator lag.
    dt_s : float
        The step [s].
    """

    def __init__(self, vehicle: VehicleConfig, options: PlantOptions, dt_s: float) -> None:
        self.model = plant_model(vehicle, options)
        self.dt_s = dt_s
        self._lag_gain = 1.0 if options.actuator_tau_s == 0.0 else 1.0 - math.exp(-dt_s / options.actuator_tau_s)

    def initial_torque_nm(self, v_mps: float, grade_rad: float) -> float:
        """The applied torque at the start: the torque that holds ``v_mps`` (0 at rest) [N*m]."""
        return float(self.model.torque_for_accel_nm(0.0, v_mps, grade_rad)) if v_mps > 0.0 else 0.0

    def step(self, command_nm: float, applied_nm: float, v_mps: float,
             grade_rad: float) -> tuple[float, float, float, float]:
        """One step from speed ``v_mps`` with the torque ``applied_nm`` applied so far.

        Returns ``(applied torque [N*m], distance [m], speed after [m/s], mean acceleration
        [m/s^2])``; the applied torque is the command after the clamps and the actuator lag.
        """
        lo, hi = float(self.model.torque_min_nm(v_mps)), float(self.model.torque_max_nm(v_mps))
        cmd = min(max(float(command_nm), lo), hi)
        applied = min(max(applied_nm + self._lag_gain * (cmd - applied_nm), lo), hi)
        ds, v1, a = self.model.step(v_mps, applied, self.dt_s, grade_rad)
        return applied, float(ds), float(v1), float(a)
