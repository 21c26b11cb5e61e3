"""The arcadia ego vehicle agrees with the FASTSim file it cites (package data).

The YAML is read with a small regex parser (PyYAML is not a dependency): only top-level scalars
and the scalars of the ``chassis`` block are needed.
"""

from __future__ import annotations

import re
from importlib import resources

import pytest

from ecoacc.config.scenario import load_scenario

FASTSIM_FILE = "2016_Hyundai_Sonata_PHEV_f3.yaml"
MASS_TOL_KG = 0.5  # [kg] arcadia rounds FASTSim's 1950.3695 kg to 1950.37


def fastsim_text() -> str:
    return resources.files("ecoacc.data").joinpath("fastsim", FASTSIM_FILE).read_text("utf-8")


def yaml_scalars(text: str, block: str | None = None) -> dict[str, str]:
    """``key: value`` scalars at the top level, or directly inside the top-level ``block``."""
    if block is None:
        body, indent = text, ""
    else:
        m = re.search(rf"^{re.escape(block)}:\n((?:[ ]{{2}}.*\n|\n)*)", text, re.MULTILINE)
        assert m, f"no top-level block {block!r}"
        body, indent = m.group(1), "  "
    pattern = rf"^{indent}([A-Za-z_][A-Za-z0-9_]*):[ ]+(\S.*?)[ ]*$"
    return dict(re.findall(pattern, body, re.MULTILINE))


def number(s: str) -> float:
    return float(s)


def test_fastsim_file_and_notice_are_package_data() -> None:
    data = resources.files("ecoacc.data").joinpath("fastsim")
    assert data.joinpath(FASTSIM_FILE).is_file()
    readme = data.joinpath("README.md").read_text("utf-8")
    assert "Apache License 2.0" in readme
    assert "shared/data/fastsim" in readme


def test_fastsim_file_is_the_sonata_phev() -> None:
    top = yaml_scalars(fastsim_text())
    assert top["name"] == "2016 HYUNDAI Sonata PHEV"
    assert top["year"] == '"2016"'
    assert "PHEV:" in fastsim_text()


def test_arcadia_vehicle_agrees_with_fastsim() -> None:
    text = fastsim_text()
    top = yaml_scalars(text)
    chassis = yaml_scalars(text, "chassis")
    veh = load_scenario("arcadia").vehicle
    assert veh.mass_kg == pytest.approx(number(top["mass_kilograms"]), abs=MASS_TOL_KG)
    assert number(top["mass_kilograms"]) == pytest.approx(1950.37, abs=MASS_TOL_KG)
    assert veh.drag_coef == number(chassis["drag_coef"])
    assert veh.frontal_area_m2 == number(chassis["frontal_area_square_meters"])
    assert veh.wheel_radius_m == number(chassis["wheel_radius_meters"])
    assert veh.rolling_coef == number(chassis["wheel_rr_coef"])


def test_arcadia_torque_limits_follow_from_tyre_friction() -> None:
    """The header of arcadia.toml derives T_w^max and T_w^min from the FASTSim chassis."""
    from ecoacc.units import GRAVITY_MPS2

    chassis = yaml_scalars(fastsim_text(), "chassis")
    veh = load_scenario("arcadia").vehicle
    mu = number(chassis["wheel_fric_coef"])
    frac = number(chassis["drive_axle_weight_frac"])
    weight_n = veh.mass_kg * GRAVITY_MPS2
    assert veh.wheel_torque_max_nm == pytest.approx(
        mu * frac * weight_n * veh.wheel_radius_m, abs=1.0
    )
    assert veh.wheel_torque_min_nm == pytest.approx(-mu * weight_n * veh.wheel_radius_m, abs=1.0)
