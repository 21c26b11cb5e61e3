"""ECO-ACC against ACC-only on corridors drawn from the whole scenario schema: how often the
plan is infeasible, how often its terminal speed is relaxed, and what each trip saves.

    .venv/bin/python benchmarks/bench_drawn_trips.py [--runs 40] [--seed 11] [--workers N]

Each run is a reliability-campaign draw (``ecoacc campaign --traffic builtin``: 1-4 signals,
fixed-time, adaptive and stretch signals, limits, zones, grades, initial speed, traffic
density, cut-ins) driven without its faults by both controllers, same seed and traffic.
Prints, and writes ``benchmarks/results/drawn_trips.json`` with every row: the trips with
infeasible plan steps (the cruise fallback) and their share of all steps, the trips with
relaxed-terminal plans, the distribution of ECO-ACC's energy change (at equal final speed)
and time change against ACC-only with the worst case, and the red-light violations and
collisions (and those of them the ground-truth evaluator finds avoidable).
"""

from __future__ import annotations

import argparse
import sys
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from calibration import machine, write_result

CONTROLLERS = ("eco-acc", "acc-only")


def one(spec: dict) -> dict:
    from ecoacc.config.scenario import scenario_from_mapping
    from ecoacc.sil.equivalence import deterministic_reference

    sc = scenario_from_mapping(tomllib.loads(spec["scenario_toml"]))
    row: dict = {"key": spec["key"], "seed": spec["seed"], "env_options": spec["env_options"],
                 "length_m": sc.road.length_m, "signals": len(sc.signals), "speed_zones": len(sc.road.speed_zones),
                 "grade": sc.road.grade is not None}
    for c in CONTROLLERS:
        res = deterministic_reference(sc, controller=c, traffic="builtin", seed=spec["seed"],
                                      env_options=spec["env_options"], max_time_s=spec["max_time_s"])
        s = res.summary
        row[c] = {"completed": bool(s.completed), "travel_time_s": float(s.travel_time_s),
                  "energy_kwh": float(s.wheel_energy_kwh_at_equal_final_speed), "steps": int(s.steps),
                  "infeasible_steps": int(s.planner_infeasible_steps),
                  "relaxed_terminal_plans": int(s.planner_relaxed_terminal_plans),
                  "planner_solves": int(s.planner_solves), "red_light_violations": int(s.red_light_violations),
                  "collisions": int(s.collisions),
                  "collisions_avoidable": int(sum(bool(x["avoidable"]) for x in res.evaluation.collisions))}
    e, a = row["eco-acc"], row["acc-only"]
    row["energy_change_pct"] = 100.0 * (e["energy_kwh"] / a["energy_kwh"] - 1.0) if a["energy_kwh"] > 0 else None
    row["time_change_pct"] = 100.0 * (e["travel_time_s"] / a["travel_time_s"] - 1.0)
    return row


def dist(x: list[float]) -> dict:
    a = np.asarray([v for v in x if v is not None], dtype=float)
    return {"n": int(len(a)), "median": float(np.median(a)), "p10": float(np.percentile(a, 10)),
            "p90": float(np.percentile(a, 90)), "min": float(a.min()), "max": float(a.max())}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--scenario", default="arcadia")
    args = ap.parse_args()
    from ecoacc.config.scenario import load_scenario
    from ecoacc.reliability.campaign import campaign_specs

    specs = campaign_specs(load_scenario(args.scenario), runs=args.runs, seed=args.seed, traffic="builtin")
    t0 = time.perf_counter()
    rows = []
    with ProcessPoolExecutor(args.workers) as ex:
        for row in ex.map(one, specs):
            rows.append(row)
            print(f"[{len(rows)}/{len(specs)}] {row['key']} energy {row['energy_change_pct']:+.1f} % "
                  f"time {row['time_change_pct']:+.1f} % infeasible {row['eco-acc']['infeasible_steps']} "
                  f"relaxed {row['eco-acc']['relaxed_terminal_plans']}", file=sys.stderr, flush=True)
    eco = [r["eco-acc"] for r in rows]
    worst = max(rows, key=lambda r: r["energy_change_pct"] if r["energy_change_pct"] is not None else -1e9)
    summary = {
        "runs": len(rows),
        "completed": {c: sum(r[c]["completed"] for r in rows) for c in CONTROLLERS},
        "trips_with_infeasible_steps": sum(e["infeasible_steps"] > 0 for e in eco),
        "infeasible_step_share_pct": 100.0 * sum(e["infeasible_steps"] for e in eco)
        / max(sum(e["steps"] for e in eco), 1),
        "trips_mostly_on_the_cruise_fallback": sum(e["infeasible_steps"] > 0.5 * e["steps"] for e in eco),
        "trips_with_relaxed_terminal_plans": sum(e["relaxed_terminal_plans"] > 0 for e in eco),
        "energy_change_pct": dist([r["energy_change_pct"] for r in rows]),
        "time_change_pct": dist([r["time_change_pct"] for r in rows]),
        "worst_energy": {"key": worst["key"], "energy_change_pct": worst["energy_change_pct"],
                         "time_change_pct": worst["time_change_pct"]},
        "red_light_violations": {c: sum(r[c]["red_light_violations"] for r in rows) for c in CONTROLLERS},
        "collisions": {c: sum(r[c]["collisions"] for r in rows) for c in CONTROLLERS},
        "collisions_avoidable": {c: sum(r[c]["collisions_avoidable"] for r in rows) for c in CONTROLLERS},
    }
    write_result("drawn_trips.json", {"options": vars(args), "machine": machine(),
                                      "wall_s": time.perf_counter() - t0, "summary": summary, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
