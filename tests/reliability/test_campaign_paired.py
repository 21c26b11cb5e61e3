"""A paired campaign (``ecoacc campaign --paired``): each draw runs with ECO-ACC and with ACC-only,
everything else the same, and campaign.json compares them draw by draw."""

from __future__ import annotations

import json
import statistics

import pytest

import ecoacc.reliability.campaign as campaign
from ecoacc.cli.app import main
from ecoacc.config.scenario import load_scenario
from ecoacc.reliability.campaign import campaign_run, campaign_specs, paired_comparison, run_campaign

ONLY_PAIRING = ("key", "controller", "paired")  # what pairing changes in a draw's spec


@pytest.fixture(scope="module")
def base():
    return load_scenario("arcadia")


def test_a_paired_draw_is_the_unpaired_draw_with_each_controller(base):
    plain = campaign_specs(base, runs=5, seed=11)
    paired = campaign_specs(base, runs=5, seed=11, paired=True)
    assert len(paired) == 10
    for i, spec in enumerate(plain):
        eco, acc = paired[2 * i], paired[2 * i + 1]
        assert (eco["controller"], acc["controller"]) == ("eco-acc", "acc-only")
        assert (eco["key"], acc["key"]) == (f"{spec['key']}-eco-acc", f"{spec['key']}-acc-only")
        for other in (eco, acc):
            assert {k: v for k, v in other.items() if k not in ONLY_PAIRING} == \
                   {k: v for k, v in spec.items() if k not in ONLY_PAIRING}


def test_a_paired_run_is_the_unpaired_run_of_its_draw(base):
    plain = campaign_specs(base, runs=8, seed=11)
    i = next(k for k, sp in enumerate(plain) if sp["controller"] == "eco-acc")
    spec = next(sp for sp in campaign_specs(base, runs=i + 1, seed=11, paired=True)
                if sp["index"] == i and sp["controller"] == "eco-acc")
    a, b = campaign_run(plain[i]), campaign_run(spec)
    assert a["status"] == b["status"] == "ok"
    assert a["evaluation"] == b["evaluation"] and a["summary"] == b["summary"]


def _rec(i, controller, time_s, energy_kwh, *, completed=True, status="ok", control=None):
    return {"index": i, "controller": controller, "status": status, "paired": True, "signal_control": control,
            "trip": {"completed": completed, "travel_time_s": time_s,
                     "wheel_energy_kwh_at_equal_final_speed": energy_kwh}}


def test_the_comparison_counts_complete_pairs_only_and_its_figures_are_the_hand_computed_ones():
    recs = [
        _rec(0, "eco-acc", 110.0, 0.6, control="fixed"), _rec(0, "acc-only", 100.0, 1.0, control="fixed"),
        _rec(1, "eco-acc", 90.0, 0.5, control="actuated"), _rec(1, "acc-only", 100.0, 1.0, control="actuated"),
        _rec(2, "eco-acc", 130.0, 0.8, control="actuated"), _rec(2, "acc-only", 100.0, 1.0, control="actuated"),
        _rec(3, "eco-acc", 500.0, 0.1, completed=False), _rec(3, "acc-only", 100.0, 1.0),  # not completed
        _rec(4, "eco-acc", 100.0, 1.0),  # its partner missing
        _rec(5, "eco-acc", 100.0, 1.0), _rec(5, "acc-only", 100.0, 1.0, status="error"),  # partner failed
    ]
    pc = paired_comparison(recs)
    assert pc["draws"] == 3 and pc["draws_with_both_runs"] == 4
    t = pc["time_change_pct"]
    assert t["median"] == pytest.approx(10.0) and t["mean"] == pytest.approx(10.0)
    assert (t["min"], t["max"]) == (pytest.approx(-10.0), pytest.approx(30.0))
    e = pc["energy_change_pct"]
    assert e["median"] == pytest.approx(-40.0) and e["min"] == pytest.approx(-50.0)
    assert pc["median_trip_s_eco-acc"] == 110.0 and pc["median_trip_s_acc-only"] == 100.0
    act = pc["by_signal_control"]["actuated"]
    assert act["draws"] == 2 and act["time_change_pct"]["median"] == pytest.approx(10.0)
    assert pc["by_signal_control"]["fixed"]["time_change_pct"]["max"] == pytest.approx(10.0)
    assert [w["index"] for w in pc["worst_time"]] == [2, 0, 1]


def test_paired_cli_writes_both_runs_of_each_draw_and_compares_them_from_the_records(tmp_path, capsys):
    out = tmp_path / "camp"
    assert main(["campaign", "--runs", "3", "--seed", "5", "--traffic", "none", "--paired", "--workers", "1",
                 "--out", str(out), "-q"]) == 0
    assert "median_trip_s_eco-acc" in capsys.readouterr().out
    result = json.loads((out / "campaign.json").read_text())
    recs = {p.stem: json.loads(p.read_text()) for p in (out / "runs").glob("*.json")}
    assert sorted(recs) == [f"run00000{i}-{c}" for i in range(3) for c in ("acc-only", "eco-acc")]
    assert result["runs"] == 6 and result["draws"] == 3
    # the oracle: the draws where both completed, from the records on disk
    both = [i for i in range(3)
            if all(recs[f"run00000{i}-{c}"]["summary"]["completed"] for c in ("eco-acc", "acc-only"))]
    pc = result["paired"]
    assert pc["draws"] == len(both) > 0
    for c in ("eco-acc", "acc-only"):
        assert pc[f"median_trip_s_{c}"] == statistics.median(recs[f"run00000{i}-{c}"]["summary"]["travel_time_s"]
                                                            for i in both)
    changes = [100.0 * (recs[f"run00000{i}-eco-acc"]["summary"]["travel_time_s"]
                        / recs[f"run00000{i}-acc-only"]["summary"]["travel_time_s"] - 1.0) for i in both]
    assert pc["time_change_pct"]["max"] == pytest.approx(max(changes), abs=1e-9)


def test_a_paired_campaign_resumes_without_running_a_run_again(base, tmp_path, monkeypatch):
    run_campaign(base, runs=2, seed=3, traffic="none", out_dir=tmp_path, workers=1, paired=True)
    monkeypatch.setattr(campaign, "campaign_run", lambda spec: pytest.fail(f"ran {spec['key']} again"))
    again = run_campaign(base, runs=2, seed=3, traffic="none", out_dir=tmp_path, workers=1, paired=True)
    assert again["ran"] == 0 and again["runs"] == 4
