"""``extends``: a scenario file written over a base (``ecoacc.config.extends``), and the generated
file reference (``docs/schema.md`` equals ``ecoacc scenario schema``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ecoacc.config.reference import schema_markdown
from ecoacc.config.scenario import load_scenario, scenario_to_mapping
from ecoacc.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]

CORRIDOR = """
[road]
length_m = 1200.0
speed_limit_mps = 13.9

[[signals]]
position_m = 300.0
cycle_s = 80.0
red_s = 35.0
yellow_s = 4.0
"""


def _write(path: Path, text: str) -> Path:
    path.write_text(text, "utf-8")
    return path


def test_a_derived_scenario_is_its_base_with_only_the_written_keys_changed(tmp_path):
    base = scenario_to_mapping(load_scenario("arcadia"))
    sc = load_scenario(_write(tmp_path / "mini.toml", 'extends = "arcadia"\n' + CORRIDOR))
    got = scenario_to_mapping(sc)
    # written: the road and the one signal (the base's eight are dropped, arrays replace)
    assert got["road"] == {"length_m": 1200.0, "speed_limit_mps": 13.9, "speed_zones": []}
    assert [s["position_m"] for s in got["signals"]] == [300.0]
    # not written: every other table is the base's, key for key
    for table in ("vehicle", "eco", "acc", "traffic", "v2i"):
        assert got[table] == base[table], table
    assert (sc.name, sc.description) == ("mini", "extends arcadia")


def test_a_table_merges_key_by_key_at_every_depth(tmp_path):
    _write(tmp_path / "mini.toml", 'extends = "arcadia"\n' + CORRIDOR)
    sub = tmp_path / "sub"
    sub.mkdir()
    child = _write(sub / "child.toml", 'extends = "../mini.toml"\nname = "child"\n'
                   "[eco]\nreliability = 0.95\n[traffic]\naccel_mps2 = 1.3\n")
    parent = scenario_to_mapping(load_scenario(tmp_path / "mini.toml"))
    got = scenario_to_mapping(load_scenario(child))
    assert got["eco"] == {**parent["eco"], "reliability": 0.95}
    assert got["traffic"] == {**parent["traffic"], "accel_mps2": 1.3}
    assert got["road"] == parent["road"] and got["signals"] == parent["signals"]
    assert got["name"] == "child"


def test_a_relative_base_is_found_from_the_extending_file_not_the_working_directory(
        tmp_path, monkeypatch):
    _write(tmp_path / "mini.toml", 'extends = "arcadia"\n' + CORRIDOR)
    child = _write(tmp_path / "child.toml", 'extends = "mini.toml"\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert load_scenario(child).road.length_m == 1200.0


@pytest.mark.parametrize(("text", "field", "says"), [
    ('extends = "arcadia"\n[road]\nlenght_m = 3.0\n', "road.lenght_m",
     "a key of [road] of the base scenario 'arcadia'"),
    ('extends = "arcadia"\n[eco]\nlambdaa = 3.0\n', "eco.lambdaa", "known keys: trade_off"),
    ('extends = "arcadia"\nroads = 1\n', "roads", "a key of the top level"),
    ('extends = 3\n', "extends", "a built-in scenario name or the path"),
    ('extends = "nothere.toml"\n', "extends", "a built-in scenario name (arcadia"),
])
def test_a_bad_key_or_base_is_one_error_naming_it(tmp_path, text, field, says):
    with pytest.raises(ConfigError) as err:
        load_scenario(_write(tmp_path / "bad.toml", text))
    assert err.value.field == field and says in err.value.allowed
    assert "bad.toml" in str(err.value) or field != "road.lenght_m"


def test_a_circle_of_bases_is_refused_and_names_the_chain(tmp_path):
    _write(tmp_path / "a.toml", 'extends = "b.toml"\n')
    _write(tmp_path / "b.toml", 'extends = "a.toml"\n')
    with pytest.raises(ConfigError) as err:
        load_scenario(tmp_path / "a.toml")
    assert err.value.field == "extends" and "circle" in err.value.allowed
    assert err.value.allowed.count("a.toml") == 2


def test_a_chain_longer_than_the_limit_is_refused(tmp_path):
    from ecoacc.config.extends import MAX_EXTENDS_DEPTH

    _write(tmp_path / "s0.toml", 'extends = "arcadia"\n' + CORRIDOR)
    for i in range(1, MAX_EXTENDS_DEPTH + 2):
        _write(tmp_path / f"s{i}.toml", f'extends = "s{i - 1}.toml"\n')
    assert load_scenario(tmp_path / f"s{MAX_EXTENDS_DEPTH - 1}.toml").road.length_m == 1200.0
    with pytest.raises(ConfigError) as err:
        load_scenario(tmp_path / f"s{MAX_EXTENDS_DEPTH + 1}.toml")
    assert f"at most {MAX_EXTENDS_DEPTH}" in err.value.allowed


def test_a_merged_value_is_validated_like_a_written_one(tmp_path):
    # the merge itself is not a way around validation: a red longer than the base's cycle
    text = 'extends = "arcadia"\n[[signals]]\nposition_m = 100.0\ncycle_s = 60.0\nred_s = 58.0\nyellow_s = 4.0\n'
    with pytest.raises(ConfigError) as err:
        load_scenario(_write(tmp_path / "bad.toml", text))
    assert err.value.field == "signals[0].red_s"


def test_the_file_reference_is_the_generated_one_and_names_every_key():
    import dataclasses
    import typing

    from ecoacc.config.scenario import Scenario

    text = schema_markdown()
    assert (ROOT / "docs" / "schema.md").read_text("utf-8") == text, (
        "docs/schema.md is stale: ecoacc scenario schema > docs/schema.md")
    # every key of every table is a row (walk the classes independently of the generator)
    missing = []

    def walk(cls):
        for f in dataclasses.fields(cls):
            key = f.metadata.get("key", f.name)
            if f"| `{key}` |" not in text:
                missing.append(f"{cls.__name__}.{key}")
            tp = typing.get_type_hints(cls)[f.name]
            for arg in (tp, *typing.get_args(tp)):
                if dataclasses.is_dataclass(arg):
                    walk(arg)

    walk(Scenario)
    assert not missing
    assert "| `length_m` | number | required | > 0; <= 100000 | length of the route [m] |" in text
