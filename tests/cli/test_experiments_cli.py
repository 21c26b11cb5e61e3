"""``ecoacc sweep``, ``ecoacc report`` and ``ecoacc experiment`` end to end on a short corridor."""

from __future__ import annotations

import json

import pytest

from ecoacc.cli import main
from ecoacc.cli.experiments import parse_lambda_range
from ecoacc.config.scenario import RoadConfig, load_scenario, scenario_to_toml
from ecoacc.errors import ConfigError


@pytest.fixture(scope="module")
def short_toml(tmp_path_factory):
    sc = load_scenario("arcadia")
    sc = sc.replace(road=RoadConfig(length_m=700.0, speed_limit_mps=15.0), signals=sc.signals[:3]).with_eco(
        max_travel_time_s=150.0)
    path = tmp_path_factory.mktemp("sc") / "short.toml"
    path.write_text(scenario_to_toml(sc))
    return str(path)


def test_lambda_ranges_are_inclusive_and_checked():
    assert parse_lambda_range("0:100:25") == [0.0, 25.0, 50.0, 75.0, 100.0]
    assert parse_lambda_range("20,65,70") == [20.0, 65.0, 70.0]
    for bad in ("5:1:1", "0:10", "0:10:0", "-1:5:1", "a,b", ""):
        with pytest.raises(ConfigError, match="--lambda"):
            parse_lambda_range(bad)


def test_sweep_then_report(short_toml, tmp_path, capsys):
    out = tmp_path / "sweep"
    argv = ["sweep", short_toml, "--lambda", "20,70", "--seeds", "1", "--traffic", "none",
            "--controllers", "eco-acc,acc-only", "--workers", "1", "--out", str(out)]
    assert main(argv) == 0
    data = json.loads((out / "sweep.json").read_text())
    runs = sorted((out / "runs").glob("*.json"))
    # eco-acc at two lambdas, acc-only once (it ignores lambda)
    assert len(runs) == 3
    assert all(json.loads(p.read_text())["status"] == "ok" for p in runs)
    assert data["table"]
    # a second call resumes: nothing runs again
    capsys.readouterr()
    assert main(argv) == 0
    assert "0 ran, 3 skipped" in capsys.readouterr().out
    assert main(["report", str(out)]) == 0
    html = (out / "report.html").read_text()
    assert html.lstrip().lower().startswith("<!doctype html") and "<img" in html


def test_experiment_fig8_writes_json_csv_png(short_toml, tmp_path):
    assert main(["experiment", "fig8", short_toml, "--traffic", "none", "--out", str(tmp_path)]) == 0
    files = {p.suffix for p in (tmp_path / "fig8").iterdir()}
    assert {".json", ".csv", ".png"} <= files


@pytest.mark.parametrize(
    ("argv", "needle"),
    [(["sweep", "--lambda", "1:2:1", "--traffic", "vissim", "--out", "x"], "--traffic"),
     (["sweep", "--lambda", "1:2:1", "--controllers", "glide", "--out", "x"], "--controllers"),
     (["experiment", "fig10"], "fig10"), (["report", "no/such/dir"], "DIR")],
)
def test_bad_experiment_options(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]
