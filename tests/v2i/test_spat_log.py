"""``spat.jsonl``: every run writes what its radio received, and reading it back gives the
broadcast timing, checked against the signal programs worked out by hand (not the project's
signal model)."""

from __future__ import annotations

import json
import math

import pytest

from ecoacc.config.scenario import RoadConfig, SignalConfig, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.errors import ConfigError
from ecoacc.experiments.runs import write_run
from ecoacc.models.observation import SpatMessage
from ecoacc.models.signals import Phase
from ecoacc.sim.loop import LoopOptions, run_episode
from ecoacc.v2i.spat_log import DEFAULT_EPOCH_UTC_S, SpatReplay, read_spat_log, spat_log_text

TENTH = 0.1  # [s] TimeMark resolution
SIGNALS = (
    SignalConfig(position_m=300.0, cycle_s=60.0, red_s=30.0, yellow_s=3.0, offset_s=-10.0),
    SignalConfig(position_m=500.0, cycle_s=60.0, red_s=30.0, yellow_s=3.0, offset_s=-20.0),
    SignalConfig(position_m=700.0, cycle_s=80.0, red_s=40.0, yellow_s=4.0, offset_s=10.0),
)


def program_by_hand(sig: SignalConfig, t_s: float) -> tuple[Phase, float]:
    """Phase at ``t_s`` and the time of its end: each cycle starts at the offset with green
    (``cycle - yellow - red``), then yellow, then red."""
    n = math.floor((t_s - sig.offset_s) / sig.cycle_s)
    start = sig.offset_s + n * sig.cycle_s
    g = sig.cycle_s - sig.yellow_s - sig.red_s
    u = t_s - start
    if u < g:
        return Phase.GREEN, start + g
    if u < g + sig.yellow_s:
        return Phase.YELLOW, start + g + sig.yellow_s
    return Phase.RED, start + sig.cycle_s


@pytest.fixture(scope="module")
def run():
    sc = load_scenario("arcadia").replace(road=RoadConfig(length_m=900.0, speed_limit_mps=15.0), signals=SIGNALS)
    env = BuiltinCorridorEnv(sc, traffic="none")
    return sc, run_episode(sc, env, seed=0, options=LoopOptions(controller="acc-only", max_time_s=120.0))


def test_the_run_writes_every_step_it_heard_a_signal(run, tmp_path):
    sc, res = run
    write_run(res, sc, tmp_path, figures=False)
    lines = (tmp_path / "spat.jsonl").read_text("utf-8").splitlines()
    heard = [(t, m) for t, m in res.spat if m]
    assert len(lines) == len(heard) > 100
    first = json.loads(lines[0])
    assert first["t_s"] == 0.0 and [x["id"]["id"] for x in first["spat"]["intersections"]] == [1, 2, 3]
    s_last = res.trace.array("s_m")[-1]
    assert s_last > 700.0 and len(res.spat) > len(heard)  # past the last line nothing is heard


def test_the_log_read_back_is_the_programs_timing_to_a_tenth(run, tmp_path):
    sc, res = run
    write_run(res, sc, tmp_path, figures=False)
    records = read_spat_log(tmp_path / "spat.jsonl", [s.position_m for s in sc.signals])
    checked = 0
    for t, msgs in records:
        for m in msgs:
            phase, end = program_by_hand(SIGNALS[m.signal_index], t)
            assert m.phase == phase, (t, m)
            assert m.timestamp_s == pytest.approx(t, abs=1e-3)
            for x in (m.time_to_change_s, m.min_time_to_change_s, m.max_time_to_change_s, m.likely_time_to_change_s):
                assert x == pytest.approx(end - t, abs=0.5 * TENTH + 1e-6), (t, m)
            assert m.likely_confidence == 1.0  # a fixed-time program is exact
            checked += 1
    assert checked > 300


def test_a_bad_line_is_named_by_file_line_and_field(tmp_path):
    p = tmp_path / "spat.jsonl"
    good = spat_log_text([(1.0, (SpatMessage(signal_index=0, position_m=300.0, phase=Phase.RED,
                                             time_to_change_s=4.0, timestamp_s=1.0),))])
    p.write_text(good + "{not json\n", "utf-8")
    with pytest.raises(ConfigError, match=r"^spat.jsonl:2: got '\{not json'; allowed: one JSON object per line"):
        read_spat_log(p, [300.0])
    bad = json.loads(good)
    bad["spat"]["intersections"][0]["states"][0]["state-time-speed"][0]["timing"]["minEndTime"] = -1
    p.write_text(good + json.dumps(bad) + "\n", "utf-8")
    with pytest.raises(ConfigError, match=r"^spat.jsonl:2: spat.intersections\[0\].states\[0\]"
                                          r".state-time-speed\[0\].timing.minEndTime: got -1"):
        read_spat_log(p, [300.0])
    p.write_text('{"t_s": "soon", "spat": {}}\n', "utf-8")
    with pytest.raises(ConfigError, match=r"^spat.jsonl:1: t_s: got 'soon'"):
        read_spat_log(p, [300.0])
    with pytest.raises(ConfigError, match=r"^spat log: got .*missing.jsonl'; allowed: a readable"):
        read_spat_log(tmp_path / "missing.jsonl", [300.0])


def test_replay_gives_the_latest_message_received_for_the_lines_ahead():
    def m(i, t):
        return SpatMessage(signal_index=i, position_m=100.0 * (i + 1), phase=Phase.GREEN,
                           time_to_change_s=10.0, timestamp_s=t)

    rep = SpatReplay([(0.4, (m(0, 0.4), m(1, 0.4))), (0.2, (m(0, 0.2), m(1, 0.2)))])
    assert rep.at(0.1, 0.0) == ()
    assert [x.timestamp_s for x in rep.at(0.2, 0.0)] == [0.2, 0.2]
    assert [x.timestamp_s for x in rep.at(0.39, 0.0)] == [0.2, 0.2]
    assert [(x.signal_index, x.timestamp_s) for x in rep.at(5.0, 150.0)] == [(1, 0.4)]


def test_the_default_epoch_is_a_monday_morning_in_arcadia():
    import datetime as dt

    t = dt.datetime.fromtimestamp(DEFAULT_EPOCH_UTC_S, tz=dt.timezone(dt.timedelta(hours=-7)))  # PDT
    assert (t.year, t.month, t.day, t.hour, t.weekday()) == (2019, 6, 3, 9, 0)
