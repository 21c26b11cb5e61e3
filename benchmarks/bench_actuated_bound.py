"""How much an actuated corridor lets any controller save: the clairvoyant bound on its realised timing.

The built-in actuated controllers (``--signal-control actuated|coordinated``) run on seeded
detector streams that do not depend on the vehicles, so one seed gives every controller the
same signal timing, and that realised timing is known after the fact. Per seed this drives
ECO-ACC and ACC-only over the scenario without traffic, reads the realised red intervals of
every signal from the environment (``red_windows``), and solves the clairvoyant bound on them
(:func:`~ecoacc.planning.bound.clairvoyant_curve`: the least wheel energy of any trip that
arrives by T crossing on green, with the whole future timing known, at equal final speed).

It reports, against ACC-only's energy:

- ``eco_saving_pct``: ECO-ACC's saving (what the controller gets from SPaT and history);
- ``bound_saving_at_acc_pct``: the bound at ACC-only's arrival time (the most any controller
  could save arriving when ACC-only does, knowing every future switch);
- ``bound_saving_at_eco_pct``: the bound at ECO-ACC's arrival time;
- ``bound_saving_at_acc_plus_pct``: the bound at ACC-only's arrival time + ``TIME_ALLOWANCE``
  (5 %: the [v2i] target's "at most 5 % more time");
- ``eco_gap_pct``: ECO-ACC's energy above the bound at its own arrival time.

    python benchmarks/bench_actuated_bound.py [--scenario arcadia] [--signal-control actuated]
        [--seeds 10] [--out benchmarks/results/actuated_bound.json]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

from calibration import machine, write_result

from ecoacc.config.scenario import load_scenario
from ecoacc.envs.factory import make_env
from ecoacc.experiments.runs import run_one
from ecoacc.planning.bound import clairvoyant_curve

CONTROLLERS = ("eco-acc", "acc-only")
HORIZON_PAD_S = 30.0  # [s] the bound's horizon beyond the slower trip (and beyond ACC-only's + the allowance)
TIME_ALLOWANCE = 0.05  # [-] the travel time a target allows above ACC-only's


def _pct(a: float, b: float) -> float:
    return 100.0 * (a / b - 1.0) if b > 0 else math.nan


def _bound_at(curve, t: float) -> float:
    return float(curve.energy_kwh_at_equal_final_speed_by(max(t, curve.fastest_arrival_s)))


def seed_row(sc, seed: int) -> dict:
    trips = {}
    for c in CONTROLLERS:
        s = run_one(sc, controller=c, traffic="none", seed=seed, fuel=False).summary
        trips[c] = {"completed": bool(s.completed), "travel_time_s": float(s.travel_time_s),
                    "energy_kwh": float(s.wheel_energy_kwh_at_equal_final_speed), "stops": int(s.stops),
                    "red_light_violations": int(s.red_light_violations)}
    horizon = max(*(t["travel_time_s"] for t in trips.values()),
                  (1.0 + TIME_ALLOWANCE) * trips["acc-only"]["travel_time_s"]) + HORIZON_PAD_S
    env = make_env(sc, "none")
    try:
        env.reset(seed)
        reds = [env.red_windows(i, 0.0, horizon) for i in range(len(sc.signals))]
    finally:
        env.close()
    curve = clairvoyant_curve(sc, red_windows=reds, horizon_s=horizon)
    eco, acc = trips["eco-acc"], trips["acc-only"]
    e_acc = acc["energy_kwh"]
    b_acc, b_eco = _bound_at(curve, acc["travel_time_s"]), _bound_at(curve, eco["travel_time_s"])
    b_plus = _bound_at(curve, (1.0 + TIME_ALLOWANCE) * acc["travel_time_s"])
    return {"seed": seed, "trips": trips, "fastest_arrival_s": float(curve.fastest_arrival_s),
            "bound_kwh_at_acc": b_acc, "bound_kwh_at_eco": b_eco,
            "eco_saving_pct": -_pct(eco["energy_kwh"], e_acc), "eco_time_pct": _pct(eco["travel_time_s"],
                                                                                    acc["travel_time_s"]),
            "bound_saving_at_acc_pct": -_pct(b_acc, e_acc), "bound_saving_at_eco_pct": -_pct(b_eco, e_acc),
            "bound_saving_at_acc_plus_pct": -_pct(b_plus, e_acc),
            "eco_gap_pct": _pct(eco["energy_kwh"], b_eco)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="arcadia")
    ap.add_argument("--signal-control", choices=("actuated", "coordinated"), default="actuated")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--out", default="actuated_bound.json", help="file name under benchmarks/results/")
    args = ap.parse_args(argv)
    if args.seeds < 1:
        raise SystemExit(f"--seeds: got {args.seeds}; allowed: an integer >= 1")
    sc = load_scenario(args.scenario).with_signal_control(args.signal_control)
    t0 = time.perf_counter()
    rows = []
    for seed in range(args.seeds):
        r = seed_row(sc, seed)
        rows.append(r)
        tr = r["trips"]
        print(f"seed {seed}: ECO-ACC {r['eco_saving_pct']:5.1f} % at {r['eco_time_pct']:+5.1f} % time "
              f"(stops {tr['eco-acc']['stops']} / {tr['acc-only']['stops']}); bound at ACC-only's time "
              f"{r['bound_saving_at_acc_pct']:5.1f} % (+5 % time: {r['bound_saving_at_acc_plus_pct']:5.1f} %), "
              f"at ECO-ACC's {r['bound_saving_at_eco_pct']:5.1f} %; "
              f"ECO-ACC above its bound {r['eco_gap_pct']:5.1f} %", flush=True)
    keys = ("eco_saving_pct", "eco_time_pct", "bound_saving_at_acc_pct", "bound_saving_at_acc_plus_pct",
            "bound_saving_at_eco_pct", "eco_gap_pct")
    summary = {k: {"median": statistics.median(r[k] for r in rows), "min": min(r[k] for r in rows),
                   "max": max(r[k] for r in rows)} for k in keys}
    for k, v in summary.items():
        print(f"{k:26s} median {v['median']:6.1f}  [{v['min']:6.1f}, {v['max']:6.1f}]")
    write_result(args.out, {"options": {k: str(v) for k, v in vars(args).items()}, "machine": machine(),
                            "wall_s": time.perf_counter() - t0, "summary": summary, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
