"""The examples of the README and docs/ run as written (a documentation example cannot rot)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from ecoacc.config.scenario import scenario_from_mapping
from ecoacc.envs.factory import make_env
from ecoacc.planning.dp import EcoPlanner
from ecoacc.sim.loop import LoopOptions, run_episode

ROOT = Path(__file__).resolve().parents[1]


def _blocks(path: Path, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", path.read_text("utf-8"), flags=re.S)


def test_the_own_corridor_example_is_one_and_valid():
    readme = _blocks(ROOT / "README.md", "toml")
    docs = _blocks(ROOT / "docs" / "scenarios.md", "toml")
    assert len(readme) == 1 and readme == docs[:1]  # the same file in both places
    sc = scenario_from_mapping(tomllib.loads(readme[0]))
    assert (sc.name, len(sc.signals), sc.road.length_m) == ("my-corridor", 3, 1200.0)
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
