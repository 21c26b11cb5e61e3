"""How well a broadcast queue predicts the vehicles ahead (``v2i.queue_length``, [v2i]).

Run: ``python benchmarks/bench_queue_broadcast.py [--traffic builtin|sumo] [--seeds 5]
[--controller acc-only] [--out FILE]``. Drives arcadia (``arcadia_sumo`` for SUMO) with the
roadside units broadcasting each approach's standing queue, and samples every vehicle on the
ego's lane at every step. At each step where the planner would take the next signal's queue
delay from the broadcast (the signal red or yellow, the radar showing nothing of the queue:
:func:`ecoacc.models.queue.broadcast_vehicles_ahead`), it compares the estimate, the ``eta``
quantile of the vehicles that will cross before the ego, with the vehicles that really are
between the ego and the stop line then (all of them cross first on one lane). The model keeps
its reliability where the true count is at most the estimate in at least ``eta`` of the steps;
the coverage is printed by the length of road the radar could not see.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np
from calibration import machine

from ecoacc.config.scenario import load_scenario
from ecoacc.envs.factory import make_env
from ecoacc.models.observation import Observation, RadarTrack
from ecoacc.models.queue import approach_density_veh_per_m, broadcast_known_ahead, poisson_quantile, seen_queue_delay_s
from ecoacc.models.signals import Phase
from ecoacc.sim.loop import LoopOptions, run_episode

HIDDEN_BINS_M = (0.0, 1.0, 100.0, 300.0, 1e9)  # [m] the unseen stretch, binned for the table


def _samples(sc, traffic: str, seed: int, controller: str,
             density_veh_per_m: float | None) -> list[tuple[int, int, float]]:
    """(estimate, true count, hidden stretch [m]) at every step that uses the broadcast."""
    env = make_env(sc, traffic)
    try:
        view = env.queue_view()
        res = run_episode(sc, env, seed=seed, traffic=traffic,
                          options=LoopOptions(controller=controller, surrounding_period_s=sc.acc.dt_s))
    finally:
        env.close()
    eta = sc.eco.reliability
    density = {i: approach_density_veh_per_m(c.queue_delay_s, view.table(), c.red_s,
                                             sc.road.speed_limit_at(c.position_m))
               if density_veh_per_m is None else density_veh_per_m for i, c in enumerate(sc.signals)}
    tr, sur = res.trace, res.surrounding
    t, s, v, gap, lead_v = (tr.array(k) for k in ("t_s", "s_m", "v_mps", "gap_m", "lead_v_mps"))
    row = {round(x, 6): k for k, x in enumerate(t)}
    st, ss = np.round(sur.array("t_s"), 6), sur.array("s_m")
    out = []
    for ts, msgs in res.spat:
        k = row.get(round(ts, 6))
        if k is None or not msgs or msgs[0].phase == Phase.GREEN:
            continue
        radar = None
        if np.isfinite(gap[k]) and gap[k] <= view.range_m:
            radar = RadarTrack(gap_m=float(gap[k]), rel_speed_mps=float(lead_v[k] - v[k]))
        obs = Observation(t_s=float(ts), s_m=float(s[k]), v_mps=float(v[k]), a_mps2=0.0, radar=radar,
                          spat=msgs, done=False)
        if seen_queue_delay_s(obs, view) is not None:
            continue  # the radar's own case
        nxt = msgs[0]
        parts = broadcast_known_ahead(obs, view)
        if parts is None:
            continue
        known, hidden_m = parts  # the estimate is broadcast_vehicles_ahead's, with the stretch kept
        n = known + poisson_quantile(density[nxt.signal_index] * hidden_m, eta)
        at = ss[st == round(ts, 6)]
        true = int(np.count_nonzero((at > s[k]) & (at <= nxt.position_m)))
        out.append((n, true, hidden_m))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--traffic", default="sumo", choices=("builtin", "sumo"))
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--controller", default="acc-only", choices=("acc-only", "eco-acc"))
    ap.add_argument("--density-veh-per-km", type=float, default=None,
                    help="the hidden stretch at this density instead of the one the history implies "
                    "(what if it were known)")
    ap.add_argument("--out", default=None, help="write the samples and the table as JSON")
    args = ap.parse_args()
    base = load_scenario("arcadia_sumo" if args.traffic == "sumo" else "arcadia")
    sc = base.replace(v2i=dataclasses.replace(base.v2i, queue_length=True))
    t0 = time.perf_counter()
    rows = []
    for seed in range(args.seeds):
        got = _samples(sc, args.traffic, seed, args.controller,
                       None if args.density_veh_per_km is None else args.density_veh_per_km / 1000.0)
        rows += [(seed, *r) for r in got]
        print(f"seed {seed}: {len(got)} steps", file=sys.stderr, flush=True)
    a = np.asarray(rows, dtype=float).reshape(-1, 4)
    eta = sc.eco.reliability
    table = []
    print(f"{sc.name}, {args.traffic} traffic, {args.controller}, {args.seeds} seeds, eta {eta}: "
          f"{len(a)} steps planned on a broadcast queue")
    for lo, hi in zip(HIDDEN_BINS_M[:-1], HIDDEN_BINS_M[1:], strict=True):
        m = (a[:, 3] >= lo) & (a[:, 3] < hi)
        if not m.any():
            continue
        cov = float(np.mean(a[m, 2] <= a[m, 1]))
        err = a[m, 2] - a[m, 1]
        table.append({"hidden_m": [lo, hi], "steps": int(m.sum()), "coverage": cov,
                      "true_minus_estimate_median": float(np.median(err)),
                      "true_minus_estimate_max": float(err.max())})
        print(f"  hidden {lo:5.0f}-{hi:5.0g} m: {int(m.sum()):5d} steps, true count <= estimate in {100 * cov:5.1f} % "
              f"(target >= {100 * eta:.0f} %), true - estimate median {np.median(err):+.0f}, max {err.max():+.0f}")
    cov_all = float(np.mean(a[:, 2] <= a[:, 1])) if len(a) else float("nan")
    wall = time.perf_counter() - t0
    print(f"  all: true count <= estimate in {100 * cov_all:.1f} % of {len(a)} steps ({wall:.0f} s)")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({
            "benchmark": "queue_broadcast", "options": vars(args), "eta": eta, "coverage": cov_all, "bins": table,
            "machine": machine(),
            "samples": {"columns": ["seed", "estimate", "true", "hidden_m"], "rows": a.tolist()}}, indent=1))


if __name__ == "__main__":
    main()
