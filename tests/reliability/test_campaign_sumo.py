"""The campaign on SUMO: replayable specs on the shipped network, a tiny campaign, exact replay."""

from __future__ import annotations

import importlib.util
import json
import tomllib

import pytest

from ecoacc.cli import main
from ecoacc.config.scenario import load_scenario, scenario_from_mapping
from ecoacc.envs.sumo import SumoOptions
from ecoacc.envs.sumo import network as sumo_net
from ecoacc.errors import ConfigError
from ecoacc.evaluation.truth import simulator_contacts
from ecoacc.experiments.runs import to_json
from ecoacc.reliability.campaign import REPLAY_FORMAT, campaign_specs, replay_episode, run_spec, spec_parts
from ecoacc.reliability.draws import CYCLE_S, GREEN_SLACK_S, RED_FRACTION, SUMO_DEMAND_SCALE

HAVE_LIBSUMO = importlib.util.find_spec("libsumo") is not None
needs_sumo = (
    pytest.mark.sumo,
    pytest.mark.skipif(not HAVE_LIBSUMO, reason="libsumo is not installed: pip install 'ecoacc[sumo]'"),
)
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
SEED = 377  # its first two runs: acc-only on drawn roads of 161 and 198 m, fixed-time programs; run 1 with faults
SUMMARY_KEYS = ("completed", "travel_time_s", "stops", "collisions", "red_light_violations", "fallback_steps",
                "control_sources", "min_gap_m", "steps", "wheel_energy_kwh_at_equal_final_speed")


@pytest.fixture(scope="module")
def base():
    return load_scenario("arcadia_sumo")


def _scenario(spec):
    return scenario_from_mapping(tomllib.loads(spec["scenario_toml"]))


def test_sumo_specs_are_deterministic_replayable_and_fit_the_network(base, tmp_path, monkeypatch):
    from ecoacc.envs.sumo.build import corridor_files, fits_shipped

    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path / "cache"))
    a = campaign_specs(base, runs=6, seed=SEED, traffic="sumo")
    assert a == campaign_specs(base, runs=6, seed=SEED, traffic="sumo")
    assert a[:3] == campaign_specs(base, runs=3, seed=SEED, traffic="sumo")
    assert a != campaign_specs(base, runs=6, seed=SEED + 1, traffic="sumo")
    assert json.loads(json.dumps(a)) == a  # plain JSON: the spec is the replay document
    kinds = set()
    for sp in a:
        assert sp["format"] == REPLAY_FORMAT and sp["traffic"] == "sumo"
        assert set(sp["env_options"]) == {"signals", "demand_scale"}
        assert sp["env_options"]["signals"] in sumo_net.SIGNAL_MODES
        assert SUMO_DEMAND_SCALE[0] <= sp["env_options"]["demand_scale"] <= SUMO_DEMAND_SCALE[1]
        sc = _scenario(sp)
        # the network SUMO runs on has the scenario's stop lines: the shipped one for the base's
        # road, one built for a drawn road (read back and checked independently of the builder)
        net_file, _ = corridor_files(sc)
        sumo_net.check_scenario_fits(sumo_net.load_corridor(net_file), sc)
        own_road = [s.position_m for s in sc.signals] == [s.position_m for s in base.signals]
        kinds.add(own_road)
        assert fits_shipped(sc) == own_road and (sc.road == base.road) == own_road
        actuated = sp["env_options"]["signals"] == "actuated"
        for k, sig in enumerate(sc.signals):
            orig = base.signals[k % len(base.signals)]
            assert sig.queue_delay_s == orig.queue_delay_s and sig.adaptive == actuated
            assert RED_FRACTION[0] - 0.01 <= sig.red_s / sig.cycle_s <= RED_FRACTION[1] + 0.01
            assert sig.cycle_s >= CYCLE_S[0] and 0.0 <= sig.offset_s < sig.cycle_s
            worst = sig.queue_delay_s.max + (sig.red_extension_s.max if actuated else 0.0)
            assert sig.green_s >= worst + GREEN_SLACK_S - 0.1
            assert sumo_net.side_green_s(sig) > 0.0  # SUMO's program can be written
        reds = sum(s.red_s + s.yellow_s for s in sc.signals)
        assert sp["max_time_s"] == sc.eco.max_travel_time_s > sc.road.free_flow_time_s() + reds
        scen, parts = spec_parts(sp)
        assert parts["traffic"] == "sumo" and isinstance(parts["env_options"], SumoOptions)
        assert parts["env_options"].signals == sp["env_options"]["signals"]
        assert parts["loop_options"].max_time_s == sp["max_time_s"] and scen == sc
    assert kinds == {True, False}, "both the base's road and drawn roads among six runs"
    cycles = {tuple(s.cycle_s for s in _scenario(sp).signals) for sp in a}
    offsets = {tuple(s.offset_s for s in _scenario(sp).signals) for sp in a}
    assert len(cycles) == len(offsets) == len(a)  # the timings are randomised per run
    assert len({sp["seed"] for sp in a}) == len(a)


def test_bad_traffic_and_unfitting_scenarios_are_config_errors(base, capsys, tmp_path, monkeypatch):
    with pytest.raises(ConfigError, match="traffic") as exc:
        campaign_specs(base, runs=1, seed=0, traffic="vissim")
    assert exc.value.field == "traffic" and "'sumo'" in str(exc.value)
    spec = campaign_specs(base, runs=1, seed=0, traffic="sumo")[0]
    with pytest.raises(ConfigError, match="replay.traffic"):
        run_spec(dict(spec, traffic="vissim"))
    with pytest.raises(ConfigError, match=r"replay\.env_options\.initial_v_mps"):  # an EnvOptions field
        run_spec(dict(spec, env_options={"initial_v_mps": 3.0}))
    with pytest.raises(ConfigError, match=r"replay\.env_options\.ego"):  # the campaign drives our plant
        run_spec(dict(spec, env_options={"ego": "glosa"}))
    with pytest.raises(ConfigError, match=r"options\.signals"):
        run_spec(dict(spec, env_options={"signals": "adaptive"}))
    builtin_corridor = _scenario(campaign_specs(load_scenario("arcadia"), runs=1, seed=0, traffic="builtin")[0])
    # a random built-in corridor does not fit the shipped network: its own is built before any run
    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path))
    campaign_specs(builtin_corridor, runs=1, seed=0, traffic="sumo")
    (built,) = (p for p in (tmp_path / "sumo").iterdir() if p.is_dir())
    stops = sumo_net.load_corridor(built / sumo_net.NET_FILE).stop_lines_m
    assert stops == pytest.approx([sg.position_m for sg in builtin_corridor.signals], abs=0.01)
    assert main(["campaign", "--traffic", "vissim", "--runs", "1", "--out", "unused"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--traffic" in err[0] and "sumo" in err[0]


def test_sumo_collision_reports_are_counted_once_per_contact_and_classified():
    dt = 0.2
    reports = [
        {"t_s": 10.0, "other": "f1", "ego_role": "victim", "type": "collision", "same_lane": True},
        {"t_s": 10.2, "other": "f1", "ego_role": "victim", "type": "collision", "same_lane": True},  # same contact
        {"t_s": 50.0, "other": "s7", "ego_role": "victim", "type": "junction", "same_lane": False},
        {"t_s": 80.0, "other": "l3", "ego_role": "collider", "type": "collision", "same_lane": True},
        {"t_s": 90.0, "other": "l4", "ego_role": "collider", "type": "collision", "same_lane": True},
    ]
    gap_hits = [{"t_s": 90.2, "avoidable": False}]  # the truth log saw the last one (classified kinematically)
    out = simulator_contacts(reports, gap_hits, dt)
    assert [(c["t_s"], c["other"], c["avoidable"]) for c in out] == [
        (10.0, "f1", False),  # rear-ended by a follower on the ego's lane
        (50.0, "s7", True),  # crossing traffic hit the ego in the junction: counted against it
        (80.0, "l3", True),  # the ego hit something its gap did not show
    ]
    assert all(c["source"] == "simulator" for c in out)


@needs_sumo[0]
@needs_sumo[1]
def test_sumo_campaign_writes_counts_and_a_replay_reruns_a_run_exactly(base, tmp_path, capsys):
    out = tmp_path / "camp"
    argv = ["campaign", "arcadia_sumo", "--traffic", "sumo", "--runs", "2", "--seed", str(SEED), "--workers", "2",
            "--out", str(out)]
    assert main(argv) == 0  # two SUMO runs at once: each in its own spawned worker process
    data = json.loads((out / "campaign.json").read_text("utf-8"))
    assert all(k in data for k in REQUIRED)
    assert data["runs"] == 2 and data["errors"] == 0 and data["traffic"] == "sumo"
    assert sorted(p.stem for p in (out / "replays").glob("*.json")) == sorted(data["failing_keys"])
    recs = {k: json.loads((out / "runs" / f"{k}.json").read_text("utf-8")) for k in ("run000000", "run000001")}
    for rec in recs.values():
        assert rec["status"] == "ok" and rec["traffic"] == "sumo"
        ev = rec["evaluation"]
        assert set(ev["simulator"]) == {"collisions_all_vehicles", "ego_collision_reports", "junction_false_alarms",
                                  "start_cleared_every_lane", "start_cleared_followers"}
        assert ev["collisions_avoidable"] + ev["collisions_unavoidable"] == len(ev["collisions"])
        assert (rec["summary"]["collisions"] == 0) == (ev["collisions"] == [])  # SUMO's reports counted too
        assert ev["min_gap_m"] == pytest.approx(rec["summary"]["min_gap_m"])  # truth rows = the loop's truth
    assert recs["run000001"]["fault_families"] and recs["run000001"]["evaluation"]["faults_injected"]
    # the spec is the replay document: `ecoacc run --replay` re-runs it to the same trip (faults included)
    spec = campaign_specs(base, runs=2, seed=SEED, traffic="sumo")[1]
    path = tmp_path / "replay.json"
    path.write_text(json.dumps(spec), "utf-8")
    capsys.readouterr()
    assert main(["run", "--replay", str(path), "--out", str(tmp_path / "rep")]) == 0
    replayed = json.loads((tmp_path / "rep" / "summary.json").read_text("utf-8"))
    assert replayed["traffic"] == "sumo"
    assert {k: replayed[k] for k in SUMMARY_KEYS} == recs["run000001"]["summary"]
    again = replay_episode(path)  # and a second time, in this process
    assert {k: again.result.summary.to_dict()[k] for k in SUMMARY_KEYS} == recs["run000001"]["summary"]
    assert json.loads(to_json(again.evaluation)) == recs["run000001"]["evaluation"]


@needs_sumo[0]
@needs_sumo[1]
def test_a_planning_controller_learns_the_drawn_corridors_own_queue_delays(base, tmp_path, monkeypatch):
    """SUMO specs ask for the draw's learned queue delays (built-in ones keep the scenario's);
    eco-acc's scenario gets the PMFs of the draw's own SUMO history (its programs and demand),
    acc-only's is the spec's as drawn (it plans nothing); a bad value names the field."""
    from ecoacc.config.scenario import Pmf
    from ecoacc.history import queue_history as qh
    from ecoacc.reliability.replay import planner_scenario

    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(qh, "_memory", {})
    spec = campaign_specs(base, runs=10, seed=SEED, traffic="sumo", paired=True)
    assert {sp["queue_delays"] for sp in spec} == {"learned"}
    assert campaign_specs(load_scenario("arcadia"), runs=1, seed=0)[0]["queue_delays"] == "scenario"
    # draw 9: actuated programs at demand x1.1 on a drawn road of 551 m, 2 signals; a warm-up of
    # its own, so that the run's signal mode, demand and warm-up all reach the history
    eco, acc = ({**sp, "env_options": {**sp["env_options"], "warmup_s": 150.0}} for c in ("eco-acc", "acc-only")
                for sp in spec if sp["index"] == 9 and sp["controller"] == c)
    drawn, parts = spec_parts(eco)
    eo = parts["env_options"]
    assert (eo.signals, eo.demand_scale, eo.warmup_s) == ("actuated", 1.1, 150.0)
    learned = qh.learned_queue_delays(drawn, signals="actuated", demand_scale=1.1, warmup_s=150.0)
    got = planner_scenario(eco, drawn, parts)
    zero = Pmf(values=(0.0,), probs=(1.0,))  # an oversaturated signal's (queue_history)
    assert [s.queue_delay_s for s in got.signals] == [
        zero if qh.oversaturated(x, drawn.eco.reliability) else x.pmf for x in learned]
    assert [s.queue_delay_s for s in got.signals] != [s.queue_delay_s for s in drawn.signals]
    for other in ({"signals": "fixed"}, {"warmup_s": 240.0}):  # (the demand: tests/history/test_queue_history.py)
        kw = {"signals": "actuated", "demand_scale": 1.1, "warmup_s": 150.0, **other}
        assert [x.pmf for x in qh.learned_queue_delays(drawn, **kw)] != [x.pmf for x in learned], other
    assert planner_scenario(acc, *spec_parts(acc)) == _scenario(acc)
    assert planner_scenario(dict(eco, queue_delays="scenario"), drawn, parts) == drawn
    import ecoacc.reliability.replay as rp

    ran = []
    monkeypatch.setattr(rp, "run_faulty_episode", lambda sc, **kw: ran.append(sc))
    run_spec(eco)  # the episode runs on the learned scenario (a replay writes it: FaultyEpisode.scenario)
    run_spec(acc)
    assert ran == [got, _scenario(acc)]
    with pytest.raises(ConfigError, match=r"replay\.queue_delays") as exc:
        spec_parts(dict(eco, queue_delays="measured"))
    assert "'learned'" in str(exc.value)
    builtin = campaign_specs(load_scenario("arcadia"), runs=1, seed=0)[0]
    with pytest.raises(ConfigError, match=r"replay\.queue_delays"):
        spec_parts(dict(builtin, queue_delays="learned"))


def test_a_planning_runs_record_and_its_replay_carry_the_queue_delays_it_planned_on(base, tmp_path, monkeypatch):
    """campaign_run records the PMFs the planner ran on (after the oversaturation rule); a
    replay document that carries them plans on exactly those and runs no SUMO history; a
    malformed one names the field and its index."""
    from ecoacc.config.scenario import Pmf
    from ecoacc.history import queue_history as qh
    from ecoacc.reliability.campaign import campaign_run
    from ecoacc.reliability.replay import planner_scenario

    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(qh, "_memory", {})
    eco = next(sp for sp in campaign_specs(base, runs=10, seed=SEED, traffic="sumo", paired=True)
               if sp["index"] == 9 and sp["controller"] == "eco-acc")
    drawn, parts = spec_parts(eco)
    planned = planner_scenario(eco, drawn, parts)
    rec = campaign_run(eco)
    assert rec["status"] == "ok"
    assert [Pmf(values=tuple(r["values"]), probs=tuple(r["probs"])) for r in rec["learned_queue_delays"]] == [
        s.queue_delay_s for s in planned.signals]
    assert [r["source"] for r in rec["learned_queue_delays"]] == [s.source for s in planned.signals]
    assert "learned_queue_delays" not in campaign_run(dict(eco, controller="acc-only"))
    # a replay with recorded PMFs (here: made up, 4 s and 6 s) needs no history
    made_up = [{"values": [4.0, 6.0], "probs": [0.5, 0.5], "source": "recorded"} for _ in drawn.signals]
    monkeypatch.setattr(qh, "learned_queue_delays", lambda *a, **k: pytest.fail("the history was run"))
    doc = dict(eco, learned_queue_delays=made_up)
    got = planner_scenario(doc, *spec_parts(doc))
    assert all(s.queue_delay_s == Pmf(values=(4.0, 6.0), probs=(0.5, 0.5)) and s.source == "recorded"
               for s in got.signals)
    for bad, field in ((made_up[:-1], r"replay\.learned_queue_delays"),
                       ([*made_up[:-1], {"values": [1.0], "probs": [0.7]}], r"replay\.learned_queue_delays\[\d\]"),
                       ([*made_up[:-1], "4 s"], r"replay\.learned_queue_delays\[\d\]")):
        with pytest.raises(ConfigError, match=field):
            spec_parts(dict(eco, learned_queue_delays=bad))
    with pytest.raises(ConfigError, match=r"replay\.learned_queue_delays"):
        spec_parts(dict(eco, queue_delays="scenario", learned_queue_delays=made_up))
