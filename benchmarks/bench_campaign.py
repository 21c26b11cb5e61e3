"""The reliability campaign at scale: >= 2,000 randomised runs on the built-in environment.

    .venv/bin/python benchmarks/bench_campaign.py [--runs 2000] [--seed 2019] [--out DIR] [--workers N]

Resumable: run again with the same arguments to continue. Prints DIR/campaign.json (the
targets: 0 avoidable collisions, 0 red-light violations, 0 strandings, comfort met outside
emergency braking) and the failing runs' reasons; each failing run has a replay file in
DIR/replays (``ecoacc.reliability.campaign.replay(path)``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ecoacc.config.scenario import load_scenario
from ecoacc.reliability.campaign import run_campaign


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=2019)
    ap.add_argument("--out", default="benchmarks/results/campaign")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--scenario", default="arcadia")
    args = ap.parse_args()
    t0 = time.perf_counter()
    res = run_campaign(
        load_scenario(args.scenario),
        runs=args.runs,
        seed=args.seed,
        out_dir=Path(args.out),
        workers=args.workers,
        progress=False,
    )
    keys = res.pop("failing_keys")
    print(json.dumps(res, indent=2))
    for k in keys[:30]:
        rec = json.loads((Path(args.out) / "runs" / f"{k}.json").read_text("utf-8"))
        print(k, rec.get("controller"), rec.get("fault_families"), "; ".join(rec.get("reasons", []))[:200])
    print(f"wall {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
