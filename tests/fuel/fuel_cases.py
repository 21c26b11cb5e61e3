"""Known drive cycles for the FASTSim equivalent-fuel regression (``fuel_regression.json``).

Regenerate the JSON (after a deliberate change of FASTSim, the vehicle file or the fuel
constants) with::

    .venv/bin/python tests/fuel/fuel_cases.py

and review the diff: the values are FASTSim 3.1's, not ours to tune.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

REGRESSION_FILE = Path(__file__).with_name("data") / "fuel_regression.json"
REL_TOL = 0.01  # [-] FASTSim is deterministic; 1 % leaves room for platform float differences
ABS_TOL_KWH = 2e-3  # [kWh] battery energies are small differences of large numbers
CRUISE_SPEED_MPS = 15.0  # [m/s] the arcadia speed limit
RAMP_S = 10.0  # [s] acceleration / braking time of the synthetic cycle
CRUISE_S = 150.0  # [s]


def cruise_cycle(accel_s: float = RAMP_S) -> tuple[np.ndarray, np.ndarray]:
    """0 -> 15 m/s in ``accel_s``, cruise, 15 -> 0 in RAMP_S, at 0.2 s (the ACC period)."""
    knots_t = [0.0, accel_s, accel_s + CRUISE_S, accel_s + CRUISE_S + RAMP_S]
    knots_v = [0.0, CRUISE_SPEED_MPS, CRUISE_SPEED_MPS, 0.0]
    t = np.arange(0.0, knots_t[-1] + 1e-9, 0.2)
    return t, np.interp(t, knots_t, knots_v)


def udds_cycle() -> tuple[np.ndarray, np.ndarray]:
    import fastsim

    d = fastsim.Cycle.from_resource("udds.csv").to_dict()
    return np.asarray(d["time_seconds"]), np.asarray(d["speed_meters_per_second"])


CASES = {
    "udds": udds_cycle,  # FASTSim's own UDDS resource (1369 s, 12.0 km)
    "cruise_15mps": cruise_cycle,
}


def compute() -> dict:
    from ecoacc.fuel.fastsim import DEFAULT_SOC_START, fuel_from_trace

    out = {}
    for name, make in CASES.items():
        r = fuel_from_trace(*make())
        out[name] = {
            "fuel_g": r.fuel_g,
            "battery_kwh": r.battery_kwh,
            "fuel_equiv_g": r.fuel_equiv_g,
            "soc_end": r.soc_end,
            "soc_start": DEFAULT_SOC_START,
        }
    return out


def main() -> int:
    import fastsim

    data = {
        "fastsim_version": fastsim.__version__,
        "rel_tol": REL_TOL,
        "abs_tol_kwh": ABS_TOL_KWH,
        "regenerate": "python tests/fuel/fuel_cases.py",
        "cases": compute(),
    }
    REGRESSION_FILE.parent.mkdir(parents=True, exist_ok=True)
    REGRESSION_FILE.write_text(json.dumps(data, indent=2) + "\n")
    print(f"wrote {REGRESSION_FILE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
