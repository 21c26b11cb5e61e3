"""Why the slowest draws of a paired campaign are slow: ECO-ACC again with one thing changed.

Reads a paired campaign folder (``ecoacc campaign ... --paired --out DIR``), takes the ``--count``
draws where ECO-ACC's trip is longest against ACC-only's (``--signals fixed|actuated|all``),
regenerates each draw's ECO-ACC run from the campaign's base scenario and seed (checked against
the recorded run's seed) and runs it again with the chance constraint's reliability set to
``--reliability`` and, separately, with every fault off. Prints per draw the travel-time and
energy change against the recorded ACC-only run, and writes ``benchmarks/results/slow_draws.json``.

    python benchmarks/bench_slow_draws.py --campaign DIR [--scenario arcadia_sumo] [--count 20]
        [--signals fixed] [--reliability 0]

A draw whose time gap closes with ``--reliability 0`` is held back by the chance constraint (the
learned queue delays' quantile); one whose gap closes with the faults off, by its faults.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
import tomllib
from pathlib import Path

from calibration import machine, write_result

from ecoacc.config.scenario import load_scenario, scenario_from_mapping, scenario_to_toml
from ecoacc.reliability.campaign import campaign_run, campaign_specs
from ecoacc.reliability.faults import FaultSpec


def _records(folder: Path) -> dict[tuple[int, str], dict]:
    out = {}
    for f in sorted((folder / "runs").glob("*.json")):
        rec = json.loads(f.read_text("utf-8"))
        if rec.get("paired") and rec.get("status") == "ok":
            out[(int(rec["index"]), rec["controller"])] = rec
    return out


def _pct(a: float, b: float) -> float:
    return 100.0 * (a / b - 1.0)


def _change(rec: dict, acc: dict) -> tuple[float, float]:
    s, a = rec["summary"], acc["summary"]
    return (_pct(s["travel_time_s"], a["travel_time_s"]),
            _pct(s["wheel_energy_kwh_at_equal_final_speed"], a["wheel_energy_kwh_at_equal_final_speed"]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--campaign", type=Path, required=True, help="a paired campaign's --out folder")
    ap.add_argument("--scenario", default="arcadia_sumo", help="the campaign's base scenario")
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--signals", choices=("fixed", "actuated", "all"), default="fixed")
    ap.add_argument("--reliability", type=float, default=0.0)
    args = ap.parse_args(argv)
    if not (args.campaign / "campaign.json").is_file():
        raise SystemExit(f"--campaign: got {args.campaign}; allowed: the --out folder of a finished "
                         "`ecoacc campaign ... --paired` (with campaign.json and runs/)")
    if not 0.0 <= args.reliability <= 1.0:
        raise SystemExit(f"--reliability: got {args.reliability}; allowed: a number in [0, 1]")
    if args.count < 1:
        raise SystemExit(f"--count: got {args.count}; allowed: an integer >= 1")
    summary = json.loads((args.campaign / "campaign.json").read_text("utf-8"))
    recs = _records(args.campaign)
    if not recs:
        raise SystemExit(f"--campaign: got {args.campaign}; allowed: a paired campaign (--paired): "
                         "its runs/ has no paired record")
    draws = sorted({i for i, c in recs if c == "eco-acc" and (i, "acc-only") in recs})
    if args.signals != "all":
        draws = [i for i in draws if recs[(i, "eco-acc")].get("signal_control") == args.signals]
    slow = sorted(draws, key=lambda i: -_change(recs[(i, "eco-acc")], recs[(i, "acc-only")])[0])[: args.count]
    base = load_scenario(args.scenario)
    specs = {s["index"]: s for s in campaign_specs(base, runs=int(summary["requested_runs"]), seed=int(summary["seed"]),
                                                    traffic=summary["traffic"], paired=True)
             if s["controller"] == "eco-acc" and s["index"] in slow}
    t0 = time.perf_counter()
    rows = []
    for i in slow:
        spec, eco, acc = specs[i], recs[(i, "eco-acc")], recs[(i, "acc-only")]
        if spec["seed"] != eco["seed"]:
            raise SystemExit(f"draw {i}: the regenerated run's seed {spec['seed']} is not the recorded "
                             f"{eco['seed']}: pass the campaign's --scenario")
        sc = scenario_from_mapping(tomllib.loads(spec["scenario_toml"]))
        eta = {**spec, "scenario_toml": scenario_to_toml(sc.with_eco(reliability=args.reliability))}
        calm = {**spec, "faults": FaultSpec().to_dict(), "fault_families": []}
        row = {"draw": i, "faults": eco["fault_families"], "recorded": _change(eco, acc)}
        for name, variant in (("reliability", eta), ("no_faults", calm)):
            rec = campaign_run(variant)
            row[name] = _change(rec, acc) if rec["status"] == "ok" else None
            counts = {k: rec.get("summary", {}).get(k) for k in ("red_light_violations", "collisions")}
            row[f"{name}_outcome"] = {"status": rec["status"], "failed": rec["failed"], "reasons": rec["reasons"],
                                      **counts}
        rows.append(row)
        cells = "".join(f"   {n} " + (f"{row[n][0]:+6.1f} / {row[n][1]:+6.1f} %" if row[n] else "error")
                        for n in ("recorded", "reliability", "no_faults"))
        print(f"draw {i:3d}, time / energy vs ACC-only:{cells}", flush=True)

    def med(name: str, k: int) -> float:
        v = [r[name][k] for r in rows if r[name] is not None]
        return statistics.median(v) if v else math.nan

    table = {n: {"time_change_median_pct": med(n, 0), "energy_change_median_pct": med(n, 1)}
             for n in ("recorded", "reliability", "no_faults")}
    for n in ("reliability", "no_faults"):
        outs = [r[f"{n}_outcome"] for r in rows]
        table[n]["failed_runs"] = sum(bool(o["failed"]) for o in outs)
        table[n]["red_light_violations"] = sum(o["red_light_violations"] or 0 for o in outs)
        table[n]["collisions"] = sum(o["collisions"] or 0 for o in outs)
    for n, v in table.items():
        print(f"{n:12s} median time change {v['time_change_median_pct']:+.1f} %, "
              f"energy {v['energy_change_median_pct']:+.1f} %")
    write_result("slow_draws.json", {"options": {k: str(v) for k, v in vars(args).items()}, "machine": machine(),
                                     "wall_s": time.perf_counter() - t0, "summary": table, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
