"""Equivalent fuel by FASTSim 3 (paper Fig. 6): regression on known cycles, physical facts."""

from __future__ import annotations

import functools
import json
import subprocess
import sys

import numpy as np
import pytest
from fuel_cases import ABS_TOL_KWH, CASES, REGRESSION_FILE, REL_TOL, cruise_cycle

from ecoacc.errors import ConfigError
from ecoacc.fuel import fastsim as fuel
from ecoacc.fuel.fastsim import GASOLINE_G_PER_KWH, fuel_from_trace

needs_fastsim = pytest.mark.skipif(
    not fuel.fastsim_available(), reason="needs FASTSim: pip install 'ecoacc[fuel]'"
)


def test_constants_are_the_stated_ones():
    # 0.749 kg/L x 3.785 L/gal = 2835 g/gal; / 33.7 kWh/gal = 84.1 g/kWh
    assert fuel.GASOLINE_G_PER_GAL == pytest.approx(2835.3, abs=0.1)
    assert GASOLINE_G_PER_KWH == pytest.approx(84.13, abs=0.01)


@needs_fastsim
@pytest.mark.parametrize("name", sorted(CASES))
def test_known_cycle_matches_regression(name):
    ref = json.loads(REGRESSION_FILE.read_text())["cases"][name]
    r = fuel_from_trace(*CASES[name]())
    assert r.status == "ok", r.message
    assert r.soc_start == ref["soc_start"]
    for key in ("fuel_g", "fuel_equiv_g", "soc_end"):
        assert getattr(r, key) == pytest.approx(ref[key], rel=REL_TOL), (
            f"{name}.{key}: regenerate? see fuel_cases.py"
        )
    assert r.battery_kwh == pytest.approx(ref["battery_kwh"], abs=ABS_TOL_KWH)


@needs_fastsim
def test_equivalent_fuel_is_fuel_plus_battery_at_33_7_kwh_per_gallon():
    r = fuel_from_trace(*cruise_cycle())
    assert r.fuel_equiv_g == pytest.approx(r.fuel_g + r.battery_kwh * GASOLINE_G_PER_KWH, rel=1e-12)
    t, _, eq = r.cumulative
    assert eq[-1] == pytest.approx(r.fuel_equiv_g)
    assert np.all(np.diff(r.cumulative[1]) >= -1e-9), "cumulative fuel never decreases"
    assert len(r.soc_trace[0]) == len(t)


@needs_fastsim
def test_more_aggressive_trace_burns_more_fuel():
    # same time and distance (mean speed 10 m/s); only the speed oscillation grows
    t = np.arange(0.0, 300.0, 0.2)
    period_s = 20.0  # [s] of the speed oscillation
    eq = [
        fuel_from_trace(t, 10.0 + amp * np.sin(2 * np.pi * t / period_s)).fuel_equiv_g
        for amp in (0.0, 2.0, 4.0)
    ]
    assert eq[0] < eq[1] < eq[2], eq


@needs_fastsim
def test_uphill_costs_more_than_flat():
    t, v = cruise_cycle()
    assert fuel_from_trace(t, v, grade=0.02).fuel_equiv_g > fuel_from_trace(t, v).fuel_equiv_g


def test_without_fastsim_values_are_null_with_install_hint(monkeypatch):
    # None in sys.modules makes both the core load and ``import fastsim`` fail as if uninstalled
    monkeypatch.setitem(sys.modules, "fastsim", None)
    monkeypatch.setitem(sys.modules, "fastsim.fastsim", None)
    monkeypatch.setattr(fuel, "_fastsim_api", functools.lru_cache(maxsize=1)(fuel._fastsim_api.__wrapped__))
    assert not fuel.fastsim_available()
    r = fuel_from_trace(*cruise_cycle())
    assert r.status == "unavailable" and not r.success
    assert (
        r.fuel_g is None and r.fuel_equiv_g is None and r.battery_kwh is None and r.soc_end is None
    )
    assert "pip install 'ecoacc[fuel]'" in r.message
    assert r.summary_fields()["fuel_equiv_g"] is None


def test_bad_inputs_are_config_errors():
    with pytest.raises(ConfigError, match="t_s"):
        fuel_from_trace([0.0, 1.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ConfigError, match="v_mps"):
        fuel_from_trace([0.0, 1.0], [0.0])


@needs_fastsim
def test_soc_outside_battery_window_is_rejected():
    with pytest.raises(ConfigError, match="soc_start"):
        fuel_from_trace(*cruise_cycle(), soc_start=0.05)


@needs_fastsim
def test_core_load_gives_the_numbers_of_fastsims_public_api():
    """The compiled core loaded alone (no pandas/plotly) and ``import fastsim`` agree exactly."""
    import fastsim

    t, v = cruise_cycle()
    r = fuel_from_trace(t, v, grade=0.01)
    # the same run through FASTSim's public to_dict/from_dict helpers
    tt, vv = fuel.resample(t, np.maximum(v, 0.0))
    veh = fastsim.Vehicle.from_file(
        str(fuel.resources.files("ecoacc.data").joinpath("fastsim", fuel.VEHICLE_FILE))
    ).to_dict()
    res = veh["pt_type"]["PHEV"]["res"]
    res["state"]["soc"] = fuel.DEFAULT_SOC_START
    params = fastsim.SimParams.default().to_dict()
    params["trace_miss_opts"] = "Allow"
    cyc = {
        "time_seconds": (tt - tt[0]).tolist(),
        "speed_meters_per_second": vv.tolist(),
        "grade": [0.01] * len(tt),
    }
    sd = fastsim.SimDrive(
        fastsim.Vehicle.from_dict(veh),
        fastsim.Cycle.from_dict(cyc),
        fastsim.SimParams.from_dict(params),
    )
    sd.run_once()
    ph = sd.to_dict()["veh"]["pt_type"]["PHEV"]
    fuel_g = ph["fc"]["history"]["energy_fuel_joules"][-1] / fuel.J_PER_KWH * GASOLINE_G_PER_KWH
    assert r.fuel_g == fuel_g
    assert r.soc_end == ph["res"]["history"]["soc"][-1]
    assert fastsim.__version__ in r.message


@needs_fastsim
def test_a_fuel_run_does_not_import_fastsims_plotting_stack():
    """The reason for the core load: pandas, polars and plotly stay out of an ``ecoacc run``."""
    code = (
        "import sys, numpy as np\n"
        "from ecoacc.fuel.fastsim import fuel_from_trace\n"
        "t = np.arange(0.0, 60.0, 0.2)\n"
        "r = fuel_from_trace(t, np.minimum(t, 10.0))\n"
        "assert r.status == 'ok', r.message\n"
        "print(sorted(m for m in ('pandas', 'polars', 'plotly') if m in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
