"""The examples of the README and docs/ run as written (a documentation example cannot rot)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.envs.factory import make_env
from ecoacc.planning.dp import EcoPlanner
from ecoacc.sim.loop import LoopOptions, run_episode

ROOT = Path(__file__).resolve().parents[1]


def _blocks(path: Path, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", path.read_text("utf-8"), flags=re.S)


def test_the_own_corridor_example_is_one_and_valid():
    readme = _blocks(ROOT / "README.md", "toml")
    docs = _blocks(ROOT / "docs" / "scenarios.md", "toml")
    example = ROOT / "examples" / "my_corridor.toml"
    # the same file in the three places, and it copies no key of its base by hand
    assert len(readme) == 1 and readme == docs[:1] == [example.read_text("utf-8")]
    raw = tomllib.loads(readme[0])
    assert raw["extends"] == "arcadia" and "vehicle" not in raw and "eco" not in raw
    sc = load_scenario(example)
    assert (sc.name, len(sc.signals), sc.road.length_m) == ("my-corridor", 3, 1200.0)
    assert sc.vehicle == load_scenario("arcadia").vehicle
    plan = EcoPlanner(sc).solve()
    assert plan.feasible and plan.travel_time_s < sc.eco.max_travel_time_s
    env = make_env(sc, "none")
    try:
        res = run_episode(sc, env, seed=0, options=LoopOptions(controller="eco-acc"), traffic="none")
    finally:
        env.close()
    s = res.summary
    assert s.completed and s.red_light_violations == 0 and s.collisions == 0


def test_the_python_api_example_runs(capsys: pytest.CaptureFixture[str]):
    (code,) = _blocks(ROOT / "README.md", "python")
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - our own documentation
    eco, acc = namespace["eco"].summary, namespace["acc"].summary
    out = capsys.readouterr().out.splitlines()
    assert [line.split(":")[0] for line in out] == ["eco-acc", "acc-only"]
    # the paper's claim on one seed: less energy, no safety counter above zero
    assert eco.wheel_energy_kwh_at_equal_final_speed < acc.wheel_energy_kwh_at_equal_final_speed
    assert eco.red_light_violations == acc.red_light_violations == 0
    assert len(namespace["speeds"]) == eco.steps


def test_the_spat_log_example_of_docs_v2i_runs(tmp_path, monkeypatch: pytest.MonkeyPatch):
    from ecoacc.envs.builtin import BuiltinCorridorEnv
    from ecoacc.v2i.spat_log import spat_log_text

    (block,) = _blocks(ROOT / "docs" / "v2i.md", "python")
    sc = load_scenario("arcadia")
    env = BuiltinCorridorEnv(sc, traffic="none")
    try:
        obs = env.reset(0)
        records = [(obs.t_s, obs.spat)]
        while obs.t_s < 45.0:
            obs, _ = env.step(0.0)
            records.append((obs.t_s, obs.spat))
    finally:
        env.close()
    (tmp_path / "trip").mkdir()
    (tmp_path / "trip" / "spat.jsonl").write_text(spat_log_text(records), "utf-8")
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(block, "docs/v2i.md", "exec"), scope)  # noqa: S102 - the documented example
    assert len(scope["records"]) == len(records)
    msgs = scope["msgs"]
    assert msgs and all(m.position_m > 310.0 for m in msgs)
    assert msgs[0].timestamp_s == pytest.approx(42.0, abs=1e-3)
