"""The radio range (``[v2i] range_m``, ``--v2i-range``): SPaT only from the stop lines within it,
in both environments' receivers, the GLOSA device and the CLI; the scenario records it."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from ecoacc.config.scenario import V2iConfig, load_scenario, scenario_from_mapping, scenario_to_toml
from ecoacc.envs.builtin import BuiltinCorridorEnv, EnvOptions
from ecoacc.errors import ConfigError

ARCADIA = load_scenario("arcadia")


def test_the_range_is_a_scenario_field_with_bounds_and_survives_toml():
    sc = ARCADIA.replace(v2i=V2iConfig(range_m=250.0))
    back = scenario_from_mapping(tomllib.loads(scenario_to_toml(sc)))
    assert back.v2i.range_m == 250.0 and back == sc
    assert ARCADIA.v2i.range_m is None  # the default: every signal ahead is heard
    doc = tomllib.loads(scenario_to_toml(ARCADIA))
    for bad in (-1.0, 0.0, 20000.0):
        with pytest.raises(ConfigError, match=rf"^v2i.range_m: got {bad!r}; allowed: "):
            scenario_from_mapping({**doc, "v2i": {"range_m": bad}})


@pytest.mark.parametrize(("scenario_range", "option_range", "heard"), [(None, None, None), (200.0, None, 200.0),
                                                                       (200.0, 500.0, 500.0)])
def test_the_built_in_receiver_hears_the_stop_lines_within_range(scenario_range, option_range, heard):
    sc = ARCADIA.replace(v2i=V2iConfig(range_m=scenario_range))
    env = BuiltinCorridorEnv(sc, traffic="none", options=EnvOptions(spat_range_m=option_range))
    stops = np.array([s.position_m for s in sc.signals])
    try:
        obs = env.reset(0)
        for _ in range(300):
            ahead = stops[stops > obs.s_m]
            expect = ahead if heard is None else ahead[ahead - obs.s_m <= heard]
            assert [m.position_m for m in obs.spat] == list(expect), obs.s_m
            obs, _ = env.step(800.0)
    finally:
        env.close()
    assert obs.s_m > 400.0  # the car passed stop lines on the way


def test_glosa_takes_the_scenario_range_unless_it_has_its_own():
    pytest.importorskip("libsumo")
    from ecoacc.baselines.glosa import GLOSA_DEFAULT_RANGE_M, GlosaCorridor, GlosaOptions

    sc = load_scenario("arcadia")
    near = sc.replace(v2i=V2iConfig(range_m=150.0))
    for scenario, glosa, expect in ((sc, None, GLOSA_DEFAULT_RANGE_M), (near, None, 150.0),
                                    (near, GlosaOptions(range_m=400.0), 400.0)):
        corridor = GlosaCorridor(scenario, glosa=glosa)
        try:
            assert corridor.glosa_range_m == expect
            assert corridor._ego_command_args()[3] == f"{expect}"  # what SUMO is told
        finally:
            corridor.close()
    assert GLOSA_DEFAULT_RANGE_M == 300.0


def test_run_with_a_range_writes_only_what_was_in_range(tmp_path):
    """arcadia's first 1.2 km (its first three signals), acc-only, SPaT within 300 m."""
    from ecoacc.config.scenario import RoadConfig

    short = ARCADIA.replace(road=RoadConfig(length_m=1200.0, speed_limit_mps=15.0),
                            signals=tuple(s for s in ARCADIA.signals if s.position_m < 1150.0))
    assert len(short.signals) >= 2
    (tmp_path / "short.toml").write_text(scenario_to_toml(short), "utf-8")
    out = tmp_path / "trip"
    r = subprocess.run([sys.executable, "-m", "ecoacc", "run", str(tmp_path / "short.toml"), "--traffic", "none",
                        "--controller", "acc-only", "--v2i-range", "300", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert tomllib.loads((out / "scenario.toml").read_text("utf-8"))["v2i"]["range_m"] == 300.0
    s = json.loads((out / "summary.json").read_text("utf-8"))
    assert s["completed"] and s["red_light_violations"] == 0
    import csv

    rows = list(csv.DictReader((out / "trace.csv").open()))
    s_at = {round(float(x["t_s"]), 3): float(x["s_m"]) for x in rows}
    stops = [sig.position_m for sig in short.signals]
    n = 0
    for line in (out / "spat.jsonl").read_text("utf-8").splitlines():
        doc = json.loads(line)
        s_m = s_at.get(round(doc["t_s"], 3))
        if s_m is None:
            continue
        for ist in doc["spat"]["intersections"]:
            assert 0.0 < stops[ist["id"]["id"] - 1] - s_m <= 300.0 + 1e-6
            n += 1
    assert n > 200


def test_a_bad_range_on_the_command_line_is_one_line():
    r = subprocess.run([sys.executable, "-m", "ecoacc", "run", "--v2i-range", "-5"], capture_output=True, text=True)
    assert r.returncode == 2 and "--v2i-range" in r.stderr and "Traceback" not in r.stderr
