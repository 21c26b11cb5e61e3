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
    SUMO drives a network with the run's stop lines (:func:`random_sumo_corridor`): in half the
    runs (``SUMO_RANDOM_ROAD_PROB``) the base scenario's road and stop lines (the shipped Live
    Oak network for ``arcadia`` / ``arcadia_sumo``), in the other half a road drawn as on the
    built-in environment (1-4 stop lines with close pairs, limits 8-30 m/s, speed zones,
    grades), on a network built for it (netconvert, cached; built once however many workers
    ask). Every run draws each signal's cycle, red, yellow and offset (SUMO's programs are
    written from them at reset; cycles are lengthened where needed to keep the green longer
    than the base's worst queue delay), fixed-time or actuated
    programs (``SUMO_ACTUATED_PROB``; actuated signals are marked adaptive with
    ``SUMO_RED_EXTENSION_S``, SUMO's red runs ``red_s`` to ``red_s +``
    ``ACTUATED_MAX_EXTENSION_S``), the demand (``--scale``, ``SUMO_DEMAND_SCALE``), the seed
    (SUMO's random arrivals, turns and lane changes), the controller and the same faults. A
    planning controller's queue-delay PMFs are learned from the draw's own SUMO history (its
    network, programs and demand, without the ego, on a seed of its own; spec field
    ``queue_delays = "learned"``, :mod:`ecoacc.history.queue_history`, cached), as a user
    learns them for a corridor with ``ecoacc history simulate``: the base's PMFs belong to the
    base timing at full demand. The
    ego always starts standing (SUMO inserts it at rest). A run on the Live Oak network is one full 2.6 km trip: about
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
end not reached within the time limit), a comfort exceedance outside emergency braking, a live
counter that disagrees with the ground-truth evaluator (a bug in one of them), or an error
(recorded with its traceback; the campaign goes on). On SUMO, collisions that SUMO reports for
the ego but the true gap does not show (a follower or crossing vehicle hitting it) are counted
too (:func:`~ecoacc.reliability.episode.evaluate`).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import traceback
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ecoacc import __version__
from ecoacc.choices import CAMPAIGN_MAX_RUNS, CAMPAIGN_TRAFFIC_MODES, PROCESS_EXCLUSIVE_TRAFFIC
from ecoacc.config.scenario import Scenario, scenario_to_toml
from ecoacc.errors import ConfigError
from ecoacc.experiments.executor import WARNINGS_KEY, run_jobs
from ecoacc.io import atomic_write_text, to_json
from ecoacc.progress import ProgressBar, forward_warnings
from ecoacc.reliability.draws import DRAWS, ECO_ACC_PROB, random_faults, traffic_error
from ecoacc.reliability.replay import PLANNING_CONTROLLERS, REPLAY_FORMAT, replay, replay_episode, run_spec, spec_parts

__all__ = ["COUNTED", "MAX_RUNS", "REPLAY_FORMAT", "CampaignJob", "aggregate", "campaign_run", "campaign_specs",
           "failure_reasons", "iter_campaign_specs", "load_record", "replay", "replay_episode", "run_campaign",
           "run_spec", "spec_parts"]

COUNTED = (
    "collisions_avoidable",
    "collisions_unavoidable",
    "red_light_violations",
    "strandings",
    "comfort_exceedances",
    "speed_limit_violations",
    "d_min_violations_avoidable",
    "d_min_violations_unavoidable",
)


MAX_RUNS = CAMPAIGN_MAX_RUNS
PAIRED_CONTROLLERS = ("eco-acc", "acc-only")  # a paired campaign's controllers, compared draw by draw
SPEC_CHUNK = 500  # [-] specs drawn and handed to the executor at a time (streamed, not all in memory)


def campaign_specs(scenario: Scenario, *, runs: int, seed: int, traffic: str = "builtin",
                   paired: bool = False) -> list[dict]:
    """The run specifications (replay documents) of a campaign (module docstring), as a list."""
    return list(iter_campaign_specs(scenario, runs=runs, seed=seed, traffic=traffic, paired=paired))


def iter_campaign_specs(scenario: Scenario, *, runs: int, seed: int, traffic: str = "builtin",
                        paired: bool = False) -> Iterator[dict]:
    """The run specifications, drawn one at a time (arguments checked at the call).

    ``paired``: each of the ``runs`` draws twice, once per controller of
    :data:`PAIRED_CONTROLLERS`, keys ``<run key>-<controller>``: the same corridor, timing,
    traffic seed, environment options and faults (the draw of the unpaired campaign's run ``i``,
    its controller replaced), so that the controllers' trip times and energies compare draw by
    draw (:func:`paired_comparison`)."""
    if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= MAX_RUNS:
        raise ConfigError("runs", runs, f"an integer in [1, {MAX_RUNS}]")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**31:
        raise ConfigError("seed", seed, "an integer in [0, 2^31)")
    if not isinstance(traffic, str) or traffic not in CAMPAIGN_TRAFFIC_MODES:
        raise traffic_error("traffic", traffic)
    draws = DRAWS[traffic]
    draws.check(scenario)
    specs = _draw_specs(scenario, draws, runs, seed, traffic)
    return _paired(specs) if paired else specs


def _paired(specs: Iterator[dict]) -> Iterator[dict]:
    for spec in specs:
        for c in PAIRED_CONTROLLERS:
            yield {**spec, "key": _paired_key(spec["key"], c), "controller": c, "paired": True}


def _paired_key(key: str, controller: str) -> str:
    return f"{key}-{controller}"


def _draw_specs(scenario: Scenario, draws, runs: int, seed: int, traffic: str) -> Iterator[dict]:
    for i in range(runs):
        rng = np.random.default_rng(np.random.SeedSequence([seed, i]))
        sc, t_limit, env_options = draws.corridor(scenario, rng)
        families, faults = random_faults(rng)
        run_seed = int(rng.integers(0, 2**31 - 1))
        controller = "eco-acc" if rng.random() < ECO_ACC_PROB else "acc-only"
        if draws.env_options is not None:
            env_options = draws.env_options(sc, rng)
        yield (
            {
                "format": REPLAY_FORMAT,
                "key": _key(i),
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
                "queue_delays": draws.queue_delays,
                "scenario_toml": scenario_to_toml(sc),
            }
        )


def _key(i: int) -> str:
    return f"run{i:06d}"


def _chunks(items: Iterator[dict], n: int) -> Iterator[list[dict]]:
    chunk: list[dict] = []
    for item in items:
        chunk.append(item)
        if len(chunk) >= n:
            yield chunk
            chunk = []
    if chunk:
        yield chunk


SLIM_DROPPED = ("summary", "traceback", "faults", "learned_queue_delays")  # record fields the aggregate does not read
TRIP_FIELDS = ("completed", "travel_time_s", "wheel_energy_kwh_at_equal_final_speed")  # kept for paired_comparison


def _slim(rec: dict) -> dict:
    """The part of a record the aggregate reads (a million records stay in memory)."""
    out = {k: v for k, v in rec.items() if k not in SLIM_DROPPED}
    if rec.get("paired") and isinstance(rec.get("summary"), dict):
        out["trip"] = {k: rec["summary"].get(k) for k in TRIP_FIELDS}
    ev = out.get("evaluation")
    if isinstance(ev, dict):
        out["evaluation"] = {k: v for k, v in ev.items() if not isinstance(v, list)}
    return out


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
    if ev.get("speed_limit_violations"):
        out.append(f"{ev['speed_limit_violations']} speeding stretch(es), up to "
                   f"{ev['max_speed_excess_mps']:.2f} m/s above the limit")
    if ev.get("d_min_violations_avoidable"):
        worst = min(b["gap_m"] for b in ev["d_min_breaches"] if b["avoidable"])
        out.append(f"{ev['d_min_violations_avoidable']} avoidable d_min violation(s), gap down to {worst:.2f} m")
    if ev.get("counter_mismatches"):
        out.append(f"live counters disagree with the ground-truth evaluator: {ev['counter_mismatches']}")
    return out


def spec_digest(spec: dict) -> str:
    """16 hex digits of a SHA-256 of the spec (every field, keys sorted): a record made for
    another spec (another seed, scenario, draw or field) is never taken for this one's."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()[:16]


def campaign_run(spec: dict) -> dict:
    """Run one campaign spec and return its record; never raises (worker entry point)."""
    t0 = time.perf_counter()
    rec = {k: spec.get(k) for k in ("key", "index", "seed", "controller", "fault_families", "faults", "traffic")}
    rec["queue_delays"] = spec.get("queue_delays", "scenario")
    rec["spec_digest"] = spec_digest(spec)
    if spec.get("paired"):
        rec["paired"] = True
        rec["signal_control"] = (spec.get("env_options") or {}).get("signals")
    try:
        ep = run_spec(spec)
        ev = ep.evaluation
        summary = ep.result.summary.to_dict()
        reasons = failure_reasons(ev)
        if rec["queue_delays"] == "learned" and spec.get("controller") in PLANNING_CONTROLLERS:
            rec["learned_queue_delays"] = [  # what the planner ran on: its replay file carries them
                {"values": list(sig.queue_delay_s.values), "probs": list(sig.queue_delay_s.probs), "source": sig.source}
                for sig in ep.scenario.signals]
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
                    "wheel_energy_kwh_at_equal_final_speed",
                )
            },
        )
    except Exception as exc:  # noqa: BLE001 - recorded, the campaign goes on
        rec.update(
            status="error", failed=True, reasons=[f"{type(exc).__name__}: {exc}"], traceback=traceback.format_exc()
        )
    rec["elapsed_s"] = time.perf_counter() - t0
    return rec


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


RECORD_EVALUATION_KEYS = (
    "collisions_avoidable", "collisions_unavoidable", "red_light_violations", "stranded", "fallback_steps",
    "control_sources", "comfort_exceedance", "comfort_detail",
)


def load_record(path: Path) -> tuple[dict | None, str]:
    """A finished run's record, or ``(None, why it is not usable)`` (``""``: an error record,
    re-run without a warning). A damaged file (truncated, not an object, without its
    evaluation) is never trusted."""
    try:
        rec = json.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return None, f"is unreadable ({type(exc).__name__})"
    if not isinstance(rec, dict):
        return None, "is not a JSON object"
    if rec.get("key") != path.stem:
        return None, f"holds key {rec.get('key')!r}, not {path.stem!r}"
    if rec.get("status") != "ok":
        return None, ""
    ev = rec.get("evaluation")
    if not isinstance(ev, dict) or any(k not in ev for k in RECORD_EVALUATION_KEYS):
        return None, "has no complete evaluation"
    if not isinstance(ev.get("control_sources"), dict):
        return None, "has no complete evaluation"
    return rec, ""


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
        "speed_limit_violations": sum(e.get("speed_limit_violations", 0) for e in ev),
        "max_speed_excess_mps": max((e.get("max_speed_excess_mps", 0.0) for e in ev), default=0.0),
        "d_min_violations_avoidable": sum(e.get("d_min_violations_avoidable", 0) for e in ev),
        "d_min_violations_unavoidable": sum(e.get("d_min_violations_unavoidable", 0) for e in ev),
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


def _pct(a: float, b: float) -> float:
    return 100.0 * (a / b - 1.0)


def _spread(values: list[float]) -> dict | None:
    if not values:
        return None
    v = np.asarray(values, dtype=float)
    return {"median": float(np.median(v)), "mean": float(v.mean()), "p10": float(np.percentile(v, 10)),
            "p90": float(np.percentile(v, 90)), "min": float(v.min()), "max": float(v.max())}


def paired_comparison(records: list[dict]) -> dict:
    """ECO-ACC against ACC-only draw by draw in a paired campaign's records (their ``trip``s).

    A draw counts where both runs are ``ok`` and completed; per draw, the relative change of
    ECO-ACC's travel time and of its wheel energy at equal final speed against ACC-only's
    (``time_change_pct``, ``energy_change_pct``: median, mean, p10, p90, min, max), both
    controllers' median trips, and the same split by the draw's signal control where the
    environment draws one (SUMO: ``fixed`` / ``actuated``). ``worst_time`` lists the five draws
    with the largest time change."""
    by_draw: dict[int, dict[str, dict]] = {}
    for r in records:
        if r.get("paired") and r.get("status") == "ok" and isinstance(r.get("trip"), dict):
            by_draw.setdefault(int(r["index"]), {})[r["controller"]] = r
    eco, base = PAIRED_CONTROLLERS
    rows = []
    for i in sorted(by_draw):
        pair = by_draw[i]
        if eco not in pair or base not in pair:
            continue
        a, b = pair[eco]["trip"], pair[base]["trip"]
        if not (a.get("completed") and b.get("completed")):
            continue
        ea, eb = a.get("wheel_energy_kwh_at_equal_final_speed"), b.get("wheel_energy_kwh_at_equal_final_speed")
        rows.append({"index": i, "signal_control": pair[eco].get("signal_control"),
                     "time_s": (a["travel_time_s"], b["travel_time_s"]),
                     "time_change_pct": _pct(a["travel_time_s"], b["travel_time_s"]),
                     "energy_change_pct": _pct(ea, eb) if ea is not None and eb else None})

    def summary(sel: list[dict]) -> dict:
        return {"draws": len(sel),
                "time_change_pct": _spread([r["time_change_pct"] for r in sel]),
                "energy_change_pct": _spread([r["energy_change_pct"] for r in sel
                                              if r["energy_change_pct"] is not None]),
                f"median_trip_s_{eco}": float(np.median([r["time_s"][0] for r in sel])) if sel else None,
                f"median_trip_s_{base}": float(np.median([r["time_s"][1] for r in sel])) if sel else None}

    out = {"controllers": list(PAIRED_CONTROLLERS), "draws_with_both_runs": sum(len(p) == 2 for p in by_draw.values()),
           **summary(rows)}
    controls = sorted({r["signal_control"] for r in rows if r["signal_control"] is not None})
    if controls:
        out["by_signal_control"] = {c: summary([r for r in rows if r["signal_control"] == c]) for c in controls}
    out["worst_time"] = [{k: r[k] for k in ("index", "signal_control", "time_s", "time_change_pct")}
                         for r in sorted(rows, key=lambda r: -r["time_change_pct"])[:5]]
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
    paired: bool = False,
) -> dict:
    """Run (or resume) a campaign and write ``out_dir/campaign.json``; returns its content.

    ``scheduler``: a Dask scheduler address, ``distributed.Client`` or cluster (default: a local
    pool of spawned processes, ``workers`` of them, default the CPU count). ``paired``: each of
    the ``runs`` draws runs once per controller (:func:`iter_campaign_specs`), ``2 runs``
    records, and ``campaign.json`` adds ``paired`` (:func:`paired_comparison`).
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError("out_dir", str(out), "a directory (created if missing), not a file")
    specs = iter_campaign_specs(scenario, runs=runs, seed=seed, traffic=traffic, paired=paired)
    workers = int(workers) if workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise ConfigError("workers", workers, "an integer >= 1")
    runs_dir, rep_dir = out / "runs", out / "replays"
    runs_dir.mkdir(parents=True, exist_ok=True)
    all_keys = [_paired_key(_key(i), c) for i in range(runs) for c in PAIRED_CONTROLLERS] if paired \
        else [_key(i) for i in range(runs)]
    keys = set(all_keys)
    done: dict[str, dict] = {}  # key -> the record's slim copy (what the aggregate needs)
    for p in sorted(runs_dir.glob("*.json")):
        if p.stem not in keys:
            continue
        rec, problem = load_record(p)
        if rec is not None:
            done[p.stem] = _slim(rec)
        elif problem:
            warnings.warn(f"campaign: {p} {problem}; the run is done again", stacklevel=2)
    t0 = time.perf_counter()
    n_done = [len(done)]
    by_key: dict[str, dict] = {}

    def on_done(rec: dict) -> None:
        rec["ecoacc_version"] = __version__
        if rec.get("failed"):
            doc = dict(by_key[rec["key"]], ecoacc_version=__version__, reasons=rec.get("reasons", []))
            if rec.get("learned_queue_delays"):
                doc["learned_queue_delays"] = rec["learned_queue_delays"]
            path = rep_dir / f"{rec['key']}.json"
            atomic_write_text(path, to_json(doc))
            rec["replay"] = str(path)
        atomic_write_text(runs_dir / f"{rec['key']}.json", to_json(rec))
        done[rec["key"]] = _slim(rec)
        n_done[0] += 1
        forward_warnings(rec.get(WARNINGS_KEY), rec["key"])
        bar.update(note=f"{rec['key']} " + ("FAIL " + "; ".join(rec.get("reasons", []))[:120]
                                            if rec.get("failed") else "ok"))

    ran = 0
    bar = ProgressBar(len(all_keys), desc="campaign", unit="runs", initial=len(done), enabled=progress)
    try:
        for chunk in _chunks(specs, SPEC_CHUNK):
            by_key = {sp["key"]: sp for sp in chunk}
            other = [sp["key"] for sp in chunk
                     if sp["key"] in done and done[sp["key"]].get("spec_digest") != spec_digest(sp)]
            if other:  # made for another spec (another seed or scenario, or an older version's draws)
                warnings.warn(f"campaign: {len(other)} record(s) in {runs_dir} were made for other specs "
                              f"(first {other[0]}); those runs are done again", stacklevel=2)
                for k in other:
                    del done[k]
                n_done[0] -= len(other)
            todo = [sp for sp in chunk if sp["key"] not in done]
            if todo:
                _execute(todo, workers, scheduler, on_done)
            ran += len(todo)
    finally:
        bar.close()
    records = [done[k] for k in all_keys if k in done]
    result = aggregate(records, runs=len(all_keys), seed=seed, traffic=traffic)
    if paired:
        result["draws"] = runs
        result["paired"] = paired_comparison(records)
    result["wall_time_s"] = time.perf_counter() - t0
    result["ran"] = ran
    atomic_write_text(out / "campaign.json", to_json(result))
    return result
