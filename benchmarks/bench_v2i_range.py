"""Radio range ([v2i]): how much of ECO-ACC's saving survives SPaT heard only within M metres.

Run: ``python benchmarks/bench_v2i_range.py [--ranges 500 300 200 100] [--seeds 3]
[--corridors 10] [--seed 7]``. For each case ECO-ACC is driven with every range and with
unlimited range (``[v2i] range_m`` unset), and ACC-only once (it does not use SPaT), on the same
seed; the saving is wheel energy at equal final speed against ACC-only. Cases:

- ``arcadia`` (fixed-time, the paper's corridor) without traffic and with built-in traffic
  (``--seeds`` seeds);
- ``arcadia-adaptive``: arcadia with every signal adaptive (red extensions 0 / 5 / 10 s with
  probability 0.5 / 0.3 / 0.2, the paper's fixed-cycle model), without traffic, ``--seeds`` seeds
  (the seed draws the extensions);
- ``--corridors`` random corridors (:func:`ecoacc.experiments.corridors.random_fixed_corridor`,
  seed ``--seed``) made adaptive the same way, without traffic, seed 0;
- with ``--cases actuated`` (default: both families): ``arcadia-actuated``, every signal of
  arcadia fully actuated in the built-in environment with built-in traffic, and
  ``arcadia-sumo-actuated``, SUMO's actuated programs in SUMO traffic, where SUMO's GLOSA is swept
  over the same ranges as ECO-ACC (its device's range is the scenario's ``range_m``) and its loss
  is measured against its own unlimited range (``--seeds`` seeds each). Beyond the range the
  planner plans an actuated signal on its timing sheet and re-plans on its live SPaT once in range.

Prints, per range, the loss of saving against unlimited range (percentage points: median, worst)
and the travel-time change, with the red-light and collision counts, and writes
``benchmarks/results/v2i_range.json`` (every row, the summary, the machine, the options; with
one family of ``--cases``, ``v2i_range_fixed.json`` or ``v2i_range_actuated.json``).

Run: ``... --cases actuated --seeds 3`` for the actuated cases alone.

Target ([v2i]): range 300 m loses <= 5 points of saving against unlimited range on fixed-time
arcadia; 0 red-light violations, 0 collisions everywhere.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from ecoacc import __version__
from ecoacc.config.scenario import Pmf, V2iConfig, load_scenario
from ecoacc.experiments.corridors import random_fixed_corridor
from ecoacc.experiments.runs import run_one

RESULTS = Path(__file__).resolve().parent / "results"
EXTENSIONS = Pmf(values=(0.0, 5.0, 10.0), probs=(0.5, 0.3, 0.2))  # [s] red extensions of the adaptive cases


def adaptive(sc, name):
    """``sc`` with every signal adaptive (``EXTENSIONS``); signals whose green cannot hold the
    worst queue delay plus extension keep fixed time."""
    sigs = []
    for s in sc.signals:
        try:
            sigs.append(dataclasses.replace(s, adaptive=True, red_extension_s=EXTENSIONS))
        except ValueError:
            sigs.append(s)
    return sc.replace(signals=tuple(sigs), name=name)


def case_rows(case, sc, traffic, seed, ranges, controllers=("eco-acc",)):
    base = run_one(sc, controller="acc-only", traffic=traffic, seed=seed).summary
    e_base = base.wheel_energy_kwh_at_equal_final_speed
    rows = []
    for controller in controllers:
        rows += _range_rows(case, sc, traffic, seed, ranges, controller, base, e_base)
    return rows


def _range_rows(case, sc, traffic, seed, ranges, controller, base, e_base):
    rows = []
    for rng in (None, *ranges):
        s = run_one(sc.replace(v2i=V2iConfig(range_m=rng)), controller=controller, traffic=traffic, seed=seed).summary
        rows.append({"case": case, "controller": controller, "traffic": traffic, "seed": seed, "range_m": rng,
                     "saving": 1.0 - s.wheel_energy_kwh_at_equal_final_speed / e_base,
                     "travel_time_s": s.travel_time_s, "acc_only_travel_time_s": base.travel_time_s,
                     "red_light_violations": s.red_light_violations, "collisions": s.collisions,
                     "completed": s.completed})
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def summarise(rows, ranges):
    out = {}
    for rng in ranges:
        loss, dt = [], []
        for r in rows:
            if r["range_m"] != rng:
                continue
            key = lambda x: (x["case"], x.get("controller", "eco-acc"), x["traffic"], x["seed"])  # noqa: E731
            full = next(x for x in rows if x["range_m"] is None and key(x) == key(r))
            loss.append(100.0 * (full["saving"] - r["saving"]))
            dt.append(100.0 * (r["travel_time_s"] / full["travel_time_s"] - 1.0))
        out[str(rng)] = {"runs": len(loss), "saving_loss_points": {"median": float(np.median(loss)),
                                                                   "worst": float(np.max(loss))},
                         "time_change_pct_vs_unlimited": {"median": float(np.median(dt)), "worst": float(np.max(dt))}}
    out["red_light_violations"] = int(sum(r["red_light_violations"] for r in rows))
    out["collisions"] = int(sum(r["collisions"] for r in rows))
    out["not_completed"] = int(sum(not r["completed"] for r in rows))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ranges", type=float, nargs="+", default=[500.0, 300.0, 200.0, 100.0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--corridors", type=int, default=10)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--cases", nargs="+", choices=("fixed", "actuated"), default=["fixed", "actuated"])
    args = ap.parse_args()
    t0 = time.perf_counter()
    arcadia = load_scenario("arcadia")
    rows = []
    if "fixed" in args.cases:
        rows += case_rows("arcadia", arcadia, "none", 0, args.ranges)
        for seed in range(args.seeds):
            rows += case_rows("arcadia", arcadia, "builtin", seed, args.ranges)
            rows += case_rows("arcadia-adaptive", adaptive(arcadia, "arcadia-adaptive"), "none", seed, args.ranges)
        rng = np.random.default_rng(args.seed)
        for k in range(args.corridors):
            sc = adaptive(random_fixed_corridor(arcadia, rng, k), f"corridor-{k}")
            rows += case_rows(sc.name, sc, "none", 0, args.ranges)
    if "actuated" in args.cases:
        actuated = arcadia.with_signal_control("actuated")
        for seed in range(args.seeds):
            rows += case_rows("arcadia-actuated", actuated, "builtin", seed, args.ranges)
            rows += case_rows("arcadia-sumo-actuated", actuated, "sumo", seed, args.ranges, ("eco-acc", "glosa"))
    by_case = {}
    for name in ("arcadia/none", "arcadia/builtin", "arcadia-adaptive/none", "corridors/none",
                 "arcadia-actuated/builtin", "arcadia-sumo-actuated/sumo", "arcadia-sumo-actuated/sumo/glosa"):
        case, traffic, *who = name.split("/")
        controller = who[0] if who else "eco-acc"
        sel = [r for r in rows if r["traffic"] == traffic and r.get("controller", "eco-acc") == controller and
               (r["case"].startswith("corridor-") if case == "corridors" else r["case"] == case)]
        if sel:
            by_case[name] = summarise(sel, args.ranges)
    doc = {"summary": by_case, "all": summarise(rows, args.ranges), "rows": rows,
           "options": vars(args), "ecoacc": __version__, "wall_s": time.perf_counter() - t0,
           "machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "python": sys.version.split()[0]}}
    RESULTS.mkdir(exist_ok=True)
    name = "v2i_range.json" if set(args.cases) == {"fixed", "actuated"} else f"v2i_range_{args.cases[0]}.json"
    (RESULTS / name).write_text(json.dumps(doc, indent=1), "utf-8")
    for name, s in by_case.items():
        print(name)
        for rng in args.ranges:
            x = s[str(rng)]
            loss, dt = x["saving_loss_points"], x["time_change_pct_vs_unlimited"]
            print(f"  {rng:6.0f} m: saving lost {loss['median']:+.2f} points median, {loss['worst']:+.2f} worst; "
                  f"time {dt['median']:+.2f} % median, {dt['worst']:+.2f} % worst ({x['runs']} runs)")
        print(f"  red {s['red_light_violations']}, collisions {s['collisions']}, not completed {s['not_completed']}")


if __name__ == "__main__":
    main()
