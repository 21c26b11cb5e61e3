"""Corridor benchmark ([trade-off]): ECO-ACC vs ACC-only on random fixed-time corridors.

Run: ``python benchmarks/bench_corridors.py [--count 50] [--seed 7] [--workers N]
[--traffic-seeds 1] [--no-bound] [--signal-control fixed|actuated|coordinated]
[--see-queues shorter|all|off] [--reliability ETA] [--scheduler ADDRESS]``. Each corridor
(:func:`ecoacc.experiments.corridors.random_fixed_corridor`: 1-4 km, 3-9 signals, limits
11-20 m/s, random cycles, splits, yellows, offsets and queue-delay PMFs, some grades and lower
speed zones) is driven by both controllers without traffic and with built-in traffic, and the
clairvoyant bound is computed at each controller's arrival time without traffic, with ECO-ACC's
gap split into what the ACC's crossing hold and yellow margin, the unseen queue delay and the
closed loop cost (``evaluate_corridor``). Prints the
distributions and writes ``benchmarks/results/corridors.json`` (every row, the summary, the
machine, the options).

Targets: without traffic median saving >= 35 %, p90 time change <= +5 %, no corridor above
+10 %; with built-in traffic median >= 25 %, p90 <= +5 %; ECO-ACC within 5 % of the bound on
every corridor (median <= 3 %); 0 red-light violations, 0 collisions.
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

from ecoacc import __version__
from ecoacc.choices import SEE_QUEUES
from ecoacc.config.scenario import load_scenario
from ecoacc.experiments.corridors import CorridorJob, format_summary, summarise
from ecoacc.experiments.executor import run_jobs

RESULTS = Path(__file__).resolve().parent / "results"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=50)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--traffic-seeds", type=int, default=1, help="built-in traffic seeds per corridor")
    ap.add_argument("--no-bound", action="store_true")
    ap.add_argument("--signal-control", default="fixed", choices=("fixed", "actuated", "coordinated"),
                    help="run every signal by its sheet, fully actuated or coordinated-actuated (no bound then)")
    ap.add_argument("--see-queues", default=None, choices=SEE_QUEUES,
                    help="eco.see_queues for every corridor (default: the scenario's)")
    ap.add_argument("--reliability", type=float, default=None,
                    help="eco.reliability (eta) for every corridor, in [0, 1] (default: the scenario's)")
    ap.add_argument("--scheduler", default=None, help="a Dask scheduler address")
    ap.add_argument("--out", default=str(RESULTS / "corridors.json"))
    args = ap.parse_args()
    base = load_scenario("arcadia")
    if args.see_queues is not None:
        base = base.replace(eco=dataclasses.replace(base.eco, see_queues=args.see_queues))
    if args.reliability is not None:
        if not 0.0 <= args.reliability <= 1.0:
            ap.error(f"--reliability: {args.reliability!r} is not a number in [0, 1]")
        base = base.replace(eco=dataclasses.replace(base.eco, reliability=args.reliability))
    jobs = [CorridorJob(i, args.seed, base, tuple(range(args.traffic_seeds)), not args.no_bound,
                        args.signal_control) for i in range(args.count)]
    records: list[dict] = []
    t0 = time.perf_counter()

    def done(rec: dict) -> None:
        records.append(rec)
        print(f"[{len(records)}/{len(jobs)}] {rec['key']} {rec['status']} {rec.get('wall_s', 0):.0f} s",
              file=sys.stderr, flush=True)

    run_jobs(jobs, None, on_done=done, scheduler=args.scheduler, workers=args.workers)
    records.sort(key=lambda r: r["key"])
    summary = summarise(records)
    out = {"benchmark": "corridors", "ecoacc_version": __version__,
           "options": {"count": args.count, "seed": args.seed, "traffic_seeds": args.traffic_seeds,
                       "bound": not args.no_bound and args.signal_control == "fixed",
                       "signal_control": args.signal_control, "scenario_base": "arcadia",
                       "see_queues": base.eco.see_queues, "reliability": base.eco.reliability},
           "machine": {"platform": platform.platform(), "python": platform.python_version(),
                       "cpus": os.cpu_count(), "workers": args.workers},
           "wall_s": time.perf_counter() - t0, "summary": summary, "rows": records}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(args.out).with_suffix(".tmp")
    tmp.write_text(json.dumps(out, indent=1))
    os.replace(tmp, args.out)
    print(format_summary(summary))
    print(f"wrote {args.out} ({out['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
