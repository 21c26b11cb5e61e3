"""SUMO's actuated programs beyond the home corridor ([v2i]): ECO-ACC against ACC-only and GLOSA.

Run: ``python benchmarks/bench_sumo_actuated.py [--corridors 12] [--seed 5] [--workers 2]``.
Each corridor is drawn as the SUMO fault campaign draws one
(:func:`ecoacc.reliability.draws.random_sumo_corridor` on ``arcadia_sumo``: half on the Live Oak
road with random timings and offsets, half on a drawn road of 1-4 signals with its own network,
limits, zones and grades), every signal then run by SUMO's actuated programs, at the default
demand, no faults. ECO-ACC (planning each signal on its live SPaT and the history learned from
SUMO, learned once per corridor), ACC-only and SUMO's GLOSA each drive it once with the same
seed. Per corridor: saving = 1 - E(ECO-ACC) / E(other) (wheel energy at equal final speed),
time change = T(ECO-ACC) / T(other) - 1. Prints the distributions (median, p10/p90, worst) and
writes ``benchmarks/results/sumo_actuated.json`` (every trip, the summary, the machine, the options).

Targets ([v2i], the shipped corridor's, measured here beyond it): ECO-ACC >= 25 % less energy
than ACC-only at <= +5 % time, less energy than GLOSA at <= GLOSA's time + 3 %; 0 red-light
violations, 0 collisions.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time

import numpy as np
from calibration import RESULTS, machine

from ecoacc import __version__
from ecoacc.config.scenario import load_scenario, scenario_to_toml
from ecoacc.reliability.draws import random_sumo_corridor

CONTROLLERS = ("eco-acc", "acc-only", "glosa")


def corridor(seed: int, k: int):
    rng = np.random.default_rng(np.random.SeedSequence([seed, k]))
    sc, _, _ = random_sumo_corridor(load_scenario("arcadia_sumo"), rng)
    return sc.replace(name=f"sumo-actuated-{k}").with_signal_control("actuated"), int(rng.integers(0, 2**31 - 1))


def evaluate(args: tuple[int, int]) -> dict:
    from ecoacc.experiments.runs import run_one

    seed, k = args
    sc, run_seed = corridor(seed, k)
    rec = {"corridor": k, "seed": run_seed, "length_m": sc.road.length_m, "signals": len(sc.signals),
           "speed_limit_mps": sc.road.speed_limit_mps, "scenario_toml": scenario_to_toml(sc)}
    for c in CONTROLLERS:
        s = run_one(sc, controller=c, traffic="sumo", seed=run_seed, fuel=False).summary
        rec[c] = {"energy_kwh": s.wheel_energy_kwh_at_equal_final_speed, "travel_time_s": s.travel_time_s,
                  "completed": bool(s.completed), "red_light_violations": s.red_light_violations,
                  "collisions": s.collisions, "stops": s.stops}
    row = {x: rec[x] for x in ("corridor", "length_m", "signals", *CONTROLLERS)}
    print(json.dumps(row), file=sys.stderr, flush=True)
    return rec


def dist(x) -> dict:
    x = np.asarray(x, dtype=float)
    return {"median": float(np.median(x)), "p10": float(np.percentile(x, 10)), "p90": float(np.percentile(x, 90)),
            "min": float(x.min()), "max": float(x.max()), "mean": float(x.mean())}


def summarise(recs: list[dict]) -> dict:
    out = {}
    for other in ("acc-only", "glosa"):
        sav = [100.0 * (1.0 - r["eco-acc"]["energy_kwh"] / r[other]["energy_kwh"]) for r in recs]
        dt = [100.0 * (r["eco-acc"]["travel_time_s"] / r[other]["travel_time_s"] - 1.0) for r in recs]
        out[f"vs_{other}"] = {"saving_pct": dist(sav), "time_change_pct": dist(dt)}
    trips = [r[c] for r in recs for c in CONTROLLERS]
    out["red_light_violations"] = int(sum(t["red_light_violations"] for t in trips))
    out["collisions"] = int(sum(t["collisions"] for t in trips))
    out["not_completed"] = int(sum(not t["completed"] for t in trips))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--corridors", type=int, default=12)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    t0 = time.perf_counter()
    jobs = [(args.seed, k) for k in range(args.corridors)]
    with mp.get_context("spawn").Pool(args.workers, maxtasksperchild=1) as pool:  # one SUMO per process
        recs = sorted(pool.map(evaluate, jobs, chunksize=1), key=lambda r: r["corridor"])
    summary = summarise(recs)
    doc = {"summary": summary, "corridors": recs, "options": vars(args), "ecoacc": __version__,
           "wall_s": time.perf_counter() - t0, "machine": machine()}
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "sumo_actuated.json").write_text(json.dumps(doc, indent=1), "utf-8")  # not printed: long
    for other in ("acc-only", "glosa"):
        s = summary[f"vs_{other}"]
        sv, dt = s["saving_pct"], s["time_change_pct"]
        print(f"ECO-ACC vs {other}: energy saving median {sv['median']:.1f} % "
              f"[p10 {sv['p10']:.1f}, worst {sv['min']:.1f}]; time change median {dt['median']:+.1f} %, "
              f"mean {dt['mean']:+.1f} %, p90 {dt['p90']:+.1f} %, worst {dt['max']:+.1f} %")
    print(f"red {summary['red_light_violations']}, collisions {summary['collisions']}, "
          f"not completed {summary['not_completed']}; {doc['wall_s']:.0f} s ({len(recs)} corridors)")


if __name__ == "__main__":
    main()
