"""``ecoacc bound``: summary, bound.json / bound.csv, bad input, infeasible arrivals, default T."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import tomllib
from pathlib import Path

import pytest
import tomli_w

from ecoacc import __version__
from ecoacc.cli import main
from ecoacc.config.scenario import load_scenario, scenario_from_mapping, scenario_to_mapping
from ecoacc.planning.bound import DEFAULT_GRIDS

EXIT_USAGE = 2
FILES = {"bound.json", "bound.csv"}


def run_main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def short_toml(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """400 m of arcadia's car at 12 m/s, one signal at 200 m: both default grids in about a second."""
    doc = scenario_to_mapping(load_scenario("arcadia"))
    doc["name"] = "short"
    doc["road"]["length_m"] = 400.0
    doc["road"]["speed_limit_mps"] = 12.0
    doc["eco"]["max_travel_time_s"] = 120.0
    doc["signals"] = [{**doc["signals"][1], "position_m": 200.0, "offset_s": 0.0}]
    path = tmp_path_factory.mktemp("scenario") / "short.toml"
    path.write_text(tomli_w.dumps(doc), encoding="utf-8")
    return path


def read_outputs(out: Path) -> tuple[dict, list[dict]]:
    record = json.loads((out / "bound.json").read_text("utf-8"))
    with open(out / "bound.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return record, rows


def check_consistent(record: dict, rows: list[dict]) -> None:
    """The CSV is the JSON's curve; the bound at T is the curve's last point arriving by T."""
    assert [float(r["arrival_s"]) for r in rows] == record["curve"]["arrival_s"]
    assert [float(r["energy_kwh"]) for r in rows] == record["curve"]["energy_kwh"]
    by_t = [e for t, e in zip(record["curve"]["arrival_s"], record["curve"]["energy_kwh"], strict=True)
            if t <= record["arrival_s"]]
    assert record["energy_kwh"] == (by_t[-1] if by_t else None)
    assert record["fastest_arrival_s"] == record["curve"]["arrival_s"][0]
    assert record["grids"][-1]["energy_kwh"] == record["energy_kwh"] and record["grids"][-1]["reported"]
    assert [(g["ds_m"], g["dv_mps"], g["dt_s"]) for g in record["grids"]] == [
        (g.ds_m, g.dv_mps, g.dt_s) for g in DEFAULT_GRIDS]
    assert record["ecoacc_version"] == __version__


def test_bound_writes_json_and_csv(short_toml, tmp_path):
    out = tmp_path / "nested" / "out"
    rc, stdout, _ = run_main(["bound", str(short_toml), "--arrival-s", "60", "--out", str(out)])
    assert rc == 0, stdout
    assert {p.name for p in out.iterdir()} == FILES
    record, rows = read_outputs(out)
    check_consistent(record, rows)
    assert record["status"] == "optimal" and record["scenario"] == "short" and record["arrival_s"] == 60.0
    e_coarse, e_fine = (g["energy_kwh"] for g in record["grids"])
    assert record["grid_error"] == pytest.approx(abs(e_fine - e_coarse) / e_fine, rel=1e-12)
    assert scenario_from_mapping(tomllib.loads(record["scenario_toml"])).name == "short"
    assert f"{record['energy_kwh']:.4f} kWh" in stdout and "grid error" in stdout
    assert f"fastest feasible arrival: {record['fastest_arrival_s']:.1f} s" in stdout
    # the trip ends at the final speed, the limit at the road end: nothing to add for it
    assert math.isclose(record["energy_kwh_at_equal_final_speed"], record["energy_kwh"])


def test_bad_arrival_exits_2_and_writes_nothing(short_toml, tmp_path):
    out = tmp_path / "out"
    rc, stdout, stderr = run_main(["bound", str(short_toml), "--arrival-s", "-1", "--out", str(out)])
    assert rc == EXIT_USAGE and stdout == ""
    lines = stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("ecoacc: error: --arrival-s: got -1"), stderr
    assert not out.exists()


def test_out_must_be_a_directory(short_toml, tmp_path):
    target = tmp_path / "a_file"
    target.write_text("x", encoding="utf-8")
    rc, _, stderr = run_main(["bound", str(short_toml), "--arrival-s", "60", "--out", str(target)])
    assert rc == EXIT_USAGE and "--out" in stderr
    assert target.read_text(encoding="utf-8") == "x"


def test_an_arrival_too_early_is_reported_infeasible(short_toml, tmp_path):
    """Exit 0, the message names the fastest feasible arrival; the files say so (energy null)."""
    rc, stdout, _ = run_main(["bound", str(short_toml), "--arrival-s", "20", "--out", str(tmp_path)])
    assert rc == 0
    record, rows = read_outputs(tmp_path)
    assert record["status"] == "infeasible" and record["energy_kwh"] is None
    assert record["fastest_arrival_s"] > 20.0
    assert "infeasible" in stdout and f"fastest feasible arrival is {record['fastest_arrival_s']:.1f} s" in stdout
    check_consistent(record, rows)


def test_the_default_arrival_is_the_acc_only_trip(short_toml, tmp_path):
    """Without --arrival-s, T is the acc-only travel time without traffic (recorded as such)."""
    from ecoacc.experiments.runs import run_one

    rc, stdout, _ = run_main(["bound", str(short_toml), "--out", str(tmp_path)])
    assert rc == 0
    record, rows = read_outputs(tmp_path)
    acc_only = run_one(load_scenario(short_toml), controller="acc-only", traffic="none", seed=0).summary
    assert record["arrival_source"] == "acc-only travel time"
    assert record["arrival_s"] == pytest.approx(acc_only.travel_time_s, rel=1e-12)
    assert "acc-only travel time" in stdout
    check_consistent(record, rows)
