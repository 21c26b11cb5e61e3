"""Replay documents: the validated schema of a campaign run spec, and re-running one exactly.

A spec (:func:`~ecoacc.reliability.campaign.campaign_specs`) is a plain JSON object of format
:data:`REPLAY_FORMAT`; :func:`spec_parts` checks every field (type and bounds, naming the field)
and turns it into the scenario and the arguments of
:func:`~ecoacc.reliability.episode.run_faulty_episode`. With ``queue_delays = "learned"``
(SUMO) a planning controller's scenario gets the queue delays of the corridor's own history
(:func:`~ecoacc.history.queue_history.with_learned_queue_delays`: learned once, cached, the
same for every replay), or, when the document records them (``learned_queue_delays``: a
campaign's replay file of a failed run does), exactly those: a replay then needs no history run
and does not depend on the SUMO version that learned them.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path

from ecoacc.choices import CAMPAIGN_TRAFFIC_MODES
from ecoacc.config.scenario import Pmf, Scenario, scenario_from_mapping
from ecoacc.envs.factory import env_options_type
from ecoacc.errors import ConfigError
from ecoacc.reliability.draws import DRAWS, QUEUE_DELAY_SOURCES, traffic_error
from ecoacc.reliability.episode import FaultyEpisode, run_faulty_episode
from ecoacc.reliability.faults import FaultSpec
from ecoacc.sim.loop import EpisodeResult, LoopOptions

REPLAY_FORMAT = "ecoacc-replay/1"
PLANNING_CONTROLLERS = ("eco-acc", "eco-offline")  # the controllers that read the queue delays (acc-only does not)


def env_options_from_spec(traffic: str, eo: dict):
    """The environment's options (``EnvOptions`` or ``SumoOptions``) from a spec's ``env_options``."""
    cls, fixed = env_options_type(traffic), set(DRAWS[traffic].fixed_options)
    if not isinstance(eo, dict):
        raise ConfigError("replay.env_options", eo, f"a table of {cls.__name__} fields")
    known = {f.name for f in dataclasses.fields(cls)} - fixed
    bad = sorted(set(eo) - known)
    if bad:
        raise ConfigError(
            f"replay.env_options.{bad[0]}", eo[bad[0]], f"{cls.__name__} fields: " + ", ".join(sorted(known))
        )
    try:
        return cls(**eo)
    except TypeError as exc:
        raise ConfigError("replay.env_options", eo, f"valid {cls.__name__} ({exc})") from None


def spec_parts(spec: dict) -> tuple[Scenario, dict]:
    if not isinstance(spec, dict):
        raise ConfigError("replay", spec, "a JSON object")
    need = ("seed", "traffic", "controller", "max_time_s", "env_options", "faults", "scenario_toml")
    for k in need:
        if k not in spec:
            raise ConfigError(f"replay.{k}", None, "a required field (" + ", ".join(need) + ")")
    if not isinstance(spec["scenario_toml"], str):
        raise ConfigError("replay.scenario_toml", spec["scenario_toml"], "the scenario as TOML text")
    try:
        sc = scenario_from_mapping(tomllib.loads(spec["scenario_toml"]))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("replay.scenario_toml", "...", f"valid TOML ({exc})") from None
    traffic = spec["traffic"]
    if not isinstance(traffic, str) or traffic not in CAMPAIGN_TRAFFIC_MODES:
        raise traffic_error("replay.traffic", traffic)
    env_options = env_options_from_spec(traffic, spec["env_options"])
    seed = spec["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError("replay.seed", seed, "an integer >= 0")
    mt = spec["max_time_s"]
    if isinstance(mt, bool) or not isinstance(mt, int | float) or not (math.isfinite(mt) and mt > 0):
        raise ConfigError("replay.max_time_s", mt, "a number > 0")
    guard = spec.get("guard", True)
    if not isinstance(guard, bool):
        raise ConfigError("replay.guard", guard, "true or false")
    queue_delays = spec.get("queue_delays", "scenario")
    if not isinstance(queue_delays, str) or queue_delays not in QUEUE_DELAY_SOURCES:
        raise ConfigError("replay.queue_delays", queue_delays,
                          "one of " + ", ".join(map(repr, QUEUE_DELAY_SOURCES))
                          + " (the scenario's PMFs, or learned from the corridor's own SUMO history)")
    if queue_delays == "learned" and traffic != "sumo":
        raise ConfigError("replay.queue_delays", queue_delays,
                          "'scenario' with traffic " + repr(traffic) + " ('learned' needs traffic 'sumo')")
    if "learned_queue_delays" in spec:
        if queue_delays != "learned":
            raise ConfigError("replay.learned_queue_delays", "...", "absent unless queue_delays is 'learned'")
        recorded_queue_delays(spec, len(sc.signals))
    if not isinstance(spec["faults"], dict):
        raise ConfigError("replay.faults", spec["faults"], "a table of FaultSpec fields")
    parts = {
        "seed": seed,
        "faults": FaultSpec.from_dict(spec["faults"]),
        "env_options": env_options,
        "traffic": traffic,
        "loop_options": LoopOptions(controller=spec["controller"], max_time_s=float(mt)),
        "guard": guard,
    }
    return sc, parts


def run_spec(spec: dict) -> FaultyEpisode:
    """Run a spec / replay document (raises :class:`ConfigError` for a malformed one)."""
    sc, parts = spec_parts(spec)
    return run_faulty_episode(planner_scenario(spec, sc, parts), **parts)


def recorded_queue_delays(spec: dict, n_signals: int) -> list[tuple[Pmf, str]] | None:
    """The document's ``learned_queue_delays`` as ``(PMF, source)`` per signal (None: absent);
    a malformed one raises :class:`ConfigError` naming it."""
    rows = spec.get("learned_queue_delays")
    if rows is None:
        return None
    shape = "{'values': [s, ...], 'probs': [...], 'source': '...'}"
    if not isinstance(rows, list) or len(rows) != n_signals:
        got = f"a list of {len(rows)}" if isinstance(rows, list) else type(rows).__name__
        raise ConfigError("replay.learned_queue_delays", got,
                          f"a list of {n_signals} PMFs, one per signal, each {shape}")
    out = []
    for i, row in enumerate(rows):
        try:
            out.append((Pmf(values=tuple(float(x) for x in row["values"]), probs=tuple(float(x) for x in row["probs"])),
                        str(row.get("source", "queue delay recorded with the replay"))))
        except (TypeError, KeyError, ValueError, AttributeError, ConfigError):
            raise ConfigError(f"replay.learned_queue_delays[{i}]", row, f"a PMF {shape} (probabilities summing to 1)"
                              ) from None
    return out


def planner_scenario(spec: dict, scenario: Scenario, parts: dict) -> Scenario:
    """The scenario the run's controller gets: ``scenario``, or with ``queue_delays = "learned"``
    and a planning controller, its queue delays learned from the corridor's own SUMO history
    (those the document records, if it does)."""
    planning = parts["loop_options"].controller in PLANNING_CONTROLLERS
    if spec.get("queue_delays", "scenario") != "learned" or not planning:
        return scenario
    recorded = recorded_queue_delays(spec, len(scenario.signals))
    if recorded is not None:
        return scenario.replace(signals=tuple(dataclasses.replace(sig, queue_delay_s=pmf, source=source)
                                              for sig, (pmf, source) in zip(scenario.signals, recorded, strict=True)))
    from ecoacc.history.queue_history import with_learned_queue_delays  # SUMO: imported on use

    eo = parts["env_options"]
    return with_learned_queue_delays(scenario, signals=eo.signals, demand_scale=eo.demand_scale, warmup_s=eo.warmup_s)


def replay(path: str | Path) -> EpisodeResult:
    """Re-run a replay file exactly (the same scenario, options, faults and seed)."""
    return replay_episode(path).result


def replay_episode(path: str | Path) -> FaultyEpisode:
    """As :func:`replay`, with the ground-truth evaluation."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text("utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError("--replay", str(p), f"a readable replay file ({exc})") from None
    except ValueError as exc:
        raise ConfigError("--replay", str(p), f"a JSON replay file ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != REPLAY_FORMAT:
        raise ConfigError("--replay", str(p), f"a replay file of format {REPLAY_FORMAT!r}")
    return run_spec(doc)
