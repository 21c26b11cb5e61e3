"""Unit conversions at the edges. SI everywhere inside the package."""

from __future__ import annotations

J_PER_KWH = 3.6e6  # [J/kWh]
S_PER_H = 3600.0  # [s/h]
M_PER_KM = 1000.0  # [m/km]
MS_PER_S = 1000.0  # [ms/s]
NM_PER_KNM = 1000.0  # [N*m per kN*m]
MPS_PER_KPH = 1.0 / 3.6  # [m/s per km/h]
GRAVITY_MPS2 = 9.81  # [m/s^2] standard gravity used by the vehicle model


def j_to_kwh(energy_j: float) -> float:
    """Joules to kilowatt-hours."""
    return energy_j / J_PER_KWH


def kph_to_mps(speed_kph: float) -> float:
    """Kilometres per hour to metres per second."""
    return speed_kph * MPS_PER_KPH


def nm_to_knm(torque_nm: float) -> float:
    """Newton-metres to kilonewton-metres (the unit of T_w in the DP cost)."""
    return torque_nm / NM_PER_KNM
