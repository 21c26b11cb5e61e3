"""Fuel models: the equivalent fuel of a driven speed trace with NREL FASTSim (paper §IV-A).

:mod:`ecoacc.fuel.fastsim` is the adapter to FASTSim 3.1 (optional: ``pip install
'ecoacc[fuel]'``); it owns every FASTSim call. Without FASTSim the values are ``None`` with the
install hint, never made up.
"""

from ecoacc.fuel.fastsim import (
    DEFAULT_SOC_START,
    GASOLINE_G_PER_KWH,
    FuelResult,
    fastsim_available,
    fuel_for_trace_of_run,
    fuel_from_trace,
)

__all__ = [
    "DEFAULT_SOC_START",
    "GASOLINE_G_PER_KWH",
    "FuelResult",
    "fastsim_available",
    "fuel_for_trace_of_run",
    "fuel_from_trace",
]
