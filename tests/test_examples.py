"""Every script and notebook in ``examples/`` runs as a user would run it, and the docs site
builds with ``mkdocs build --strict`` (a warning, e.g. a broken link, fails it)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
SCRIPTS = sorted(p.name for p in EXAMPLES.glob("*.py"))
TIMEOUT_S = 300


def _run(args: list[str], cwd: Path) -> str:
    proc = subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


def test_every_example_script_is_checked_here():
    assert SCRIPTS == ["compare_controllers.py", "learn_signal_from_atspm.py", "own_corridor.py"]


def test_compare_controllers_shows_eco_acc_saving_energy_with_no_red_light_crossed(tmp_path):
    out = _run([str(EXAMPLES / "compare_controllers.py"), "--seeds", "2"], tmp_path)
    runs = re.findall(r"^(eco-acc|acc-only) +seed (\d): ([\d.]+) kWh, .* (\d+) red-light violations, (\d+) collisions$",
                      out, flags=re.M)
    assert len(runs) == 4 and all(r[3] == "0" and r[4] == "0" for r in runs)
    eco = [float(r[2]) for r in runs if r[0] == "eco-acc"]
    acc = [float(r[2]) for r in runs if r[0] == "acc-only"]
    # the printed mean is the mean of the printed per-seed differences (rounding of 3 decimals)
    (mean,) = re.findall(r"ECO-ACC vs ACC-only: ([-+][\d.]+) %", out)
    expected = sum(100 * (e - a) / a for e, a in zip(eco, acc, strict=True)) / 2
    assert float(mean) == pytest.approx(expected, abs=0.5)
    assert float(mean) < 0.0  # ECO-ACC spends less on this corridor with traffic (about -16 %)


def test_own_corridor_writes_what_ecoacc_run_writes(tmp_path):
    out = _run([str(EXAMPLES / "own_corridor.py"), str(tmp_path / "trip")], tmp_path)
    assert out.startswith("plan: optimal")
    summary = json.loads((tmp_path / "trip" / "summary.json").read_text("utf-8"))
    assert summary["completed"] and summary["red_light_violations"] == 0 and summary["collisions"] == 0
    resolved = tomllib.loads((tmp_path / "trip" / "scenario.toml").read_text("utf-8"))
    assert resolved["name"] == "my-corridor" and len(resolved["signals"]) == 3


def test_learn_signal_from_atspm_puts_the_real_intersection_into_the_corridor(tmp_path):
    from ecoacc.config.scenario import load_scenario

    out = _run([str(EXAMPLES / "learn_signal_from_atspm.py"), str(tmp_path / "learned.toml")], tmp_path)
    (cycle,) = re.findall(r"median cycle ([\d.]+) s", out)
    sc = load_scenario(tmp_path / "learned.toml")
    assert sc.signals[0].cycle_s == pytest.approx(float(cycle), abs=1e-9)
    assert sc.signals[0].adaptive and len(sc.signals) == 3
    assert re.search(r"eco-acc: .* 0 red-light violations, 0 collisions", out)


def test_the_notebook_runs_top_to_bottom(tmp_path):
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(EXAMPLES / "trip.ipynb", as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "stored without outputs"
    NotebookClient(nb, timeout=TIMEOUT_S, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT)}}).execute()
    texts = [o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert any(o.get("output_type") == "display_data" for c in nb.cells if c.cell_type == "code"
               for o in c.outputs), "the figure is drawn"
    (saving,) = re.findall(r"ECO-ACC vs ACC-only: ([-+][\d.]+) % wheel energy", "".join(texts))
    assert float(saving) < 0.0


def test_the_docs_site_builds_strictly(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
                          cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "WARNING" not in proc.stderr
    api = (tmp_path / "site" / "api" / "index.html").read_text("utf-8")
    assert "One closed-loop episode" in api  # the reference is generated from the docstrings
    pages = {p.parent.name for p in (tmp_path / "site").glob("*/index.html")}
    assert {"getting-started", "scenarios", "schema", "sumo", "signal-data", "api"} <= pages
