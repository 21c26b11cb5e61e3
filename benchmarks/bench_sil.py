"""SIL benchmark ([sil]): real-time figures, equivalence and faults on the home and random corridors.

Run: ``python benchmarks/bench_sil.py [--count 8] [--sumo-count 4] [--fault-count 2] [--seed 11]
[--clock realtime|lockstep] [--quick]``. Trips run one after another (each is four processes paced
to the wall clock: on the real-time clock run nothing else meanwhile). Three parts:

- **builtin** at ``--time-scale 10``: arcadia, then ``--count`` random corridors drawn from the
  whole scenario schema by the reliability campaign's draws (1-4 signals, fixed-time, adaptive
  and stretch programs, limits 8-30 m/s, grades, speed zones, initial speeds, traffic density,
  ECO-ACC or ACC-only);
- **sumo** at ``--time-scale 5``: arcadia and ``--sumo-count`` drawn SUMO corridors (drawn roads
  on networks built for them, fixed-time or actuated programs, demand);
- **faults** at ``--time-scale 10``: each of ``kill:planner``, ``kill:acc``, ``restart:planner``,
  ``bus-off`` (at a drawn 20-70 % of the trip), ``delay:spat=150ms`` and ``drop:radar=30%`` on
  ``--fault-count`` drawn builtin corridors.

Before each trip the calibration workload of ``calibration.py`` is timed (``calibration_ms``,
printed and per part in the summary): the timing figures of a real-time trip move with the
host's speed, which on a shared VM drifts between periods.

Each trip is compared with the deterministic loop (:mod:`ecoacc.sil.equivalence`). Prints the
distributions and the worst case, writes ``benchmarks/results/sil.json``.

Targets (this 2-core machine): builtin x10 and SUMO x5: the 200 ms task's p99 jitter <= 5 ms,
0 deadline misses, SPaT->command p99 <= 20 ms; travel time within 2 %, energy within 5 %, the
same signal windows; every fault: 0 red-light violations, 0 collisions, no comfort exceedance
outside emergencies, no process left.

``--clock lockstep`` (each step waits for its actuation; at most x50): the same draws, for the
equivalence with the deterministic loop on the same planner and ACC settings: travel time within
one step, energy within 1 %, the same windows, 0 deadline misses (the timing figures are then the
chain's response, not a real-time claim); writes ``benchmarks/results/sil-lockstep.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from ecoacc import __version__
from ecoacc.config.scenario import load_scenario, scenario_from_mapping
from ecoacc.reliability.campaign import campaign_specs
from ecoacc.sil.equivalence import compare_episodes, deterministic_reference
from ecoacc.sil.launcher import SilOptions, run_sil

sys.path.insert(0, str(Path(__file__).resolve().parent))
from calibration import calibrate  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
FAULTS_TIMED = ("kill:planner", "kill:acc", "restart:planner", "bus-off")
FAULTS_WHOLE = ("delay:spat=150ms", "drop:radar=30%")


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z"
    except OSError:
        return True


def _cpu_times() -> tuple[float, float]:
    """(steal, total) jiffies of all CPUs so far (Linux; zeros elsewhere)."""
    try:
        f = [float(x) for x in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    except (OSError, ValueError):
        return 0.0, 0.0
    return (f[7] if len(f) > 7 else 0.0), sum(f[:8])


CLOCK = {"clock": "realtime"}  # main() sets it from --clock
LOCKSTEP_SCALE = 50.0


def trip(name: str, sc, *, traffic: str, controller: str, seed: int, scale: float, env_options=None,
         max_time_s=None, faults=(), reference=None) -> dict:
    # the host's speed just before the trip (benchmarks/calibration.py): this shared VM drifts by
    # up to 3x between periods, and every timing figure of a real-time trip moves with it
    cal = calibrate()["calibration_ms"]
    t0 = time.perf_counter()
    steal0, total0 = _cpu_times()
    clock = CLOCK["clock"]
    if clock == "lockstep":
        scale = LOCKSTEP_SCALE
    res = run_sil(sc, SilOptions(controller=controller, traffic=traffic, seed=seed, time_scale=scale, clock=clock,
                                 faults=tuple(faults), env_options=env_options, max_time_s=max_time_s))
    row = {"name": name, "traffic": traffic, "controller": controller, "seed": seed, "time_scale": scale,
           "clock": clock, "faults": list(faults), "ok": res.ok, "message": res.message,
           "wall_s": time.perf_counter() - t0, "calibration_ms": cal}
    steal1, total1 = _cpu_times()
    # the hypervisor's share of the CPUs during the trip: a noisy host shows here, not in the code
    row["cpu_steal_pct"] = 100.0 * (steal1 - steal0) / (total1 - total0) if total1 > total0 else None
    sil = res.sil
    row.update(outcome=sil.get("outcome"), deadline_misses=sil.get("deadline_misses"),
               jitter_p99_ms=(sil.get("acc_period_jitter_ms") or {}).get("p99"),
               jitter_max_ms=(sil.get("acc_period_jitter_ms") or {}).get("max"),
               latency_p99_ms=(sil.get("spat_to_command_ms") or {}).get("p99"),
               latency_max_ms=(sil.get("spat_to_command_ms") or {}).get("max"),
               dropped=sil.get("dropped_messages"), degradation=sil.get("degradation"),
               orphans=sum(not _gone(p) for rec in sil.get("nodes", {}).values() for p in rec["pids"]))
    if res.episode is not None:
        s = res.episode.summary
        comfort = (res.episode.evaluation.comfort or {}) if res.episode.evaluation is not None else {}
        colls = list(res.episode.evaluation.collisions) if res.episode.evaluation is not None else []
        row.update(red=s.red_light_violations, collisions=s.collisions, completed=s.completed,
                   avoidable_collisions=sum(bool(c.get("avoidable", True)) for c in colls),
                   comfort_exceedance=bool(comfort.get("comfort_exceedance", False)))
        if reference is not None:
            row["equivalence"] = compare_episodes(res.episode, reference, sc)
            row["equivalence"]["time_diff_s"] = (row["equivalence"]["travel_time_s"]
                                                 - row["equivalence"]["reference_travel_time_s"])
            row["reference_collisions"] = reference.summary.collisions
    print(f"  {name:<28} {traffic:<7} x{scale:g} {row['outcome']!s:<10} cal {cal:.1f} ms steal "
          f"{row['cpu_steal_pct'] or 0:.0f} % "
          f"misses {row['deadline_misses']} "
          f"jitter p99 {row['jitter_p99_ms'] or float('nan'):.1f} ms, latency p99 "
          f"{row['latency_p99_ms'] or float('nan'):.1f} ms"
          + (f", time {100 * row['equivalence']['time_rel']:+.2f} %, energy "
             f"{100 * row['equivalence']['energy_rel']:+.2f} %, windows "
             f"{'same' if row['equivalence']['same_windows'] else 'DIFFER'}" if "equivalence" in row else "")
          + (f" [{', '.join(faults)}]" if faults else ""), file=sys.stderr, flush=True)
    return row


def _dist(xs) -> dict:
    a = np.asarray([x for x in xs if x is not None], dtype=float)
    if not a.size:
        return {"n": 0}
    return {"n": int(a.size), "median": float(np.median(a)), "p90": float(np.percentile(a, 90)),
            "max": float(a.max())}


def summarise(rows: list[dict]) -> dict:
    out = {}
    for part in ("builtin", "sumo"):
        rs = [r for r in rows if r["part"] == part]
        eq = [r["equivalence"] for r in rs if "equivalence" in r]
        out[part] = {
            "trips": len(rs), "failed": sum(not r["ok"] for r in rs),
            "cpu_steal_pct": _dist(r.get("cpu_steal_pct") for r in rs),
            "calibration_ms": _dist(r.get("calibration_ms") for r in rs),
            "jitter_p99_ms": _dist(r["jitter_p99_ms"] for r in rs),
            "deadline_misses": _dist(r["deadline_misses"] for r in rs),
            "latency_p99_ms": _dist(r["latency_p99_ms"] for r in rs),
            "abs_time_rel_pct": _dist(100 * abs(e["time_rel"]) for e in eq),
            "abs_energy_rel_pct": _dist(100 * abs(e["energy_rel"]) for e in eq),
            "abs_time_diff_s": _dist(abs(e["time_diff_s"]) for e in eq),
            "same_windows": sum(e["same_windows"] for e in eq), "compared": len(eq),
            "red": sum(r.get("red", 0) or 0 for r in rs), "collisions": sum(r.get("collisions", 0) or 0 for r in rs),
            "avoidable_collisions": sum(r.get("avoidable_collisions", 0) or 0 for r in rs),
            "reference_collisions": sum(r.get("reference_collisions", 0) or 0 for r in rs),
        }
        d = out[part]
        if CLOCK["clock"] == "lockstep":
            d["meets"] = {
                "zero_deadline_misses": d["deadline_misses"].get("max", 1e9) == 0,
                "time_within_one_step": d["abs_time_diff_s"].get("max", 1e9) <= 0.2 + 1e-9,
                "energy_within_1pct": d["abs_energy_rel_pct"].get("max", 1e9) <= 1.0,
                "same_windows": d["same_windows"] == d["compared"],
            }
            continue
        d["meets"] = {
            "jitter_p99_le_5ms": d["jitter_p99_ms"].get("max", 1e9) <= 5.0,
            "zero_deadline_misses": d["deadline_misses"].get("max", 1e9) == 0,
            "latency_p99_le_20ms": d["latency_p99_ms"].get("max", 1e9) <= 20.0,
            "time_within_2pct": d["abs_time_rel_pct"].get("max", 1e9) <= 2.0,
            "energy_within_5pct": d["abs_energy_rel_pct"].get("max", 1e9) <= 5.0,
            "same_windows": d["same_windows"] == d["compared"],
        }
    fr = [r for r in rows if r["part"] == "faults"]
    by_fault: dict[str, dict] = {}
    for r in fr:
        k = r["faults"][0].split("@")[0]
        f = by_fault.setdefault(k, {"trips": 0, "failed": 0, "red": 0, "collisions": 0, "comfort_exceedance": 0,
                                    "orphans": 0, "outcomes": {}})
        f["trips"] += 1
        f["failed"] += int(not r["ok"])
        f["red"] += r.get("red", 0) or 0
        f["collisions"] += r.get("collisions", 0) or 0
        f["avoidable_collisions"] = f.get("avoidable_collisions", 0) + (r.get("avoidable_collisions", 0) or 0)
        f["comfort_exceedance"] += int(bool(r.get("comfort_exceedance")))
        f["orphans"] += r["orphans"]
        f["outcomes"][r["outcome"]] = f["outcomes"].get(r["outcome"], 0) + 1
    out["faults"] = by_fault
    out["faults_meet"] = all(f["red"] == 0 and f["collisions"] == 0 and f["orphans"] == 0 and f["failed"] == 0
                             and f["comfort_exceedance"] == 0 for f in by_fault.values())
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=8, help="random builtin corridors")
    ap.add_argument("--sumo-count", type=int, default=4, help="random SUMO corridors")
    ap.add_argument("--fault-count", type=int, default=2, help="random corridors per fault")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--quick", action="store_true", help="1 corridor of each kind, faults on 1")
    ap.add_argument("--clock", choices=("realtime", "lockstep"), default="realtime",
                    help="the trips' clock (lockstep: equivalence at up to x50, see above)")
    ap.add_argument("--out", default=None, help="default benchmarks/results/sil.json (sil-lockstep.json)")
    args = ap.parse_args()
    CLOCK["clock"] = args.clock
    if args.out is None:
        args.out = str(RESULTS / ("sil.json" if args.clock == "realtime" else "sil-lockstep.json"))
    if args.quick:
        args.count = args.sumo_count = args.fault_count = 1
    base = load_scenario("arcadia")
    rows: list[dict] = []
    t0 = time.perf_counter()

    def add(part: str, row: dict) -> None:
        row["part"] = part
        rows.append(row)

    def drawn(spec: dict):
        return scenario_from_mapping(tomllib.loads(spec["scenario_toml"]))

    print("builtin x10", file=sys.stderr)
    ref = deterministic_reference(base, controller="eco-acc", traffic="builtin", seed=0)
    add("builtin", trip("arcadia", base, traffic="builtin", controller="eco-acc", seed=0, scale=10.0, reference=ref))
    specs = campaign_specs(base, runs=max(args.count, args.fault_count), seed=args.seed, traffic="builtin")
    for spec in specs[:args.count]:
        sc = drawn(spec)
        kw = dict(traffic="builtin", controller=spec["controller"], seed=spec["seed"],
                  env_options=spec["env_options"], max_time_s=spec["max_time_s"])
        ref = deterministic_reference(sc, **kw)
        add("builtin", trip(f"random {spec['key']}", sc, scale=10.0, reference=ref, **kw))
    print("sumo x5", file=sys.stderr)
    ref = deterministic_reference(base, controller="eco-acc", traffic="sumo", seed=0)
    add("sumo", trip("arcadia", base, traffic="sumo", controller="eco-acc", seed=0, scale=5.0, reference=ref))
    for spec in campaign_specs(base, runs=args.sumo_count, seed=args.seed, traffic="sumo"):
        sc = drawn(spec)
        kw = dict(traffic="sumo", controller=spec["controller"], seed=spec["seed"],
                  env_options=spec["env_options"], max_time_s=spec["max_time_s"])
        ref = deterministic_reference(sc, **kw)
        add("sumo", trip(f"random {spec['key']} ({spec['env_options']['signals']})", sc, scale=5.0,
                         reference=ref, **kw))
    print("faults x10", file=sys.stderr)
    rng = np.random.default_rng(args.seed)
    for spec in specs[:args.fault_count]:
        sc = drawn(spec)
        kw = dict(traffic="builtin", controller="eco-acc", seed=spec["seed"], env_options=spec["env_options"],
                  max_time_s=spec["max_time_s"])
        ref = deterministic_reference(sc, **kw)
        for f in FAULTS_TIMED + FAULTS_WHOLE:
            at_s = round(float(rng.uniform(0.2, 0.7)) * ref.summary.travel_time_s, 1)
            spec_f = f if f in FAULTS_WHOLE else f"{f}@{at_s}"
            add("faults", trip(f"random {spec['key']}", sc, scale=10.0, faults=(spec_f,), **kw))
    summary = summarise(rows)
    out = {"benchmark": "sil", "ecoacc_version": __version__,
           "options": {"count": args.count, "sumo_count": args.sumo_count, "fault_count": args.fault_count,
                       "seed": args.seed, "clock": args.clock, "scenario_base": "arcadia"},
           "machine": {"platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count()},
           "wall_s": time.perf_counter() - t0, "summary": summary, "rows": rows}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(args.out).with_suffix(".tmp")
    tmp.write_text(json.dumps(out, indent=1, default=str))
    os.replace(tmp, args.out)
    print(json.dumps(summary, indent=1))
    print(f"wrote {args.out} ({out['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
