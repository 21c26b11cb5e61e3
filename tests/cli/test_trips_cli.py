"""``ecoacc run`` and ``ecoacc compare`` end to end (headless, built-in environment)."""

from __future__ import annotations

import csv
import json

import pytest

from ecoacc.cli import main

SUMMARY_KEYS = {
    "scenario", "controller", "traffic", "seed", "lambda", "reliability", "completed", "travel_time_s",
    "distance_m", "wheel_energy_kwh", "stops", "mean_speed_mps", "std_speed_mps", "min_gap_m",
    "red_light_violations", "collisions", "mpc_solve_ms", "planner_solve_ms", "fallback_steps",
    "final_speed_mps", "wheel_energy_kwh_at_equal_final_speed",
}
TRACE_COLUMNS = {"t_s", "s_m", "v_mps", "a_mps2", "wheel_torque_nm", "v_ref_mps", "gap_m", "lead_v_mps",
                 "next_signal_m", "next_signal_state"}


def test_run_writes_summary_trace_and_figures(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--traffic", "builtin", "--seed", "2", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["seed"] == 2 and summary["traffic"] == "builtin" and summary["controller"] == "eco-acc"
    assert summary["completed"] is True
    assert summary["red_light_violations"] == 0 and summary["collisions"] == 0
    assert summary["distance_m"] == pytest.approx(2600.0, abs=5.0)
    # energy at equal final speed adds exactly the missing kinetic energy
    m = 1950.37
    missing = 0.5 * m * (15.0**2 - summary["final_speed_mps"] ** 2) / 3.6e6
    assert summary["wheel_energy_kwh_at_equal_final_speed"] == pytest.approx(
        summary["wheel_energy_kwh"] + missing, rel=1e-9, abs=1e-12)
    with open(out / "trace.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert TRACE_COLUMNS <= set(rows[0])
    assert len(rows) == summary["steps"]
    # trace and summary agree: the trace's last time plus one step is the travel time
    assert float(rows[-1]["t_s"]) + 0.2 == pytest.approx(summary["travel_time_s"], abs=1e-6)
    for name in ("trip.png", "torque.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "scenario.toml").read_text().startswith("name = ")
    assert not list(out.glob(".*.tmp"))


def test_compare_prints_and_writes_the_table(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "--traffic", "none", "--seeds", "1", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "eco-acc" in text and "acc-only" in text and "eco-offline" in text
    data = json.loads((out / "compare.json").read_text())
    rows = {r["controller"]: r for r in data["table"]}
    assert set(rows) == {"eco-acc", "acc-only", "eco-offline"}
    # free flow on arcadia: ECO-ACC uses at least 40 % less energy at <= 3 % more time
    assert rows["eco-acc"]["energy_kwh_vs_acc_only_pct"] <= -40.0
    assert rows["eco-acc"]["time_s_vs_acc_only_pct"] <= 3.0
    for r in rows.values():
        assert r["red_light_violations"] == 0 and r["collisions"] == 0 and r["completed"] == r["runs"]
    assert (out / "eco-acc_seed0" / "summary.json").is_file()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [(["run", "--seed", "-1"], "--seed"), (["run", "--lambda", "nan"], "--lambda"),
     (["run", "--traffic", "vissim"], "--traffic"), (["compare", "--seeds", "0"], "--seeds"),
     (["run", "no/such/scenario.toml"], "scenario")],
)
def test_bad_options_are_one_line_errors(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "Traceback" not in err[0]


def test_campaign_writes_counts_and_replay_reruns_a_run_exactly(tmp_path, capsys):
    from ecoacc.config.scenario import load_scenario
    from ecoacc.reliability.campaign import campaign_run, campaign_specs

    out = tmp_path / "camp"
    assert main(["campaign", "--runs", "2", "--seed", "3", "--workers", "1", "--out", str(out)]) == 0
    data = json.loads((out / "campaign.json").read_text())
    for key in ("runs", "collisions_avoidable", "collisions_unavoidable", "red_light_violations", "strandings",
                "fallback_activations", "comfort_exceedances", "min_time_gap_s"):
        assert key in data
    assert data["runs"] == 2
    # a replay file is a run spec: `run --replay` re-runs it to the same trajectory
    spec = campaign_specs(load_scenario("arcadia"), runs=1, seed=3)[0]
    path = tmp_path / "replay.json"
    path.write_text(json.dumps(spec))
    assert main(["run", "--replay", str(path), "--out", str(tmp_path / "rep")]) == 0
    replayed = json.loads((tmp_path / "rep" / "summary.json").read_text())
    direct = campaign_run(spec)["summary"]
    assert replayed["travel_time_s"] == pytest.approx(direct["travel_time_s"], abs=1e-9)
    assert replayed["steps"] == direct["steps"]
    assert (tmp_path / "rep" / "trip.png").is_file()
    # --no-figures holds for a replay too: the same run, no PNG
    assert main(["run", "--replay", str(path), "--no-figures", "--out", str(tmp_path / "rep2")]) == 0
    again = json.loads((tmp_path / "rep2" / "summary.json").read_text())
    assert again["travel_time_s"] == replayed["travel_time_s"]
    assert not list((tmp_path / "rep2").glob("*.png"))


def test_glosa_needs_sumo_traffic(capsys):
    assert main(["run", "--controller", "glosa", "--traffic", "builtin"]) == 2
    assert "--traffic sumo" in capsys.readouterr().err


def test_run_prints_the_fuel_it_writes_and_skips_figures_when_asked(tmp_path, capsys):
    """With --out the summary line shows FASTSim's equivalent fuel, the same number as
    summary.json (to its printed 0.1 g); --no-figures writes everything but the two PNGs."""
    out = tmp_path / "run"
    assert main(["run", "--traffic", "none", "--controller", "acc-only", "--no-figures", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fuel_status"] == "ok" and summary["fuel_equiv_g"] > 0.0
    assert f"equivalent fuel  {summary['fuel_equiv_g']:.1f} g" in printed
    assert (out / "trace.csv").exists() and not list(out.glob("*.png"))


def test_run_without_out_prints_fuel_too(capsys):
    assert main(["run", "--traffic", "none", "--controller", "acc-only"]) == 0
    assert "equivalent fuel  " in capsys.readouterr().out


def test_run_one_without_fuel_leaves_fuel_not_computed():
    from ecoacc.config.scenario import load_scenario
    from ecoacc.experiments.runs import format_summary, run_one

    res = run_one(load_scenario("arcadia"), controller="acc-only", traffic="none", seed=0, fuel=False)
    d = res.summary.to_dict()
    assert d["fuel_status"] == "not computed" and d["fuel_equiv_g"] is None
    assert "equivalent fuel" not in format_summary(d)
