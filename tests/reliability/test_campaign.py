"""The campaign: deterministic specs, campaign.json, replay files that re-run exactly, atomic output."""

from __future__ import annotations

import json
import tomllib

import pytest

import ecoacc.reliability.campaign as campaign
from ecoacc.config.scenario import load_scenario, scenario_from_mapping
from ecoacc.errors import ConfigError
from ecoacc.experiments.sweep import strip_timing
from ecoacc.reliability import draws
from ecoacc.reliability.campaign import campaign_specs, replay, replay_episode, run_campaign

REQUIRED = (
    "runs",
    "collisions_avoidable",
    "collisions_unavoidable",
    "red_light_violations",
    "strandings",
    "fallback_activations",
    "comfort_exceedances",
    "min_time_gap_s",
)


@pytest.fixture(scope="module")
def base():
    return load_scenario("arcadia")


def test_specs_are_deterministic_and_prefix_stable(base):
    a = campaign_specs(base, runs=4, seed=7)
    b = campaign_specs(base, runs=2, seed=7)
    assert a[:2] == b and a != campaign_specs(base, runs=4, seed=8)
    json.dumps(a)  # plain JSON


def test_builtin_corridors_fit_a_base_scenario_with_long_queue_delays():
    """arcadia_sumo's learned queue delays reach 47 s: a drawn cycle too short for them is
    stretched (green >= worst delay + extension + slack) instead of failing the scenario."""
    base = load_scenario("arcadia_sumo")
    worst_qd = max(s.queue_delay_s.max for s in base.signals[:1])
    for spec in campaign_specs(base, runs=60, seed=7):
        sc = scenario_from_mapping(tomllib.loads(spec["scenario_toml"]))
        for sig in sc.signals:
            worst = worst_qd + (sig.red_extension_s.max if sig.adaptive else 0.0)
            assert sig.green_s >= worst + draws.GREEN_SLACK_S - 0.15  # (red rounded to 0.1 s)
            assert draws.CYCLE_S[0] <= sig.cycle_s


@pytest.mark.parametrize("kw,match", [({"runs": 0}, "runs"), ({"seed": -1}, "seed"), ({"traffic": "vr"}, "traffic")])
def test_bad_campaign_options(base, kw, match):
    args = {"runs": 1, "seed": 0, **kw}
    with pytest.raises(ConfigError, match=match):
        campaign_specs(base, **args)


def test_campaign_writes_summary_and_replays(base, tmp_path, monkeypatch):
    monkeypatch.setattr(campaign, "failure_reasons", lambda ev: ["forced failure (test)"])
    out = run_campaign(base, runs=2, seed=3, out_dir=tmp_path, workers=1)
    assert all(k in out for k in REQUIRED) and out["runs"] == 2 and out["errors"] == 0
    on_disk = json.loads((tmp_path / "campaign.json").read_text("utf-8"))
    assert on_disk["runs"] == 2
    rec = json.loads((tmp_path / "runs" / "run000000.json").read_text("utf-8"))
    again = replay_episode(rec["replay"])
    assert json.loads(campaign.to_json(again.evaluation))["collisions"] == rec["evaluation"]["collisions"]
    assert again.evaluation["travel_time_s"] == rec["evaluation"]["travel_time_s"]
    first = replay(rec["replay"])
    assert strip_timing(first.summary.to_dict()) == strip_timing(replay(rec["replay"]).summary.to_dict())
    assert not list(tmp_path.rglob("*.tmp"))


def test_interrupted_campaign_leaves_no_partial_files_and_resumes(base, tmp_path, monkeypatch):
    real = campaign.campaign_run
    calls = []

    def flaky(spec):
        calls.append(spec["key"])
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(spec)

    monkeypatch.setattr(campaign, "campaign_run", flaky)
    with pytest.raises(KeyboardInterrupt):
        run_campaign(base, runs=3, seed=4, out_dir=tmp_path, workers=1)
    files = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert files == ["run000000.json"] and not (tmp_path / "campaign.json").exists()
    json.loads((tmp_path / "runs" / "run000000.json").read_text("utf-8"))
    monkeypatch.setattr(campaign, "campaign_run", real)
    out = run_campaign(base, runs=3, seed=4, out_dir=tmp_path, workers=1)
    assert out["runs"] == 3 and out["ran"] == 2


@pytest.mark.parametrize(
    "doc,match",
    [
        ("{", "JSON"),
        ('{"format": "x"}', "format"),
        ('{"format": "ecoacc-replay/1"}', "required"),
    ],
)
def test_bad_replay_files(tmp_path, doc, match):
    p = tmp_path / "r.json"
    p.write_text(doc, "utf-8")
    with pytest.raises(ConfigError, match=match):
        replay(p)


@pytest.mark.parametrize("damage", ["[]", "", '{"key": "run000000", "status": "ok"', "{}",
                                     '{"key": "run000000", "status": "ok", "evaluation": {}}'])
def test_resume_redoes_a_damaged_record_with_a_warning(base, tmp_path, damage):
    """A record that is not a list, truncated, empty or without its evaluation is not trusted:
    a warning names the file and the run is done again (never a traceback)."""
    import warnings

    out = tmp_path / "camp"
    run_campaign(base, runs=1, seed=3, out_dir=out, workers=1)
    rec_path = out / "runs" / "run000000.json"
    good = json.loads(rec_path.read_text())
    rec_path.write_text(damage)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = run_campaign(base, runs=1, seed=3, out_dir=out, workers=1)
    assert res["ran"] == 1 and res["errors"] == 0
    assert any("run000000.json" in str(w.message) for w in caught)
    assert strip_timing(json.loads(rec_path.read_text())["evaluation"]) == strip_timing(good["evaluation"])


def test_resume_into_a_folder_of_another_campaign_runs_again_what_was_made_for_other_specs(base, tmp_path):
    """Records carry their spec's digest. Resuming with another seed into the same folder (the
    same keys, other draws) runs every run again with a warning, instead of mixing the two
    campaigns; resuming with the same seed runs nothing; a record without a digest (an older
    version's) is run again."""
    import warnings

    out = tmp_path / "camp"
    first = run_campaign(base, runs=2, seed=3, out_dir=out, workers=1)
    recs = {p.name: json.loads(p.read_text()) for p in (out / "runs").iterdir()}
    specs = {sp["key"]: sp for sp in campaign_specs(base, runs=2, seed=3)}
    assert all(r["spec_digest"] == campaign.spec_digest(specs[r["key"]]) for r in recs.values())
    assert run_campaign(base, runs=2, seed=3, out_dir=out, workers=1)["ran"] == 0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        other = run_campaign(base, runs=2, seed=4, out_dir=out, workers=1)
    assert other["ran"] == 2 and any("made for other specs" in str(w.message) for w in caught)
    seeds = {json.loads(p.read_text())["seed"] for p in (out / "runs").iterdir()}
    assert seeds == {sp["seed"] for sp in campaign_specs(base, runs=2, seed=4)} != {r["seed"] for r in recs.values()}
    assert first["runs"] == other["runs"] == 2
    path = out / "runs" / "run000000.json"
    old = json.loads(path.read_text())
    old.pop("spec_digest")
    path.write_text(json.dumps(old))
    with pytest.warns(UserWarning, match="made for other specs"):
        assert run_campaign(base, runs=2, seed=4, out_dir=out, workers=1)["ran"] == 1


def test_a_million_runs_are_streamed_not_drawn_up_front(base):
    """--runs 1,000,000: the specs come one at a time (the first within seconds), and more is
    refused in one line (was: 120 s and 800 MB before anything was written)."""
    import itertools
    import time

    from ecoacc.reliability.campaign import MAX_RUNS, iter_campaign_specs

    t0 = time.perf_counter()
    first = list(itertools.islice(iter_campaign_specs(base, runs=MAX_RUNS, seed=7), 3))
    assert time.perf_counter() - t0 < 5.0
    assert first == campaign_specs(base, runs=3, seed=7)  # the same draws as a short campaign
    with pytest.raises(ConfigError, match="runs"):
        iter_campaign_specs(base, runs=MAX_RUNS + 1, seed=7)


@pytest.mark.parametrize(
    "key,value,name",
    [("initial_v_mps", 500, "initial_v_mps"), ("mass_factor", 0, "mass_factor"),
     ("initial_v_mps", "fast", "initial_v_mps"), ("initial_v_mps", float("nan"), "initial_v_mps"),
     ("radar_range_m", True, "radar_range_m"),
     ("density_veh_per_km", [1], "density_veh_per_km"), ("events", [], "events")],
)
def test_replay_env_options_are_checked_field_by_field(base, key, value, name):
    """Out-of-range, NaN, string, boolean and list values in a replay's env_options: one
    ConfigError naming the field (they were tracebacks, or accepted: radar_range_m = true)."""
    from ecoacc.reliability.campaign import run_spec

    spec = campaign_specs(base, runs=1, seed=1)[0]
    spec["env_options"][key] = value
    with pytest.raises(ConfigError, match=name):
        run_spec(spec)


def test_a_failed_runs_replay_file_carries_the_queue_delays_its_planner_ran_on(base, tmp_path, monkeypatch):
    """A failed run's replay file is its spec, its reasons and, when its record has them, the
    learned queue delays its planner ran on (a SUMO spec's; here put into the record by hand)."""
    real = campaign.campaign_run
    pmfs = [{"values": [3.0], "probs": [1.0], "source": "learned"}] * len(base.signals)

    def failing(spec):
        return {**real(spec), "failed": True, "reasons": ["made to fail"], "learned_queue_delays": pmfs}

    monkeypatch.setattr(campaign, "campaign_run", failing)
    run_campaign(base, runs=1, seed=3, out_dir=tmp_path, workers=1)
    doc = json.loads((tmp_path / "replays" / "run000000.json").read_text())
    assert doc["learned_queue_delays"] == pmfs and doc["reasons"] == ["made to fail"]
    assert doc["scenario_toml"] == campaign_specs(base, runs=1, seed=3)[0]["scenario_toml"]
