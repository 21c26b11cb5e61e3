"""Outputs never mix two runs, never half-written; user strings are drawn as written."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib

import pytest

from ecoacc.cli import main
from ecoacc.config.scenario import load_scenario, scenario_to_toml
from ecoacc.io import atomic_write_files, lock_folder

SHORT = dict(length_m=300.0)


def _short_scenario(tmp_path, name: str) -> str:
    import dataclasses

    sc = load_scenario("arcadia")
    sc = sc.replace(name=name, road=dataclasses.replace(sc.road, **SHORT), signals=(),
                    eco=dataclasses.replace(sc.eco, max_travel_time_s=100.0))
    path = tmp_path / "short.toml"
    path.write_text(scenario_to_toml(sc), "utf-8")
    return str(path)


def test_a_mathtext_name_is_drawn_as_written(tmp_path, capsys):
    """A scenario named ``$\\frac{$`` (broken mathtext) writes every output, figures included."""
    out = tmp_path / "out"
    path = _short_scenario(tmp_path, "$\\frac{$")
    assert main(["run", path, "--traffic", "none", "--controller", "acc-only", "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "trace.csv", "scenario.toml", "signals.csv", "trip.png", "torque.png"} <= names
    assert json.loads((out / "summary.json").read_text())["scenario"] == "$\\frac{$"


def test_a_failing_figure_leaves_the_earlier_run_untouched(tmp_path):
    """If producing any file fails, nothing is moved: the folder keeps the earlier run whole."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"run": 1}')
    (out / "trace.csv").write_text("run 1")

    def broken(fh):
        raise RuntimeError("figure failed")

    with pytest.raises(RuntimeError):
        atomic_write_files(out, [("trace.csv", lambda fh: fh.write(b"run 2")), ("speed_time.png", broken),
                                 ("summary.json", lambda fh: fh.write(b'{"run": 2}'))], stale=["summary.json"])
    assert (out / "summary.json").read_text() == '{"run": 1}' and (out / "trace.csv").read_text() == "run 1"
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "trace.csv"]  # no staged leftovers


def test_a_second_writer_gets_a_one_line_error(tmp_path):
    """While one process holds ``--out`` another ``ecoacc run --out`` into it exits 2 at once."""
    out = tmp_path / "out"
    lock_folder(out)  # this process writes there
    path = _short_scenario(tmp_path, "short")
    proc = subprocess.run([sys.executable, "-m", "ecoacc", "run", path, "--traffic", "none",
                           "--controller", "acc-only", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "no other ecoacc process" in err[0]
    assert not (out / "summary.json").exists()


def test_a_rerun_replaces_the_whole_run(tmp_path, capsys):
    """A second run into the same folder: every file is the second run's (its seed)."""
    out = tmp_path / "out"
    path = _short_scenario(tmp_path, "short")
    for seed in ("1", "2"):
        assert main(["run", path, "--traffic", "builtin", "--seed", seed, "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text())["seed"] == 2
    assert tomllib.loads((out / "scenario.toml").read_text())["name"] == "short"


@pytest.mark.parametrize("argv", [
    ["run", "{bad}", "--out", "{out}"],                                       # the scenario fails validation
    ["run", "arcadia", "--controller", "glosa", "--traffic", "none", "--out", "{out}"],  # a bad combination
    ["compare", "{bad}", "--out", "{out}"],
])
def test_a_command_that_fails_leaves_no_output_folder_behind(tmp_path, argv):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n[road]\nlength_m = 100.0\nspeed_limit_mps = 10.0\n', "utf-8")  # no [vehicle]
    out = tmp_path / "out"
    assert main([a.format(bad=bad, out=out) for a in argv]) == 2
    assert not out.exists()
