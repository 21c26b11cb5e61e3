"""Equivalent fuel by FASTSim 3 (paper Fig. 6): regression on known cycles, physical facts."""

from __future__ import annotations

import json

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
    import builtins

    real_import = builtins.__import__

    def no_fastsim(name, *args, **kwargs):
        if name == "fastsim" or name.startswith("fastsim."):
            raise ImportError("No module named 'fastsim'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_fastsim)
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
