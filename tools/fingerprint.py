"""Determinism fingerprint: hashes of what the code computes, to prove a change changes nothing.

    .venv/bin/python tools/fingerprint.py [--what specs,plan,runs,campaign,sumo] [--out FILE]
                                          [--compare FILE]

Run it before and after a refactoring that must not change any result: every hash must be
equal. What is hashed (SHA-256 of canonical JSON, first 16 hex digits):

- ``specs``: the campaign specifications of seed 2019 (2,000 built-in runs on ``arcadia``, 300 on
  ``arcadia_sumo``, 200 SUMO runs), i.e. the scenario draws and faults of every run;
- ``plan``: the eco-driving plan of ``arcadia`` from rest (trajectory, cost, energy);
- ``runs``: closed-loop trips on ``arcadia`` (eco-acc, acc-only, eco-offline; built-in traffic
  seeds 0 and 1, no traffic seed 0): ``trace.csv`` and ``summary.json``;
- ``campaign``: the records of the first 40 built-in campaign runs of seed 2019 (faults
  included), each and all together;
- ``sumo``: SUMO trips (eco-acc, acc-only, GLOSA, seed 0) and the first 3 SUMO campaign runs
  (needs libsumo).

Fields that measure the computer (wall and solve times) or name the package version are left
out. ``--compare FILE`` prints the keys whose hash differs from an earlier ``--out FILE`` and
exits 1 if any does.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

WHAT = ("specs", "plan", "runs", "campaign", "sumo")
TIMING_KEYS = ("wall_time_s", "mpc_solve_ms", "planner_solve_ms", "deadline_misses", "elapsed_s",
               "ecoacc_version", "schema_version")
CAMPAIGN_SEED = 2019


def _hash(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _strip(d):
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k not in TIMING_KEYS}
    if isinstance(d, list):
        return [_strip(x) for x in d]
    return d


def fingerprint(what: tuple[str, ...]) -> dict[str, str]:
    from ecoacc.config.scenario import load_scenario
    from ecoacc.experiments.runs import run_one, trace_csv
    from ecoacc.io import to_json
    from ecoacc.reliability.campaign import campaign_run, campaign_specs

    arcadia, arcadia_sumo = load_scenario("arcadia"), load_scenario("arcadia_sumo")
    out: dict[str, str] = {}

    def trip(res) -> str:
        return _hash([trace_csv(res), _strip(json.loads(to_json(res.summary.to_dict())))])

    if "specs" in what:
        out["specs_builtin_2000"] = _hash(campaign_specs(arcadia, runs=2000, seed=CAMPAIGN_SEED))
        out["specs_builtin_sumo_300"] = _hash(campaign_specs(arcadia_sumo, runs=300, seed=CAMPAIGN_SEED))
        out["specs_sumo_200"] = _hash(campaign_specs(arcadia_sumo, runs=200, seed=CAMPAIGN_SEED, traffic="sumo"))
    if "plan" in what:
        from ecoacc.planning.dp import EcoPlanner

        r = EcoPlanner(arcadia).solve()
        out["plan_arcadia"] = _hash([r.trajectory.t_s.tolist(), r.trajectory.v_mps.tolist(), r.cost,
                                     r.wheel_energy_kwh])
    if "runs" in what:
        for traffic, seeds in (("builtin", (0, 1)), ("none", (0,))):
            for c in ("eco-acc", "acc-only", "eco-offline"):
                for s in seeds:
                    out[f"run_{c}_{traffic}_{s}"] = trip(run_one(arcadia, controller=c, traffic=traffic, seed=s))
    if "campaign" in what:
        recs = [_strip(json.loads(to_json(campaign_run(sp))))
                for sp in campaign_specs(arcadia, runs=40, seed=CAMPAIGN_SEED)]
        out["campaign_builtin_40"] = _hash(recs)
        for i, r in enumerate(recs):
            out[f"campaign_builtin_{i}"] = _hash(r)
    if "sumo" in what:
        for c in ("eco-acc", "acc-only", "glosa"):
            out[f"sumo_{c}_0"] = trip(run_one(arcadia, controller=c, traffic="sumo", seed=0))
        for i, sp in enumerate(campaign_specs(arcadia_sumo, runs=3, seed=CAMPAIGN_SEED, traffic="sumo")):
            out[f"campaign_sumo_{i}"] = _hash(_strip(json.loads(to_json(campaign_run(sp)))))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--what", default=",".join(WHAT), help="comma list of " + ", ".join(WHAT))
    ap.add_argument("--out", type=Path, default=None, help="write the hashes to this JSON file")
    ap.add_argument("--compare", type=Path, default=None, help="compare with an earlier --out file")
    args = ap.parse_args(argv)
    what = tuple(w.strip() for w in args.what.split(",") if w.strip())
    bad = [w for w in what if w not in WHAT]
    if bad:
        ap.error(f"--what: unknown {bad[0]!r}; allowed: {', '.join(WHAT)}")
    t0 = time.perf_counter()
    hashes = fingerprint(what)
    text = json.dumps(hashes, indent=1)
    if args.out is not None:
        args.out.write_text(text + "\n", "utf-8")
    print(text)
    print(f"{len(hashes)} hashes in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    if args.compare is not None:
        before = json.loads(args.compare.read_text("utf-8"))
        diff = sorted(k for k in hashes if k in before and before[k] != hashes[k])
        missing = sorted(k for k in hashes if k not in before)
        print(f"compared with {args.compare}: {len(hashes) - len(diff) - len(missing)} equal, "
              f"{len(diff)} different{': ' + ', '.join(diff) if diff else ''}"
              f"{f', {len(missing)} not in it' if missing else ''}", file=sys.stderr)
        return 1 if diff else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
