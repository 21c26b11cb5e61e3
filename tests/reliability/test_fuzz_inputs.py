"""Bad input: fuzzed scenario documents and CLI options give ConfigError (exit 2, one line) or run.

A moderate example count for CI; ``benchmarks/fuzz_inputs.py`` runs >= 10,000 inputs.
"""

from __future__ import annotations

import random
import tomllib
from importlib import resources

from fuzz_cases import check_cli, check_document, check_record, check_replay, check_text, dump
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ecoacc.reliability.fuzz import cli_argv, mutate_document, mutate_text

ARCADIA_TEXT = resources.files("ecoacc.data.scenarios").joinpath("arcadia.toml").read_text("utf-8")
ARCADIA = tomllib.loads(ARCADIA_TEXT)
FAST = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)


@FAST
@given(st.randoms(use_true_random=False))
def test_mutated_scenario_documents(rng: random.Random):
    doc = mutate_document(ARCADIA, rng)
    assert check_document(doc) is None, check_document(doc)
    text = dump(doc)
    if text is not None:
        assert check_text(text) is None


@settings(max_examples=150, deadline=None, derandomize=True)
@given(st.randoms(use_true_random=False))
def test_mutated_scenario_text(rng: random.Random):
    problem = check_text(mutate_text(ARCADIA_TEXT, rng))
    assert problem is None, problem


@settings(
    max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.randoms(use_true_random=False))
def test_fuzzed_cli_options(tmp_path_factory, rng: random.Random):
    d = tmp_path_factory.mktemp("cli")
    scen = d / "s.toml"
    scen.write_text(mutate_text(ARCADIA_TEXT, rng) if rng.random() < 0.5 else ARCADIA_TEXT, "utf-8")
    problem = check_cli(cli_argv(rng, str(scen), str(d / "out")))
    assert problem is None, problem


def _base_spec() -> dict:
    from ecoacc.config.scenario import load_scenario
    from ecoacc.reliability.campaign import campaign_specs

    return campaign_specs(load_scenario("arcadia"), runs=1, seed=5)[0]


BASE_SPEC = _base_spec()


@settings(max_examples=150, deadline=None, derandomize=True)
@given(st.randoms(use_true_random=False))
def test_mutated_replay_documents(rng: random.Random):
    spec = mutate_document(BASE_SPEC, rng)
    assert check_replay(spec) is None, check_replay(spec)


@settings(max_examples=100, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.randoms(use_true_random=False))
def test_damaged_campaign_records(tmp_path_factory, rng: random.Random):
    import json

    good = json.dumps({"key": "run000000", "status": "ok", "evaluation": {"red_light_violations": 0}})
    path = tmp_path_factory.mktemp("runs") / "run000000.json"
    path.write_text(mutate_text(good, rng), "utf-8")
    assert check_record(path) is None
