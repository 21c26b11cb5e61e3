"""Random fixed-time corridors for the trade-off benchmark (``ecoacc experiment corridors``).

:func:`random_fixed_corridor` draws an arterial a user might bring: 1-4 km, 3-9 fixed-time
signals at least ``MIN_SPACING_M`` apart, a speed limit of 11-20 m/s, random cycles, splits,
yellows and offsets, a random queue-delay PMF per signal, and, on some roads, a grade profile
and a lower speed zone. The vehicle and the planner settings are the base scenario's; the
deadline ``eco.max_travel_time_s`` is the free-flow time plus every red plus a margin, so it
never binds a sensible plan.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ecoacc.config.scenario import GradeProfile, Pmf, RoadConfig, Scenario, SignalConfig, SpeedZone

LENGTH_M = (1000.0, 4000.0)  # [m] range of road lengths
SIGNALS = (3, 9)  # [-] range of the number of signals
MIN_SPACING_M = 100.0  # [m] least distance between stop lines (and from the road's ends)
SPEED_LIMIT_MPS = (11.0, 20.0)  # [m/s] range of speed limits
CYCLE_S = (60.0, 120.0)  # [s] range of cycles
RED_FRACTION = (0.3, 0.55)  # [-] range of red / cycle
YELLOW_S = (3.0, 5.0)  # [s] range of yellows
QUEUE_DELAY_MAX_S = (1.0, 6.0)  # [s] range of the largest queue delay of a PMF
GRADE_PROB = 0.3  # [-] probability of a grade profile
GRADE_PERCENT = (-5.0, 5.0)  # [%] range of grades at its breakpoints
ZONE_PROB = 0.2  # [-] probability of one lower speed zone
ZONE_FACTOR = (0.6, 0.9)  # [-] its limit / the road's limit
ZONE_END_MARGIN_M = 150.0  # [m] least road left after the zone
DEADLINE_MARGIN_S = 120.0  # [s] deadline = free-flow time + every red + this


def _u(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(rng.uniform(*lo_hi))


def _queue_pmf(rng: np.random.Generator) -> Pmf:
    """0, 1, ..., q_max seconds with Dirichlet probabilities (falling towards long delays)."""
    q_max = int(round(_u(rng, QUEUE_DELAY_MAX_S)))
    values = np.arange(q_max + 1, dtype=float)
    probs = rng.dirichlet(np.linspace(3.0, 1.0, len(values)))
    probs = np.round(probs, 4)
    probs[-1] = round(1.0 - float(probs[:-1].sum()), 4)
    if probs[-1] <= 0.0:  # rounding ate the tail
        probs = np.full(len(values), 1.0 / len(values))
        probs[-1] = 1.0 - probs[:-1].sum()
    return Pmf(values=tuple(map(float, values)), probs=tuple(map(float, probs)))


def random_fixed_corridor(base: Scenario, rng: np.random.Generator, index: int = 0) -> Scenario:
    """One random fixed-time corridor on ``base``'s vehicle and planner settings."""
    length = round(_u(rng, LENGTH_M), 1)
    n = int(rng.integers(SIGNALS[0], SIGNALS[1] + 1))
    n = min(n, int(length // MIN_SPACING_M) - 1)
    # n stop lines >= MIN_SPACING_M apart and from both ends: spread the spare length randomly
    spare = length - (n + 1) * MIN_SPACING_M
    cuts = np.sort(rng.uniform(0.0, spare, n))
    positions = [round(float(MIN_SPACING_M * (k + 1) + cuts[k]), 1) for k in range(n)]
    limit = round(_u(rng, SPEED_LIMIT_MPS), 1)
    grade = None
    if rng.random() < GRADE_PROB:
        pts = np.unique(np.round(np.sort(rng.uniform(0.0, length, int(rng.integers(2, 6)))), 1))
        grade = GradeProfile(positions_m=tuple(map(float, pts)),
                             grade_percent=tuple(map(float, np.round(rng.uniform(*GRADE_PERCENT, len(pts)), 2))))
    zones: tuple[SpeedZone, ...] = ()
    if rng.random() < ZONE_PROB:
        zl = _u(rng, (200.0, 0.4 * length))
        # the zone ends ZONE_END_MARGIN_M before the road end at least: the car can regain the
        # road's limit (the terminal speed) within vehicle.accel_max_mps2 after it
        start = round(_u(rng, (0.0, length - zl - ZONE_END_MARGIN_M)), 1)
        zone_limit = round(limit * _u(rng, ZONE_FACTOR), 1)
        zones = (SpeedZone(start_m=start, end_m=round(start + zl, 1), limit_mps=zone_limit),)
    signals = []
    reds = 0.0
    for k, pos in enumerate(positions):
        qd = _queue_pmf(rng)
        yellow = round(_u(rng, YELLOW_S), 1)
        red_frac = _u(rng, RED_FRACTION)
        cycle = round(_u(rng, CYCLE_S), 1)
        # the green outlasts the worst queue delay by at least 5 s
        cycle = max(cycle, math.ceil((qd.max + 5.0 + yellow) / (1.0 - red_frac)))
        red = round(cycle * red_frac, 1)
        signals.append(SignalConfig(position_m=pos, cycle_s=float(cycle), red_s=red, yellow_s=yellow,
                                    offset_s=round(_u(rng, (0.0, cycle)), 1), queue_delay_s=qd,
                                    name=f"corridor {index} signal {k + 1}"))
        reds += red + yellow
    road = RoadConfig(length_m=length, speed_limit_mps=limit, grade=grade, speed_zones=zones)
    deadline = round(road.free_flow_time_s() + reds + DEADLINE_MARGIN_S, 1)
    return base.replace(
        name=f"corridor-{index}",
        description=f"random fixed-time corridor {index}: {length / 1000:.2f} km, {n} signals, {limit} m/s",
        road=road, signals=tuple(signals),
        traffic=dataclasses.replace(base.traffic, desired_speed_mps=min(base.traffic.desired_speed_mps, limit)),
        eco=dataclasses.replace(base.eco, max_travel_time_s=deadline, final_speed_mps=None),
    )


def corridor_set(base: Scenario, count: int, seed: int) -> list[Scenario]:
    """``count`` corridors, the ``i``-th drawn from ``default_rng([seed, i])`` (so a prefix of a
    larger set is the smaller set)."""
    return [random_fixed_corridor(base, np.random.default_rng([seed, i]), i) for i in range(count)]


# -- the benchmark: ECO-ACC vs ACC-only on every corridor, with and without traffic -----------
BENCH_CONTROLLERS = ("eco-acc", "acc-only")


def _trip(sc: Scenario, controller: str, traffic: str, seed: int) -> dict:
    from ecoacc.experiments.runs import run_one

    s = run_one(sc, controller=controller, traffic=traffic, seed=seed).summary
    return {"controller": controller, "traffic": traffic, "seed": seed, "completed": bool(s.completed),
            "travel_time_s": float(s.travel_time_s), "energy_kwh": float(s.wheel_energy_kwh_at_equal_final_speed),
            "stops": int(s.stops), "red_light_violations": int(s.red_light_violations),
            "collisions": int(s.collisions)}


def corridor_facts(sc: Scenario) -> dict:
    """What a row says about its corridor."""
    return {"name": sc.name, "length_m": sc.road.length_m, "signals": len(sc.signals),
            "speed_limit_mps": sc.road.speed_limit_mps, "grade": sc.road.grade is not None,
            "speed_zones": len(sc.road.speed_zones)}


def evaluate_corridor(sc: Scenario, *, traffic_seeds: tuple[int, ...] = (0,), bound: bool = True) -> dict:
    """ECO-ACC and ACC-only on ``sc`` without traffic and with built-in traffic (each seed of
    ``traffic_seeds``), and the clairvoyant bound at each controller's arrival time without
    traffic."""
    rec: dict = {"corridor": corridor_facts(sc), "none": {}, "builtin": {}}
    for c in BENCH_CONTROLLERS:
        rec["none"][c] = _trip(sc, c, "none", 0)
        rec["builtin"][c] = [_trip(sc, c, "builtin", seed) for seed in traffic_seeds]
    if bound:
        from ecoacc.planning.bound import clairvoyant_curve

        longest = max(rec["none"][c]["travel_time_s"] for c in BENCH_CONTROLLERS)
        curve = clairvoyant_curve(sc, horizon_s=max(longest, sc.eco.max_travel_time_s) + 10.0)
        rec["bound"] = {"fastest_arrival_s": float(curve.fastest_arrival_s)}
        for c in BENCH_CONTROLLERS:
            t = rec["none"][c]["travel_time_s"]
            if not math.isfinite(curve.fastest_arrival_s):  # the terminal speed is out of reach
                rec["bound"][c] = {"arrival_s": t, "energy_kwh": None, "gap_kwh": None, "gap_pct": math.nan}
                continue
            # E* is non-increasing in T: a trip faster than the bound's grid compares with its fastest
            e_b = float(curve.energy_kwh_at_equal_final_speed_by(max(t, curve.fastest_arrival_s)))
            e = rec["none"][c]["energy_kwh"]
            rec["bound"][c] = {"arrival_s": t, "energy_kwh": e_b, "gap_kwh": e - e_b,
                               "gap_pct": 100.0 * (e / e_b - 1.0) if e_b > 0 else math.nan}
    return rec


@dataclasses.dataclass(frozen=True)
class CorridorJob:
    """One corridor of the benchmark (a :class:`~ecoacc.experiments.executor.Job`)."""

    index: int
    seed: int
    base: Scenario
    traffic_seeds: tuple[int, ...] = (0,)
    bound: bool = True
    signal_control: str = "fixed"  # every signal run fixed-time, fully actuated or coordinated-actuated

    @property
    def key(self) -> str:
        return f"corridor{self.index:04d}"

    @property
    def needs_own_process(self) -> bool:
        return False

    def run(self, context) -> dict:  # noqa: ARG002 - the executor's signature
        import time

        sc = random_fixed_corridor(self.base, np.random.default_rng([self.seed, self.index]), self.index)
        t0 = time.perf_counter()
        try:
            if self.signal_control != "fixed":  # the same sheets, run by detector-actuated controllers
                sc = sc.with_signal_control(self.signal_control)
            # the clairvoyant bound knows the sheets' programs, not an actuated controller's timing
            bound = self.bound and self.signal_control == "fixed"
            rec = evaluate_corridor(sc, traffic_seeds=self.traffic_seeds, bound=bound)
            rec["status"] = "ok"
        except Exception as exc:  # a benchmark row records its failure, the others go on
            rec = {"corridor": corridor_facts(sc), "status": "error", "error": f"{type(exc).__name__}: {exc}"}
        rec["key"], rec["wall_s"] = self.key, time.perf_counter() - t0
        return rec

    def error_record(self, message: str) -> dict:
        return {"key": self.key, "status": "error", "error": message}


def _dist(x: list[float]) -> dict:
    a = np.asarray([v for v in x if math.isfinite(v)], dtype=float)
    if not len(a):
        return {"n": 0}
    return {"n": int(len(a)), "median": float(np.median(a)), "p10": float(np.percentile(a, 10)),
            "p90": float(np.percentile(a, 90)), "min": float(a.min()), "max": float(a.max()), "mean": float(a.mean())}


def summarise(records: list[dict]) -> dict:
    """Distributions over the corridors: energy saving and time change of ECO-ACC against
    ACC-only [%] without and with traffic (one value per corridor and seed), the gap of each
    controller to the clairvoyant bound [%], the safety counters, and the worst corridors."""
    ok = [r for r in records if r.get("status") == "ok"]
    out: dict = {"corridors": len(records), "errors": len(records) - len(ok)}
    for traffic in ("none", "builtin"):
        saving, dtime, worst = [], [], []
        for r in ok:
            eco, acc = r[traffic]["eco-acc"], r[traffic]["acc-only"]
            pairs = zip(eco, acc, strict=True) if isinstance(eco, list) else [(eco, acc)]
            for e, a in pairs:
                s = 100.0 * (1.0 - e["energy_kwh"] / a["energy_kwh"])
                d = 100.0 * (e["travel_time_s"] / a["travel_time_s"] - 1.0)
                saving.append(s)
                dtime.append(d)
                worst.append((d, r["corridor"]["name"], e.get("seed", 0), s))
        worst.sort(reverse=True)
        out[traffic] = {"saving_pct": _dist(saving), "time_change_pct": _dist(dtime),
                        "worst_time": [{"time_change_pct": w[0], "corridor": w[1], "seed": w[2], "saving_pct": w[3]}
                                       for w in worst[:3]]}
    gaps = {c: [r["bound"][c]["gap_pct"] for r in ok if "bound" in r] for c in BENCH_CONTROLLERS}
    out["bound_gap_pct"] = {c: _dist(g) for c, g in gaps.items()}  # (a bound of 0 kWh, a downhill road, has none)
    out["bound_gap_kwh"] = {c: _dist([r["bound"][c]["gap_kwh"] for r in ok if "bound" in r
                                      and r["bound"][c].get("gap_kwh") is not None]) for c in BENCH_CONTROLLERS}
    worst_gap = sorted(((r["bound"]["eco-acc"]["gap_pct"], r["corridor"]["name"], r["corridor"]["grade"])
                        for r in ok if "bound" in r and math.isfinite(r["bound"]["eco-acc"]["gap_pct"])), reverse=True)
    out["worst_bound_gap"] = [{"gap_pct": g, "corridor": n, "grade": gr} for g, n, gr in worst_gap[:3]]
    trips = [t for r in ok for traffic in ("none", "builtin") for c in BENCH_CONTROLLERS
             for t in (r[traffic][c] if isinstance(r[traffic][c], list) else [r[traffic][c]])]
    out["trips"] = len(trips)
    out["red_light_violations"] = sum(t["red_light_violations"] for t in trips)
    out["collisions"] = sum(t["collisions"] for t in trips)
    out["not_completed"] = sum(not t["completed"] for t in trips)
    return out


def format_summary(s: dict) -> str:
    """The benchmark's table as text."""
    lines = [f"{s['corridors']} corridors ({s['errors']} errors), {s['trips']} trips: "
             f"{s['red_light_violations']} red-light violations, {s['collisions']} collisions, "
             f"{s['not_completed']} not completed"]
    for traffic, label in (("none", "no traffic"), ("builtin", "built-in traffic")):
        sv, dt = s[traffic]["saving_pct"], s[traffic]["time_change_pct"]
        if not sv.get("n"):
            continue
        lines.append(f"{label}: energy saving median {sv['median']:.1f} % (p10 {sv['p10']:.1f}, min {sv['min']:.1f}); "
                     f"time change median {dt['median']:+.1f} % (p90 {dt['p90']:+.1f}, max {dt['max']:+.1f})")
        for w in s[traffic]["worst_time"]:
            lines.append(f"  slowest: {w['corridor']} seed {w['seed']}: {w['time_change_pct']:+.1f} % time, "
                         f"{w['saving_pct']:.1f} % saving")
    for c, g in s["bound_gap_pct"].items():
        if g.get("n"):
            lines.append(f"gap to the clairvoyant bound, {c}: median {g['median']:.1f} %, p90 {g['p90']:.1f} %, "
                         f"max {g['max']:.1f} %")
    return "\n".join(lines)
