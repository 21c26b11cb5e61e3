"""Monte Carlo reliability campaign: random corridors x signal timings x traffic x faults.

:func:`campaign_specs` draws ``runs`` run specifications from ``seed`` (each from its own
``SeedSequence([seed, i])``, so run ``i`` does not depend on ``runs``). Traffic modes
(:data:`~ecoacc.choices.CAMPAIGN_TRAFFIC_MODES`):

``builtin`` / ``none`` (the built-in environment)
    a corridor derived from the base scenario (length ``ROAD_LENGTH_M``, 2-3 signals with
    random positions, cycles, reds, yellows and offsets, some adaptive), a speed limit, an
    initial speed, a traffic density and a random cut-in rate, a controller, and faults
    (:data:`FAULT_MENU`: each family joins a run with ``FAULT_FAMILY_PROB``). Shorter roads
    than the paper's 2.6 km keep a run near one second; every signal approach, queue and cut-in
    mechanism is the same.
``sumo`` (:class:`~ecoacc.envs.sumo.SumoCorridorEnv`, libsumo)
    SUMO drives the shipped Live Oak network, whose stop lines are fixed: the base scenario
    must fit it (``arcadia`` or ``arcadia_sumo``; checked up front) and the road stays the
    full corridor (every stop line must lie before ``road.length_m``, so the road cannot be
    shortened). What is randomised is what the environment takes from the scenario and its
    options (:func:`random_sumo_corridor`): each signal's cycle, red, yellow and offset (SUMO's
    programs are written from them at reset; positions, names and queue-delay PMFs stay the
    base's, cycles are lengthened where needed to keep the green longer than the worst queue
    delay), fixed-time or actuated programs (``SUMO_ACTUATED_PROB``; actuated signals are
    marked adaptive with ``SUMO_RED_EXTENSION_S``, SUMO's red runs ``red_s`` to ``red_s +``
    ``ACTUATED_MAX_EXTENSION_S``), the demand (``--scale``, ``SUMO_DEMAND_SCALE``), the seed
    (SUMO's random arrivals, turns and lane changes), the controller and the same faults. The
    ego always starts standing (SUMO inserts it at rest). A run is one full 2.6 km trip: about
    5-10 s of wall time (SUMO's 240 s warm-up included). ``env_options`` holds
    :class:`~ecoacc.envs.sumo.SumoOptions` fields there (``signals``, ``demand_scale``).
    libsumo runs one simulation per process: the local pool's workers are spawned processes,
    recycled after each SUMO run; Dask workers must run one thread each (``--nthreads 1``),
    otherwise a second SUMO run in the same process is refused and recorded as an error.

A spec is a plain JSON-able dict and is at the same time the run's **replay document**:
:func:`campaign_run` (a pure top-level function, ``spec -> record``) runs it anywhere (local
process pool or Dask); :func:`replay` re-runs a replay file exactly.

Layout of ``out_dir``::

    DIR/runs/<key>.json      one record per run, written atomically (resume: existing ones are skipped)
    DIR/replays/<key>.json   the replay document of every failing run
    DIR/campaign.json        the aggregate (written atomically at the end)

A run *fails* when it has an avoidable collision, a red-light violation, a stranding (the road
end not reached within the time limit), a comfort exceedance outside emergency braking, or
an error (recorded with its traceback; the campaign goes on). On SUMO, collisions that SUMO
reports for the ego but the true gap does not show (a follower or crossing vehicle hitting it)
are counted too (:func:`~ecoacc.reliability.episode.evaluate`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import sys
import time
import tomllib
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ecoacc import __version__
from ecoacc.choices import CAMPAIGN_TRAFFIC_MODES, PROCESS_EXCLUSIVE_TRAFFIC
from ecoacc.config.scenario import (
    Pmf,
    RoadConfig,
    Scenario,
    SignalConfig,
    scenario_from_mapping,
    scenario_to_toml,
)
from ecoacc.envs.factory import env_options_type
from ecoacc.envs.sumo import network as sumo_net
from ecoacc.errors import ConfigError
from ecoacc.experiments.executor import run_jobs
from ecoacc.io import atomic_write_text, to_json
from ecoacc.reliability.episode import FaultyEpisode, run_faulty_episode
from ecoacc.reliability.faults import FaultSpec
from ecoacc.sim.loop import EpisodeResult, LoopOptions

REPLAY_FORMAT = "ecoacc-replay/1"
ROAD_LENGTH_M = (500.0, 900.0)  # [m] range of the random road length
SIGNALS_PER_ROAD = (2, 3)  # [-] range of the number of signals
FIRST_SIGNAL_M = 60.0  # [m] the first stop line at least this far from the start
SIGNAL_SPACING_M = 120.0  # [m] minimum spacing of stop lines
LAST_SIGNAL_BEFORE_END_M = 60.0  # [m] the last stop line at least this far before the end
CYCLE_S = (60.0, 120.0)  # [s] range of cycle lengths
RED_FRACTION = (0.3, 0.5)  # [-] range of red / cycle
YELLOW_S = (3.0, 4.5)  # [s] range of yellows
ADAPTIVE_PROB = 0.3  # [-] probability that a signal is adaptive
RED_EXTENSION_S = Pmf(values=(0.0, 4.0, 8.0), probs=(0.5, 0.3, 0.2))  # adaptive signals' red extension
SPEED_LIMIT_MPS = (12.0, 17.0)  # [m/s] range of speed limits
DENSITY_VEH_PER_KM = (0.0, 30.0)  # [veh/km] range of initial densities
CUT_IN_RATE_PER_KM = (0.0, 1.0)  # [1/km] range of random cut-in rates
ECO_ACC_PROB = 0.7  # [-] probability of the eco-acc controller (else acc-only)
FAULT_FAMILY_PROB = 0.35  # [-] probability that a fault family joins a run
FAULT_START_S = (0.0, 45.0)  # [s] range of outage / burst start times
TIME_LIMIT_MARGIN_S = 90.0  # [s] time limit = free-flow time + every red + this
SUMO_ACTUATED_PROB = 0.3  # [-] probability that a SUMO run has actuated (else fixed-time) programs
SUMO_DEMAND_SCALE = (0.25, 1.25)  # [-] range of SUMO's demand factor (--scale) on the evening peak
SUMO_RED_EXTENSION_S = Pmf(values=(0.0, 5.0, 10.0, 15.0), probs=(0.4, 0.3, 0.2, 0.1))  # assumed
# red extension of SUMO's actuated signals as the planner models it (the bound is SUMO's
# ACTUATED_MAX_EXTENSION_S; the actual extension depends on the side-street arrivals)
GREEN_SLACK_S = 1.0  # [s] campaign signals: green >= worst queue delay (+ red extension) + this
SUMO_FIXED_OPTIONS = ("net_file", "route_file")  # SumoOptions a spec cannot set
FAULT_MENU = {
    "spat_latency": {"spat_latency_s": (0.0015, 0.07, 0.15)},
    "spat_loss": {"spat_loss_prob": (0.1, 0.3, 0.5)},
    "spat_outage": {"spat_outage_s": (1.0, 3.0, 10.0)},
    "spat_timing": {"spat_timing_mae_s": (1.1,)},
    "radar": {"radar_gap_noise_std_m": (0.3,), "radar_speed_noise_std_mps": (0.2,), "radar_dropout_prob": (0.02,)},
    "mpc_rate": {"mpc_failure_prob": (0.01, 0.1)},
    "mpc_burst": {"mpc_burst_s": (0.5, 1.0, 2.0)},
    "invalid_values": {"invalid_value_prob": (0.02,)},
}
COUNTED = (
    "collisions_avoidable",
    "collisions_unavoidable",
    "red_light_violations",
    "strandings",
    "comfort_exceedances",
)


def _u(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(rng.uniform(*lo_hi))


def _shortest_cycle_s(worst_delay_s: float, yellow_s: float, red_fraction: float) -> float:
    """The shortest cycle whose green outlasts ``worst_delay_s`` by ``GREEN_SLACK_S``."""
    return (worst_delay_s + GREEN_SLACK_S + yellow_s) / (1.0 - red_fraction)


def random_corridor(base: Scenario, rng: np.random.Generator) -> tuple[Scenario, float]:
    """A random corridor on the base scenario's vehicle and settings; ``(scenario, time limit)``."""
    length = round(_u(rng, ROAD_LENGTH_M), 1)
    n = int(rng.integers(SIGNALS_PER_ROAD[0], SIGNALS_PER_ROAD[1] + 1))
    span = length - FIRST_SIGNAL_M - LAST_SIGNAL_BEFORE_END_M - (n - 1) * SIGNAL_SPACING_M
    cuts = np.sort(rng.uniform(0.0, max(span, 1.0), n))
    positions = [round(FIRST_SIGNAL_M + c + k * SIGNAL_SPACING_M, 1) for k, c in enumerate(cuts)]
    qd = base.signals[0].queue_delay_s if base.signals else Pmf()
    signals = []
    reds = 0.0
    for k, pos in enumerate(positions):
        cycle = round(_u(rng, CYCLE_S), 1)
        red_frac = _u(rng, RED_FRACTION)
        yellow = round(_u(rng, YELLOW_S), 1)
        adaptive = bool(rng.random() < ADAPTIVE_PROB)
        # the green must outlast the worst queue delay (+ extension): stretch a short cycle
        # (never binding on the built-in arcadia, so its campaigns keep their draws)
        need = _shortest_cycle_s(qd.max + (RED_EXTENSION_S.max if adaptive else 0.0), yellow, red_frac)
        if cycle < need:
            cycle = math.ceil(need * 10.0) / 10.0
        red = round(cycle * red_frac, 1)
        signals.append(
            SignalConfig(
                position_m=pos,
                cycle_s=cycle,
                red_s=red,
                yellow_s=yellow,
                offset_s=round(float(rng.uniform(0.0, cycle)), 1),
                queue_delay_s=qd,
                adaptive=adaptive,
                red_extension_s=RED_EXTENSION_S if adaptive else Pmf(),
                name=f"random signal {k + 1}",
            )
        )
        reds += red + yellow + (RED_EXTENSION_S.max if adaptive else 0.0)
    limit = round(_u(rng, SPEED_LIMIT_MPS), 2)
    t_limit = round(length / limit + reds + TIME_LIMIT_MARGIN_S, 1)
    traffic = dataclasses.replace(
        base.traffic,
        cut_in_rate_per_km=round(_u(rng, CUT_IN_RATE_PER_KM), 3),
        desired_speed_mps=min(base.traffic.desired_speed_mps, limit),
        events=(),
    )
    sc = base.replace(
        name=f"{base.name}-random",
        road=RoadConfig(length_m=length, speed_limit_mps=limit),
        signals=tuple(signals),
        traffic=traffic,
        eco=dataclasses.replace(base.eco, max_travel_time_s=t_limit, final_speed_mps=None),
    )
    return sc, t_limit


def random_sumo_corridor(base: Scenario, rng: np.random.Generator) -> tuple[Scenario, float, dict]:
    """Random timings, program kind and demand on the SUMO corridor; ``(scenario, time limit, env_options)``.

    The stop lines, the road and the speed limit are the base scenario's (the network's).
    """
    actuated = bool(rng.random() < SUMO_ACTUATED_PROB)
    ext = SUMO_RED_EXTENSION_S if actuated else Pmf()
    signals = []
    reds = 0.0
    for sig in base.signals:
        red_frac = _u(rng, RED_FRACTION)
        yellow = round(_u(rng, YELLOW_S), 1)
        need = _shortest_cycle_s(sig.queue_delay_s.max + ext.max, yellow, red_frac)
        cycle = max(round(float(rng.uniform(max(CYCLE_S[0], need), max(CYCLE_S[1], need))), 1),
                    math.ceil(need * 10.0) / 10.0)
        red = round(cycle * red_frac, 1)
        signals.append(
            dataclasses.replace(
                sig,
                cycle_s=cycle,
                red_s=red,
                yellow_s=yellow,
                offset_s=round(float(rng.uniform(0.0, cycle)), 1),
                adaptive=actuated,
                red_extension_s=ext,
                red_extension_model="stretch" if actuated else "fixed-cycle",  # SUMO: uncoordinated
            )
        )
        reds += red + yellow + (sumo_net.ACTUATED_MAX_EXTENSION_S if actuated else 0.0)
    limit = base.road.speed_limit_mps
    t_limit = round(base.road.length_m / limit + reds + TIME_LIMIT_MARGIN_S, 1)
    sc = base.replace(
        name=f"{base.name}-random",
        signals=tuple(signals),
        eco=dataclasses.replace(base.eco, max_travel_time_s=t_limit),
    )
    env_options = {
        "signals": "actuated" if actuated else "fixed",
        "demand_scale": round(_u(rng, SUMO_DEMAND_SCALE), 3),
    }
    return sc, t_limit, env_options


def random_faults(rng: np.random.Generator) -> tuple[list[str], FaultSpec]:
    families = [name for name in FAULT_MENU if rng.random() < FAULT_FAMILY_PROB]
    kw: dict = {}
    for name in families:
        for key, choices in FAULT_MENU[name].items():
            kw[key] = float(choices[int(rng.integers(len(choices)))])
        if name == "spat_outage":
            kw["spat_outage_start_s"] = round(_u(rng, FAULT_START_S), 1)
        if name == "mpc_burst":
            kw["mpc_burst_start_s"] = round(_u(rng, FAULT_START_S), 1)
        if name == "radar":
            kw["radar_dropout_s"] = round(float(rng.uniform(0.2, 1.0)), 1)
    return families, FaultSpec(**kw)


def _traffic_error(field: str, value) -> ConfigError:
    return ConfigError(
        field, value, "one of " + ", ".join(map(repr, CAMPAIGN_TRAFFIC_MODES))
        + " (the built-in environment, with or without traffic, or SUMO)",
    )


def _builtin_corridor(base: Scenario, rng: np.random.Generator) -> tuple[Scenario, float, dict | None]:
    sc, t_limit = random_corridor(base, rng)
    return sc, t_limit, None  # the environment options are drawn after the controller


def _builtin_env_options(sc: Scenario, rng: np.random.Generator) -> dict:
    return {
        "initial_v_mps": round(float(rng.uniform(0.0, sc.road.speed_limit_mps)), 2),
        "density_veh_per_km": round(_u(rng, DENSITY_VEH_PER_KM), 2),
    }


def _sumo_check(base: Scenario) -> None:
    """The shipped network's stop lines are fixed: the base scenario must fit them."""
    sumo_net.check_scenario_fits(sumo_net.load_corridor(), base)


@dataclass(frozen=True)
class _Draws:
    """How a traffic mode's runs are drawn: the base check, the corridor (with the environment
    options when they depend on it only), the environment options after the controller, and the
    options a spec may not set."""

    check: Callable[[Scenario], None]
    corridor: Callable[[Scenario, np.random.Generator], tuple[Scenario, float, dict | None]]
    env_options: Callable[[Scenario, np.random.Generator], dict] | None
    fixed_options: tuple[str, ...]


DRAWS = {
    "builtin": _Draws(lambda base: None, _builtin_corridor, _builtin_env_options, ("events",)),
    "none": _Draws(lambda base: None, _builtin_corridor, _builtin_env_options, ("events",)),
    "sumo": _Draws(_sumo_check, random_sumo_corridor, None, SUMO_FIXED_OPTIONS),
}


def campaign_specs(scenario: Scenario, *, runs: int, seed: int, traffic: str = "builtin") -> list[dict]:
    """The run specifications (replay documents) of a campaign (module docstring)."""
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ConfigError("runs", runs, "an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**31:
        raise ConfigError("seed", seed, "an integer in [0, 2^31)")
    if not isinstance(traffic, str) or traffic not in CAMPAIGN_TRAFFIC_MODES:
        raise _traffic_error("traffic", traffic)
    draws = DRAWS[traffic]
    draws.check(scenario)
    specs = []
    for i in range(runs):
        rng = np.random.default_rng(np.random.SeedSequence([seed, i]))
        sc, t_limit, env_options = draws.corridor(scenario, rng)
        families, faults = random_faults(rng)
        run_seed = int(rng.integers(0, 2**31 - 1))
        controller = "eco-acc" if rng.random() < ECO_ACC_PROB else "acc-only"
        if draws.env_options is not None:
            env_options = draws.env_options(sc, rng)
        specs.append(
            {
                "format": REPLAY_FORMAT,
                "key": f"run{i:06d}",
                "index": i,
                "campaign_seed": int(seed),
                "seed": run_seed,
                "traffic": traffic,
                "controller": controller,
                "max_time_s": t_limit,
                "env_options": env_options,
                "fault_families": families,
                "faults": faults.to_dict(),
                "guard": True,
                "scenario_toml": scenario_to_toml(sc),
            }
        )
    return specs


def _env_options(traffic: str, eo: dict):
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


# -- one run ---------------------------------------------------------------------------------------------
def _spec_parts(spec: dict) -> tuple[Scenario, dict]:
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
        raise _traffic_error("replay.traffic", traffic)
    env_options = _env_options(traffic, spec["env_options"])
    seed = spec["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError("replay.seed", seed, "an integer >= 0")
    mt = spec["max_time_s"]
    if isinstance(mt, bool) or not isinstance(mt, int | float) or not (math.isfinite(mt) and mt > 0):
        raise ConfigError("replay.max_time_s", mt, "a number > 0")
    guard = spec.get("guard", True)
    if not isinstance(guard, bool):
        raise ConfigError("replay.guard", guard, "true or false")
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
    sc, parts = _spec_parts(spec)
    return run_faulty_episode(sc, **parts)


def failure_reasons(ev: dict) -> list[str]:
    out = []
    if ev["collisions_avoidable"]:
        out.append(f"{ev['collisions_avoidable']} avoidable collision(s)")
    if ev["red_light_violations"]:
        out.append(f"{ev['red_light_violations']} red-light violation(s)")
    if ev["stranded"]:
        out.append(f"stranded at {ev['final_s_m']:.1f} m (longest standstill {ev['longest_standstill_s']:.1f} s)")
    if ev["comfort_exceedance"]:
        out.append(f"comfort exceeded outside emergency braking: {ev['comfort_detail']}")
    return out


def campaign_run(spec: dict) -> dict:
    """Run one campaign spec and return its record; never raises (worker entry point)."""
    t0 = time.perf_counter()
    rec = {k: spec.get(k) for k in ("key", "index", "seed", "controller", "fault_families", "faults", "traffic")}
    try:
        ep = run_spec(spec)
        ev = ep.evaluation
        summary = ep.result.summary.to_dict()
        reasons = failure_reasons(ev)
        rec.update(
            status="ok",
            failed=bool(reasons),
            reasons=reasons,
            evaluation=json.loads(to_json({k: v for k, v in ev.items()})),
            summary={
                k: summary[k]
                for k in (
                    "completed",
                    "travel_time_s",
                    "stops",
                    "collisions",
                    "red_light_violations",
                    "fallback_steps",
                    "control_sources",
                    "min_gap_m",
                    "steps",
                )
            },
        )
    except Exception as exc:  # noqa: BLE001 - recorded, the campaign goes on
        rec.update(
            status="error", failed=True, reasons=[f"{type(exc).__name__}: {exc}"], traceback=traceback.format_exc()
        )
    rec["elapsed_s"] = time.perf_counter() - t0
    return rec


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


# -- execution: the executor of sweeps and campaigns (local spawn pool or Dask) ------------------------
@dataclass(frozen=True)
class CampaignJob:
    """One campaign run as an :class:`~ecoacc.experiments.executor.Job` (the spec carries its
    own scenario, so the executor's shared context is unused)."""

    spec: dict

    @property
    def key(self) -> str:
        return str(self.spec["key"])

    @property
    def needs_own_process(self) -> bool:
        return self.spec.get("traffic") in PROCESS_EXCLUSIVE_TRAFFIC  # libsumo: one simulation per process

    def run(self, context=None) -> dict:
        return campaign_run(self.spec)

    def error_record(self, message: str) -> dict:
        return {"key": self.spec["key"], "index": self.spec["index"], "status": "error", "failed": True,
                "reasons": [f"worker failed: {message}"]}


def _execute(specs: list[dict], workers: int, scheduler, on_done) -> None:
    if scheduler is None and workers == 1:  # in this process, one run after the other
        for sp in specs:
            on_done(campaign_run(sp))
        return
    run_jobs([CampaignJob(sp) for sp in specs], None, on_done=on_done, scheduler=scheduler, workers=workers)


def aggregate(records: list[dict], *, runs: int, seed: int, traffic: str) -> dict:
    ok = [r for r in records if r.get("status") == "ok"]
    ev = [r["evaluation"] for r in ok]
    tgs = [e["min_time_gap_s"] for e in ev if e.get("min_time_gap_s") is not None]
    by_family: dict[str, dict] = {}
    for r in ok:
        for fam in r.get("fault_families") or ["none"]:
            d = by_family.setdefault(fam, {"runs": 0, "failed": 0})
            d["runs"] += 1
            d["failed"] += int(r["failed"])
    out = {
        "runs": len(records),
        "requested_runs": runs,
        "seed": seed,
        "traffic": traffic,
        "errors": sum(r.get("status") != "ok" for r in records),
        "failed_runs": sum(bool(r.get("failed")) for r in records),
        "collisions_avoidable": sum(e["collisions_avoidable"] for e in ev),
        "collisions_unavoidable": sum(e["collisions_unavoidable"] for e in ev),
        "red_light_violations": sum(e["red_light_violations"] for e in ev),
        "strandings": sum(bool(e["stranded"]) for e in ev),
        "fallback_activations": sum(e["fallback_steps"] for e in ev),
        "runs_with_fallback": sum(e["fallback_steps"] > 0 for e in ev),
        "control_sources": {s: sum(e["control_sources"].get(s, 0) for e in ev) for s in ("mpc", "shifted", "braking")},
        "comfort_exceedances": sum(bool(e["comfort_exceedance"]) for e in ev),
        "comfort_exceedance_kinds": {k: sum(k in e["comfort_detail"] for e in ev) for k in ("decel", "accel", "jerk")},
        "abs_jerk_exceedance_runs": sum(e.get("abs_jerk_exceedance_steps", 0) > 0 for e in ev),
        "min_time_gap_s": min(tgs) if tgs else None,
        "min_gap_m": min((e["min_gap_m"] for e in ev if e.get("min_gap_m") is not None), default=None),
        "mpc_faults_applied": all(e.get("mpc_faults_applied", True) for e in ev),
        "guard": sorted({e.get("guard") for e in ev if e.get("guard")}),
        "by_fault_family": by_family,
        "failing_keys": [r["key"] for r in records if r.get("failed")],
        "ecoacc_version": __version__,
    }
    return out


def run_campaign(
    scenario: Scenario,
    *,
    runs: int,
    seed: int,
    traffic: str = "builtin",
    out_dir: str | Path,
    scheduler=None,
    workers: int | None = None,
    progress: bool = False,
) -> dict:
    """Run (or resume) a campaign and write ``out_dir/campaign.json``; returns its content.

    ``scheduler``: a Dask scheduler address, ``distributed.Client`` or cluster (default: a local
    pool of spawned processes, ``workers`` of them, default the CPU count).
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError("out_dir", str(out), "a directory (created if missing), not a file")
    specs = campaign_specs(scenario, runs=runs, seed=seed, traffic=traffic)
    workers = int(workers) if workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise ConfigError("workers", workers, "an integer >= 1")
    runs_dir, rep_dir = out / "runs", out / "replays"
    runs_dir.mkdir(parents=True, exist_ok=True)
    done: dict[str, dict] = {}
    for p in runs_dir.glob("*.json"):
        try:
            rec = json.loads(p.read_text("utf-8"))
        except (OSError, ValueError):
            continue
        if rec.get("key") == p.stem and rec.get("status") == "ok":
            done[p.stem] = rec
    by_key = {sp["key"]: sp for sp in specs}
    todo = [sp for sp in specs if sp["key"] not in done]
    t0 = time.perf_counter()
    n_done = [len(done)]

    def on_done(rec: dict) -> None:
        rec["ecoacc_version"] = __version__
        if rec.get("failed"):
            doc = dict(by_key[rec["key"]], ecoacc_version=__version__, reasons=rec.get("reasons", []))
            path = rep_dir / f"{rec['key']}.json"
            atomic_write_text(path, to_json(doc))
            rec["replay"] = str(path)
        atomic_write_text(runs_dir / f"{rec['key']}.json", to_json(rec))
        done[rec["key"]] = rec
        n_done[0] += 1
        if progress:
            print(
                f"[{n_done[0]}/{len(specs)}] {rec['key']}: "
                + ("FAIL " + "; ".join(rec.get("reasons", []))[:120] if rec.get("failed") else "ok"),
                file=sys.stderr,
            )

    if todo:
        _execute(todo, workers, scheduler, on_done)
    records = [done[sp["key"]] for sp in specs if sp["key"] in done]
    result = aggregate(records, runs=runs, seed=seed, traffic=traffic)
    result["wall_time_s"] = time.perf_counter() - t0
    result["ran"] = len(todo)
    atomic_write_text(out / "campaign.json", to_json(result))
    return result
