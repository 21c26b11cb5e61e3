"""Scenario validation: a declarative table of bad scenario files, plus facts of arcadia.

Each case starts from the built-in arcadia TOML, changes one thing, writes the result as a TOML
file and loads it with :func:`load_scenario`; the ``ConfigError`` must name the dotted field and
the offending value (and, where it matters, what is allowed).
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
import tomli_w

from ecoacc.config.scenario import (
    Scenario,
    load_scenario,
    scenario_from_mapping,
    scenario_to_toml,
)
from ecoacc.errors import ConfigError, EcoAccError

ARCADIA_STOP_LINES_M = (42.0, 351.0, 610.0, 1190.0, 1509.0, 1764.0, 2050.0, 2456.0)
PAPER_FIG5_MEAN_S = 1.96  # [s] signal 7 queue delay mean (paper Fig. 5)
PAPER_FIG5_STD_S = 1.033  # [s] signal 7 queue delay std (paper Fig. 5)
MOMENT_TOL_S = 0.005  # [s]


def arcadia_text() -> str:
    return resources.files("ecoacc.data.scenarios").joinpath("arcadia.toml").read_text("utf-8")


def arcadia_data() -> dict[str, Any]:
    return tomllib.loads(arcadia_text())


# -- mutations on the parsed document, addressed by dotted path ------------------------------

_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def _split(path: str) -> list[str | int]:
    keys: list[str | int] = []
    for part in path.split("."):
        for name, index in _TOKEN.findall(part):
            keys.append(name if name else int(index))
    return keys


def _parent(doc: Any, path: str) -> tuple[Any, str | int]:
    *head, last = _split(path)
    node = doc
    for k in head:
        node = node.setdefault(k, {}) if isinstance(k, str) else node[k]
    return node, last


def set_(path: str, value: Any) -> Callable[[dict], None]:
    def mutate(doc: dict) -> None:
        node, last = _parent(doc, path)
        node[last] = value

    return mutate


def del_(path: str) -> Callable[[dict], None]:
    def mutate(doc: dict) -> None:
        node, last = _parent(doc, path)
        del node[last]

    return mutate


def swap_signals(i: int, j: int) -> Callable[[dict], None]:
    def mutate(doc: dict) -> None:
        s = doc["signals"]
        s[i], s[j] = s[j], s[i]

    return mutate


@dataclass(frozen=True)
class BadScenario:
    """A bad scenario file: arcadia with one change, and what the error must say."""

    title: str
    mutate: Callable[[dict], None] | None  # applied to the parsed arcadia document
    field: str  # ConfigError.field, exactly
    match: str  # regex the message must match (field and value)
    text: Callable[[str], str] | None = None  # or: a change of the raw TOML text

    def write(self, tmp_path: Path) -> Path:
        if self.text is not None:
            body = self.text(arcadia_text())
        else:
            doc = arcadia_data()
            assert self.mutate is not None
            self.mutate(doc)
            body = tomli_w.dumps(doc)
        path = tmp_path / "bad.toml"
        path.write_text(body, encoding="utf-8")
        return path


def esc(s: str) -> str:
    return re.escape(s)


CASES = [
    BadScenario(
        "unknown key at top level",
        set_("colour", "red"),
        "colour",
        esc("colour: got 'red'; allowed: no such key; known keys: name, road"),
    ),
    BadScenario(
        "unknown key in a section",
        set_("eco.lamda", 70.0),
        "eco.lamda",
        esc("eco.lamda: got 70.0; allowed: no such key") + ".*lambda",
    ),
    BadScenario(
        "unknown key in a signal",
        set_("signals[3].cylce_s", 100.0),
        "signals[3].cylce_s",
        esc("signals[3].cylce_s: got 100.0; allowed: no such key") + ".*cycle_s",
    ),
    BadScenario(
        "unknown key in a PMF",
        set_("signals[1].queue_delay_s.prob", [1.0]),
        "signals[1].queue_delay_s.prob",
        esc("signals[1].queue_delay_s.prob: got [1.0]"),
    ),
    BadScenario(
        "string for a number",
        set_("vehicle.mass_kg", "1950"),
        "vehicle.mass_kg",
        esc("vehicle.mass_kg: got '1950'; allowed: a number"),
    ),
    BadScenario(
        "bool for a number",
        set_("road.length_m", True),
        "road.length_m",
        esc("road.length_m: got True; allowed: a number"),
    ),
    BadScenario(
        "string for a number in a signal",
        set_("signals[2].cycle_s", "100"),
        "signals[2].cycle_s",
        esc("signals[2].cycle_s: got '100'; allowed: a number"),
    ),
    BadScenario(
        "number for a bool",
        set_("signals[0].adaptive", 1),
        "signals[0].adaptive",
        esc("signals[0].adaptive: got 1; allowed: true or false"),
    ),
    BadScenario(
        "table for an array",
        set_("signals", {"position_m": 42.0}),
        "signals",
        esc("signals: got {'position_m': 42.0}; allowed: array of table"),
    ),
    BadScenario(
        "negative mass",
        set_("vehicle.mass_kg", -1950.37),
        "vehicle.mass_kg",
        esc("vehicle.mass_kg: got -1950.37; allowed: a number > 0"),
    ),
    BadScenario(
        "non-finite offset",
        set_("signals[4].offset_s", float("inf")),
        "signals[4].offset_s",
        esc("signals[4].offset_s: got inf; allowed: a finite number"),
    ),
    BadScenario(
        "stop line beyond the road end",
        set_("signals[7].position_m", 2700.0),
        "signals[7].position_m",
        esc("signals[7].position_m: got 2700.0; allowed: a position < road.length_m (2600.0)"),
    ),
    BadScenario(
        "stop line at the road end",
        set_("signals[7].position_m", 2600.0),
        "signals[7].position_m",
        esc("signals[7].position_m: got 2600.0"),
    ),
    BadScenario(
        "signals out of order",
        swap_signals(2, 3),
        "signals[3].position_m",
        esc(
            "signals[3].position_m: got 610.0; allowed: a position > signals[2].position_m (1190.0)"
        ),
    ),
    BadScenario(
        "two signals at one stop line",
        set_("signals[5].position_m", 1509.0),
        "signals[5].position_m",
        esc("signals[5].position_m: got 1509.0"),
    ),
    BadScenario(
        "red + yellow = cycle",
        set_("signals[2].red_s", 96.0),
        "signals[2].red_s",
        esc("signals[2].red_s: got 96.0; allowed: red_s + yellow_s < cycle_s (100.0)"),
    ),
    BadScenario(
        "red + yellow > cycle",
        set_("signals[0].yellow_s", 60.0),
        "signals[0].red_s",
        esc("signals[0].red_s: got 38.0") + ".*" + esc("red_s + yellow_s = 98.0"),
    ),
    BadScenario(
        "probs not summing to 1",
        set_("signals[1].queue_delay_s.probs", [0.2, 0.35, 0.3, 0.1, 0.1]),
        "signals[1].queue_delay_s.probs",
        esc(
            "signals[1].queue_delay_s.probs: got [0.2, 0.35, 0.3, 0.1, 0.1]"
            "; allowed: probabilities summing to 1 (sum is 1.05)"
        ),
    ),
    BadScenario(
        "PMF length mismatch",
        set_("signals[6].queue_delay_s.probs", [0.5, 0.5]),
        "signals[6].queue_delay_s.probs",
        esc(
            "signals[6].queue_delay_s.probs: got [0.5, 0.5]"
            "; allowed: an array of the same length as values (5)"
        ),
    ),
    BadScenario(
        "empty PMF",
        set_("signals[6].queue_delay_s", {"values": [], "probs": []}),
        "signals[6].queue_delay_s.values",
        esc("signals[6].queue_delay_s.values: got []"),
    ),
    BadScenario(
        "negative probability",
        set_("signals[0].queue_delay_s.probs", [1.05, -0.05, 0.0, 0.0]),
        "signals[0].queue_delay_s.probs[1]",
        esc("signals[0].queue_delay_s.probs[1]: got -0.05; allowed: a number >= 0"),
    ),
    BadScenario(
        "negative queue delay",
        set_("signals[2].queue_delay_s.values", [0.0, -1.0, 2.0, 3.0, 4.0]),
        "signals[2].queue_delay_s.values[1]",
        esc("signals[2].queue_delay_s.values[1]: got -1.0; allowed: a number >= 0"),
    ),
    BadScenario(
        "queue delay >= green",
        set_("signals[0].queue_delay_s.values", [0.0, 1.0, 2.0, 48.0]),
        "signals[0].queue_delay_s.values",
        esc(
            "signals[0].queue_delay_s.values: got [0.0, 1.0, 2.0, 48.0]"
            "; allowed: delays (plus red extension) shorter than the green duration 48 s"
        ),
    ),
    BadScenario(
        "adaptive red extension + queue delay >= green",
        lambda d: d["signals"][3].update(
            adaptive=True, red_extension_s={"values": [0.0, 58.0], "probs": [0.5, 0.5]}
        ),
        "signals[3].queue_delay_s.values",
        esc("signals[3].queue_delay_s.values: got [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]"),
    ),
    BadScenario(
        "reliability > 1",
        set_("eco.reliability", 1.5),
        "eco.reliability",
        esc("eco.reliability: got 1.5; allowed: a number >= 0.0 and <= 1.0"),
    ),
    BadScenario(
        "lambda < 0",
        set_("eco.lambda", -3.0),
        "eco.lambda",
        esc("eco.lambda: got -3.0; allowed: a number >= 0.0"),
    ),
    BadScenario(
        "max travel time below length / limit",
        set_("eco.max_travel_time_s", 150.0),
        "eco.max_travel_time_s",
        esc(
            "eco.max_travel_time_s: got 150.0; allowed: a time > length / max speed limit = 173.3 s"
        ),
    ),
    BadScenario(
        "final speed above the limit",
        set_("eco.final_speed_mps", 16.0),
        "eco.final_speed_mps",
        esc("eco.final_speed_mps: got 16.0; allowed: a speed <= the limit at the road end (15.0)"),
    ),
    BadScenario(
        "min speed not below the limit",
        set_("eco.min_speed_mps", 15.0),
        "eco.min_speed_mps",
        esc("eco.min_speed_mps: got 15.0; allowed: a speed below every speed limit"),
    ),
    BadScenario(
        "a wait shorter than one time step of the planner",
        set_("eco.max_wait_s", 0.1),
        "eco.max_wait_s",
        esc("eco.max_wait_s: got 0.1; allowed: 0 (no wait) or at least eco.dt_s (0.25 s), the planner's time step"),
    ),
    BadScenario(
        "a wait longer than the planner allows",
        set_("eco.max_wait_s", 900.0),
        "eco.max_wait_s",
        esc("eco.max_wait_s: got 900.0; allowed: a number >= 0.0 and <= 600.0"),
    ),
    BadScenario(
        "planner decel the brakes can't deliver",
        set_("vehicle.accel_min_mps2", -8.0),
        "vehicle.accel_min_mps2",
        esc(
            "vehicle.accel_min_mps2: got -8.0"
            "; allowed: a deceleration the brakes can deliver (>= -6.87"
        ),
    ),
    BadScenario(
        "fallback brake decel the brakes can't deliver",
        set_("acc.brake_decel_mps2", 8.0),
        "acc.brake_decel_mps2",
        esc(
            "acc.brake_decel_mps2: got 8.0; allowed: a deceleration the brakes can deliver (<= 6.87"
        ),
    ),
    BadScenario(
        "speed zone beyond the road end",
        set_("road.speed_zones", [{"start_m": 2000.0, "end_m": 2700.0, "limit_mps": 11.0}]),
        "road.speed_zones[0].end_m",
        esc("road.speed_zones[0].end_m: got 2700.0; allowed: a position <= length_m (2600.0)"),
    ),
    BadScenario(
        "speed zone ending before it starts",
        set_("road.speed_zones", [{"start_m": 900.0, "end_m": 800.0, "limit_mps": 11.0}]),
        "road.speed_zones[0].end_m",
        esc("road.speed_zones[0].end_m: got 800.0; allowed: a position > start_m (900.0)"),
    ),
    BadScenario(
        "horizon steps not an integer",
        set_("acc.horizon_steps", 40.5),
        "acc.horizon_steps",
        esc("acc.horizon_steps: got 40.5; allowed: an integer"),
    ),
    BadScenario(
        "missing required key",
        del_("vehicle.mass_kg"),
        "vehicle.mass_kg",
        esc("vehicle.mass_kg: got None; allowed: a required number"),
    ),
    BadScenario(
        "missing required section",
        del_("road"),
        "road",
        esc("road: got None; allowed: a required table"),
    ),
    BadScenario(
        "missing required key in a signal",
        del_("signals[5].cycle_s"),
        "signals[5].cycle_s",
        esc("signals[5].cycle_s: got None; allowed: a required number"),
    ),
    BadScenario(
        "invalid TOML",
        None,
        "scenario",
        r"^scenario: got '.*bad\.toml'; allowed: valid TOML \(",
        text=lambda t: t.replace("length_m = 2600.0", "length_m = 2600.0.0", 1),
    ),
    BadScenario(
        "invalid TOML: duplicate key",
        None,
        "scenario",
        r"^scenario: got '.*bad\.toml'; allowed: valid TOML",
        text=lambda t: t.replace("[road]\n", "[road]\nspeed_limit_mps = 12.0\n", 1),
    ),
]


@pytest.mark.parametrize("case", CASES, ids=[c.title for c in CASES])
def test_bad_scenario_is_a_config_error(case: BadScenario, tmp_path: Path) -> None:
    path = case.write(tmp_path)
    with pytest.raises(ConfigError, match=case.match) as info:
        load_scenario(path)
    err = info.value
    assert err.field == case.field
    assert isinstance(err, ValueError) and isinstance(err, EcoAccError)
    assert "\n" not in str(err), "the CLI prints the message as one line"


def test_case_table_is_large_and_distinct() -> None:
    assert len(CASES) >= 20
    assert len({c.title for c in CASES}) == len(CASES)


@pytest.mark.parametrize("name", ["no_such_scenario", "missing/dir/arcadia.toml"])
def test_missing_file(name: str, tmp_path: Path) -> None:
    path = str(tmp_path / name)
    with pytest.raises(
        ConfigError, match=r"^scenario: got .*; allowed: a built-in scenario name \(arcadia, arcadia_sumo\)"
    ) as info:
        load_scenario(path)
    assert info.value.field == "scenario" and info.value.value == path


def test_directory_is_not_a_scenario(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="^scenario: "):
        load_scenario(tmp_path)


def test_binary_file_is_a_config_error(tmp_path: Path) -> None:
    path = tmp_path / "bin.toml"
    path.write_bytes(b"\xff\xfe\x00name")
    with pytest.raises(ConfigError, match="^scenario: .*UTF-8"):
        load_scenario(path)


def test_unmodified_arcadia_file_loads(tmp_path: Path) -> None:
    """The harness itself: writing arcadia back unchanged is accepted."""
    path = tmp_path / "ok.toml"
    path.write_text(tomli_w.dumps(arcadia_data()), encoding="utf-8")
    assert load_scenario(path) == load_scenario("arcadia")


# -- round trip and facts of arcadia ----------------------------------------------------------


def test_arcadia_round_trips_through_toml(tmp_path: Path) -> None:
    arcadia = load_scenario("arcadia")
    text = scenario_to_toml(arcadia)
    assert scenario_from_mapping(tomllib.loads(text)) == arcadia
    path = tmp_path / "resolved.toml"
    path.write_text(text, encoding="utf-8")
    again = load_scenario(path)
    assert again == arcadia
    assert scenario_to_toml(again) == text


def test_round_trip_keeps_optional_fields(tmp_path: Path) -> None:
    doc = arcadia_data()
    doc["eco"]["final_speed_mps"] = 10.0
    doc["road"]["speed_zones"] = [{"start_m": 1000.0, "end_m": 1200.0, "limit_mps": 11.0}]
    doc["road"]["grade"] = {"positions_m": [0.0, 2600.0], "grade_percent": [0.0, 2.0]}
    doc["signals"][3].update(
        adaptive=True, red_extension_s={"values": [0.0, 5.0], "probs": [0.7, 0.3]}
    )
    sc = scenario_from_mapping(doc)
    path = tmp_path / "resolved.toml"
    path.write_text(scenario_to_toml(sc), encoding="utf-8")
    assert load_scenario(path) == sc


def test_arcadia_facts() -> None:
    sc: Scenario = load_scenario("arcadia")
    assert sc.name == "arcadia"
    assert sc.road.length_m == 2600.0
    assert tuple(s.position_m for s in sc.signals) == ARCADIA_STOP_LINES_M
    assert sc.road.speed_limit_mps == 15.0
    assert sc.road.speed_limit_at(0.0) == sc.road.speed_limit_at(2600.0) == 15.0
    assert sc.eco.max_travel_time_s == 400.0
    assert sc.final_speed_mps == 15.0


def test_arcadia_signal7_queue_delay_matches_paper_fig5() -> None:
    pmf = load_scenario("arcadia").signals[6].queue_delay_s
    assert pmf.mean == pytest.approx(PAPER_FIG5_MEAN_S, abs=MOMENT_TOL_S)
    assert pmf.std == pytest.approx(PAPER_FIG5_STD_S, abs=MOMENT_TOL_S)


def test_arcadia_signals_are_consistent() -> None:
    for sig in load_scenario("arcadia").signals:
        assert sig.green_s > 0
        assert sig.red_s + sig.yellow_s + sig.green_s == pytest.approx(sig.cycle_s)
        assert sig.queue_delay_s.max < sig.green_s
        assert sum(sig.queue_delay_s.probs) == pytest.approx(1.0, abs=1e-9)
