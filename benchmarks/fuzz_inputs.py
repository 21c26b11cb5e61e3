"""Fuzz the inputs: >= 10,000 mutated scenario documents, TOML texts, CLI option vectors, replay
documents and damaged campaign records.

    .venv/bin/python benchmarks/fuzz_inputs.py [--n 10000] [--seed 0] [--out benchmarks/results/fuzz.json]

Every input must load / run or be rejected with ConfigError (the CLI: exit 2, one line); a
loaded scenario also sizes its planner and lays out its crossing windows; a damaged record is
judged unusable. Reports the slowest input and the peak memory (targets: every input under
60 s, peak RSS <= 4 GiB). Prints the count of unexpected outcomes and the first few; exits 1 if
there is any, or if a target is missed.
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import json
import random
import resource
import tempfile
import time
import tomllib
from importlib import resources
from pathlib import Path

from ecoacc.reliability.fuzz import cli_argv, mutate_document, mutate_text

HERE = Path(__file__).resolve().parent
SHARE = {"document": 0.5, "text": 0.15, "cli": 0.15, "replay": 0.1, "record": 0.1}  # [-] share of each kind
MAX_INPUT_S = 60.0  # [s] no input may take longer (a hang)
MAX_RSS_GIB = 4.0  # [GiB] peak resident memory of the whole fuzz run


def _cases():
    spec = importlib.util.spec_from_file_location("fuzz_cases", HERE.parent / "tests" / "reliability" / "fuzz_cases.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    fc = _cases()
    text = resources.files("ecoacc.data.scenarios").joinpath("arcadia.toml").read_text("utf-8")
    doc = tomllib.loads(text)
    rng = random.Random(args.seed)
    counts = {k: 0 for k in SHARE}
    problems: list[str] = []
    from ecoacc.config.scenario import load_scenario
    from ecoacc.reliability.campaign import campaign_specs

    base_spec = campaign_specs(load_scenario("arcadia"), runs=1, seed=args.seed)[0]
    good_record = json.dumps({"key": "run000000", "status": "ok", "evaluation": {"red_light_violations": 0}})
    edges = list(itertools.accumulate(SHARE.values()))
    slowest = (0.0, "")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        scen = Path(tmp) / "s.toml"
        rec = Path(tmp) / "run000000.json"
        for i in range(args.n):
            u = i / args.n
            kind = list(SHARE)[next(k for k, e in enumerate(edges) if u < e + 1e-12)]
            counts[kind] += 1
            t_in = time.perf_counter()
            if kind == "replay":
                p = fc.check_replay(mutate_document(base_spec, rng))
            elif kind == "record":
                damaged = mutate_text(good_record, rng) if rng.random() < 0.8 else rng.choice(("", "[]", "{}", "null"))
                rec.write_text(damaged, "utf-8")
                p = fc.check_record(rec)
            elif kind == "document":
                d = mutate_document(doc, rng)
                p = fc.check_document(d)
                t = fc.dump(d)
                p = p or (fc.check_text(t) if t is not None else None)
            elif kind == "text":
                p = fc.check_text(mutate_text(text, rng))
            else:
                scen.write_text(mutate_text(text, rng) if rng.random() < 0.5 else text, "utf-8")
                p = fc.check_cli(cli_argv(rng, str(scen), str(Path(tmp) / "out")))
            if p:
                problems.append(p)
            dt = time.perf_counter() - t_in
            if dt > slowest[0]:
                slowest = (dt, f"input {i} ({kind})")
    wall = time.perf_counter() - t0
    rss_gib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # (Linux: KiB)
    report = {
        "inputs": args.n,
        "by_kind": counts,
        "unexpected": len(problems),
        "first_problems": problems[:5],
        "seed": args.seed,
        "wall_time_s": wall,
        "slowest_input_s": slowest[0],
        "slowest_input": slowest[1],
        "peak_rss_gib": rss_gib,
        "targets": {"max_input_s": MAX_INPUT_S, "max_rss_gib": MAX_RSS_GIB},
    }
    print(json.dumps(report, indent=2))
    if args.out:
        Path(args.out).write_text(json.dumps(report, indent=2), "utf-8")
    return 1 if problems or slowest[0] > MAX_INPUT_S or rss_gib > MAX_RSS_GIB else 0


if __name__ == "__main__":
    raise SystemExit(main())
