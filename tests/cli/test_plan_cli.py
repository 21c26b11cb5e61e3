"""``ecoacc plan``: summary, plan.json / .csv / .png outputs, bad input, infeasible plans."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from ecoacc.cli import main
from ecoacc.config.scenario import load_scenario, scenario_from_mapping, scenario_to_mapping
from ecoacc.experiments import plan_output

EXIT_USAGE = 2
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
WINDOW_TOL_S = 1e-6  # [s] the planner's own tolerance on the window check
OUTPUT_FILES = {"plan.json", "plan.csv", "plan.png"}


def run_main(argv: list[str]) -> tuple[int, str, str]:
    """``main(argv)`` with stdout and stderr captured (usable from module-scoped fixtures)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def assert_one_line_error(stderr: str, *fragments: str) -> None:
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("ecoacc: error: "), stderr
    for f in fragments:
        assert f in lines[0], (f, stderr)


@pytest.fixture(scope="module")
def arcadia_out(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str, str]:
    out_dir = tmp_path_factory.mktemp("plan") / "nested" / "out"  # created by the command
    rc, out, err = run_main(["plan", "--out", str(out_dir)])
    return out_dir, rc, out, err


@pytest.fixture(scope="module")
def infeasible_out(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str, str]:
    tmp = tmp_path_factory.mktemp("infeasible")
    doc = scenario_to_mapping(load_scenario("arcadia"))
    doc["eco"]["max_travel_time_s"] = 180.0  # > 2600 m / 15 m/s, but not through the greens
    path = tmp / "tight.toml"
    path.write_text(tomli_w.dumps(doc), encoding="utf-8")
    rc, out, err = run_main(["plan", str(path), "--out", str(tmp / "out")])
    return tmp / "out", rc, out, err


# -- outputs ----------------------------------------------------------------------------------


def test_plan_writes_exactly_the_three_files(arcadia_out) -> None:
    out_dir, rc, out, err = arcadia_out
    assert rc == 0, err
    assert err == ""
    assert {p.name for p in out_dir.iterdir()} == OUTPUT_FILES  # no temporary files left
    for name in OUTPUT_FILES:
        assert f"wrote {out_dir / name}" in out


def test_plan_json_records_a_feasible_arcadia_plan(arcadia_out) -> None:
    out_dir, *_ = arcadia_out
    doc = json.loads((out_dir / "plan.json").read_text("utf-8"))
    assert doc["scenario"] == "arcadia"
    assert doc["feasible"] is True and doc["status"] == "optimal"
    assert doc["violations"] == []
    assert len(doc["crossings"]) == 8
    assert [c["signal_index"] for c in doc["crossings"]] == list(range(8))
    for c in doc["crossings"]:
        start, end = c["window"]
        assert start - WINDOW_TOL_S <= c["time_s"] <= end + WINDOW_TOL_S, c
    assert doc["lambda"] == 5.0 and doc["reliability"] == 0.8
    assert {"ds_m", "dv_mps", "dt_s", "value_function_mb"} <= set(doc["grid"])
    assert doc["travel_time_s"] > 2600.0 / 15.0
    assert doc["wheel_energy_kwh"] > 0.0 and doc["solve_time_ms"] > 0.0
    assert doc["ecoacc_version"]
    # the record carries its inputs: the resolved scenario loads back as the same scenario
    assert scenario_from_mapping(tomllib.loads(doc["scenario_toml"])) == load_scenario("arcadia")


def test_plan_csv_is_the_trajectory(arcadia_out) -> None:
    out_dir, *_ = arcadia_out
    with (out_dir / "plan.csv").open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["s_m", "t_s", "v_mps", "wheel_torque_nm"]
    data = np.array(rows[1:], dtype=float)
    doc = json.loads((out_dir / "plan.json").read_text("utf-8"))
    s = data[:, 0]
    assert s[0] == 0.0 and np.all(np.diff(s) > 0.0)
    assert s[-1] == pytest.approx(2600.0)
    assert data[-1, 1] == pytest.approx(doc["travel_time_s"])


def test_plan_png_is_a_png(arcadia_out) -> None:
    out_dir, *_ = arcadia_out
    data = (out_dir / "plan.png").read_bytes()
    assert data[:8] == PNG_MAGIC
    assert len(data) > 10_000  # a drawn figure, not an empty canvas


def test_plan_csv_row_count_equals_trajectory_length(tmp_path: Path) -> None:
    from ecoacc.planning.dp import EcoPlanner

    sc = load_scenario("arcadia")
    res = EcoPlanner(sc, lam=20.0, reliability=0.5).solve()
    paths = plan_output.write_plan(res, sc, tmp_path)
    assert [p.name for p in paths] == ["plan.json", "plan.csv", "plan.png"]
    lines = (tmp_path / "plan.csv").read_text("utf-8").splitlines()
    assert len(lines) - 1 == len(res.trajectory.s_m)
    # the record holds the settings the plan ran with, also inside its scenario
    doc = json.loads((tmp_path / "plan.json").read_text("utf-8"))
    assert doc["lambda"] == 20.0 and doc["reliability"] == 0.5
    eco = tomllib.loads(doc["scenario_toml"])["eco"]
    assert eco["lambda"] == 20.0 and eco["reliability"] == 0.5


def test_failed_write_leaves_no_partial_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from ecoacc.planning.dp import EcoPlanner
    from ecoacc.plotting import timespace as plotting

    sc = load_scenario("arcadia")
    res = EcoPlanner(sc).solve()
    (tmp_path / "plan.json").write_text("old", encoding="utf-8")

    def broken_plot(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(plotting, "plot_plan", broken_plot)
    with pytest.raises(OSError, match="disk full"):
        plan_output.write_plan(res, sc, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]
    assert (tmp_path / "plan.json").read_text("utf-8") == "old"  # untouched


def test_png_is_drawn_headless(tmp_path: Path) -> None:
    """No display and a GUI backend requested: the figure is still drawn, without pyplot."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MPLBACKEND"] = "TkAgg"  # would fail on first use of pyplot without a display
    code = (
        "import sys; import ecoacc.plotting; "
        "print('mpl-at-import' if 'matplotlib' in sys.modules else 'lazy'); "
        "from ecoacc.cli import main; "
        f"rc = main(['plan', '--out', {str(tmp_path)!r}]); "
        "print('pyplot' if 'matplotlib.pyplot' in sys.modules else 'no-pyplot'); sys.exit(rc)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[0] == "lazy"  # importing ecoacc.plotting does not import matplotlib
    assert lines[-1] == "no-pyplot"
    assert (tmp_path / "plan.png").read_bytes()[:8] == PNG_MAGIC


# -- summary ----------------------------------------------------------------------------------


def test_plan_without_out_prints_a_summary(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "arcadia", "--lambda", "20", "--reliability", "0.5"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert "feasible" in out and "INFEASIBLE" not in out
    for fragment in (
        "travel time",
        "wheel energy",
        "solve time",
        "lambda 20",
        "reliability 0.5",
        "crossings (8)",
        "Signal 8 (corridor exit)",
    ):
        assert fragment in out, (fragment, out)
    table = out.split("crossings (8):\n", 1)[1].splitlines()
    assert len(table) == 1 + 8  # header + one row per stop line


# -- bad input --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "fragments"),
    [
        (["plan", "--lambda", "-1"], ("--lambda: got -1; allowed: a number >= 0 and <= 1000",)),
        (
            ["plan", "--reliability", "2"],
            ("--reliability: got 2; allowed: a number >= 0 and <= 1",),
        ),
        (["plan", "--lambda", "abc"], ("--lambda: got 'abc'",)),
        (["plan", "no-such-scenario"], ("scenario: got 'no-such-scenario'",)),
    ],
)
def test_bad_input_is_one_line_exit_2(
    argv: list[str], fragments: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == EXIT_USAGE
    out, err = capsys.readouterr()
    assert out == ""
    assert_one_line_error(err, *fragments)


def test_out_that_is_a_file_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "a_file"
    target.write_text("x", encoding="utf-8")
    assert main(["plan", "--out", str(target)]) == EXIT_USAGE
    assert_one_line_error(capsys.readouterr().err, "--out: got", "a directory")


# -- infeasible -------------------------------------------------------------------------------


def test_infeasible_plan_exits_0_and_reports_violations(infeasible_out) -> None:
    out_dir, rc, out, err = infeasible_out
    assert rc == 0, err
    assert err == ""
    assert "INFEASIBLE" in out
    assert "violation:" in out
    doc = json.loads((out_dir / "plan.json").read_text("utf-8"))
    assert doc["feasible"] is False and doc["status"] == "infeasible"
    assert doc["violations"], doc
    v = doc["violations"][0]
    assert v["constraint"] in ("window", "deadline") and v["amount"] > 0.0 and v["detail"]
    assert tomllib.loads(doc["scenario_toml"])["eco"]["max_travel_time_s"] == 180.0
    assert {p.name for p in out_dir.iterdir()} == OUTPUT_FILES


def test_infeasible_summary_lists_the_violations() -> None:
    from ecoacc.planning.dp import EcoPlanner

    sc = load_scenario("arcadia").with_eco(max_travel_time_s=180.0)
    res = EcoPlanner(sc).solve()
    text = plan_output.format_plan_summary(res, scenario=sc)
    assert "INFEASIBLE" in text
    assert f"violations ({len(res.violations)}):" in text
    assert all(v.detail in text for v in res.violations)


def test_trade_off_options_reach_the_planner(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--trade-off lambda at a small lambda crosses a window later than the time budget
    allows; the budget's plan records its deadline = fastest x 1.015 (the default 1.5 %)."""
    assert main(["plan", "--out", str(tmp_path / "budget")]) == 0
    assert main(["plan", "--trade-off", "lambda", "--lambda", "0.1", "--out", str(tmp_path / "lam")]) == 0
    budget = json.loads((tmp_path / "budget" / "plan.json").read_text())
    lam = json.loads((tmp_path / "lam" / "plan.json").read_text())
    assert budget["trade_off"] == "time-budget" and lam["trade_off"] == "lambda"
    assert budget["deadline_s"] == pytest.approx(budget["fastest_travel_time_s"] * 1.015, rel=1e-9)
    assert budget["travel_time_s"] <= budget["deadline_s"] + 1e-6 < lam["travel_time_s"]
    assert lam["fastest_travel_time_s"] is None
    assert main(["plan", "--max-delay-pct", "101"]) == 2
    assert "--max-delay-pct: got 101" in capsys.readouterr().err
