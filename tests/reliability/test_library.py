"""The scenario library: files load, declarations match the kinematics, verdicts, bad files."""

from __future__ import annotations

import tomllib
from importlib import resources

import pytest

from ecoacc.errors import ConfigError
from ecoacc.reliability.library import (
    build_scenario,
    builtin_families,
    family_from_mapping,
    kinematic_avoidability,
    load_family,
    load_library,
    run_case,
)

FAMILIES = ("euro-ncap-ccr", "lead-emergency", "openpilot", "r157-cut-in", "red-light", "stop-and-go")
CASES = [(fam.name, case) for fam in load_library() for case in fam.cases]


def test_every_family_is_there():
    names = {load_family(n).name for n in builtin_families()}
    assert set(FAMILIES) <= names


def test_grids_expand():
    fam = load_family("r157_cut_in")
    assert len(fam.cases) == 6 * 3 * 2
    assert {c.events[0].gap_m for c in fam.cases} == {8.0, 15.0, 30.0}
    # the grid's known issue covers only the cases it names
    assert [c.id for c in fam.cases if c.known_issue] == ["cut-in-14", "cut-in-20"]


@pytest.mark.parametrize("family,case", CASES, ids=[f"{f}:{c.id}" for f, c in CASES])
def test_declared_avoidability_matches_kinematics(family, case):
    kin = kinematic_avoidability(case, build_scenario(case))
    if case.collision_avoidable is not None:
        assert kin["collision"]["avoidable"] == case.collision_avoidable
    if case.red_violation_avoidable is not None:
        assert kin["red"]["avoidable"] == case.red_violation_avoidable


RUNS = [(f, c, ctrl) for f, c in CASES for ctrl in c.controllers]


@pytest.mark.parametrize("family,case,controller", RUNS, ids=[f"{c.id}:{k}" for _, c, k in RUNS])
def test_case_verdict(family, case, controller):
    v = run_case(case, controller)
    if v.verdict == "known_issue":
        pytest.xfail("; ".join(v.reasons))
    # strict: a documented known issue that no longer occurs must be removed from its file
    assert not case.known_issue, f"known issue no longer occurs ({v.verdict}): {case.known_issue}"
    assert v.verdict in ("pass", "unavoidable"), "; ".join(v.reasons)


def test_unavoidable_ccrs_is_classified_not_hidden():
    case = next(c for c in load_family("euro_ncap_ccr").cases if c.id == "ccrs-15-at-12m")
    v = run_case(case)
    assert v.verdict == "unavoidable"
    assert v.evaluation["collisions_unavoidable"] == 1 and not v.kinematics["collision"]["avoidable"]


def _doc(name="openpilot"):
    return tomllib.loads(resources.files("ecoacc.data.maneuvers").joinpath(f"{name}.toml").read_text("utf-8"))


@pytest.mark.parametrize(
    "mutate,match",
    [
        (lambda d: d["cases"][0].update(initial_speed_mps=-1.0), "initial_speed_mps"),
        (lambda d: d["cases"][0].update(bogus=1), "no such key"),
        (lambda d: d["cases"][0]["criteria"].update(min_gap_m="far"), "min_gap_m"),
        (lambda d: d["cases"][0].update(controllers=["mpc-only"]), "controllers"),
        (lambda d: d["cases"][1]["events"][0].update(kind="teleport"), "kind"),
        (lambda d: d["cases"].append(dict(d["cases"][0])), "unique"),
        (lambda d: d["grids"][0]["axes"][0].update(paths=["events.9.gap_m"]), "index"),
        (lambda d: d["grids"][0].update(axes=[]), "axes"),
        (lambda d: d["cases"][5].update(known_issue_criteria=["nice"]), "known_issue_criteria"),
        (lambda d: d["grids"][0].update(known_issue_cases=["no-such-case"]), "known_issue_cases"),
    ],
)
def test_bad_library_files_are_config_errors(mutate, match):
    d = _doc()
    mutate(d)
    with pytest.raises(ConfigError, match=match):
        family_from_mapping(d)


def test_missing_family_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="maneuvers"):
        load_family("no-such-family")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [", "utf-8")
    with pytest.raises(ConfigError, match="valid TOML"):
        load_family(bad)
