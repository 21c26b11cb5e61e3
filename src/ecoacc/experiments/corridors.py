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
from ecoacc.models.signals import SignalForecast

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
WINDOW_PAD_S = 200.0  # [s] the planner's windows are listed this far past a bound's horizon
GAP_SHARES = ("rules", "information", "control")  # the parts of ECO-ACC's gap to the bound (evaluate_corridor)
GAP_SPLIT_PCT = 5.0  # [%] corridors with a larger gap are listed with its parts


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


def planner_reds(sc: Scenario, horizon_s: float, *, queue_delays: bool = True) -> list[np.ndarray]:
    """What the planner may not cross, as red intervals ``[start, end)`` of every signal for
    :func:`~ecoacc.planning.bound.clairvoyant_curve`: the complement of its crossing windows
    ``[onset + max(q_eta, crossing_hold_s), red onset - yellow_margin_s]`` from the timing sheet
    (``queue_delays=False``: no queue delay, only the hold and the yellow margin, i.e. the
    windows of a lane seen empty).
    """
    eta, margin, hold = sc.eco.reliability, sc.eco.yellow_margin_s, sc.crossing_hold_s
    t1 = horizon_s + WINDOW_PAD_S
    out = []
    for sg in sc.signals:
        cfg = sg if queue_delays else dataclasses.replace(sg, queue_delay_s=Pmf())
        w = SignalForecast(cfg).crossing_windows(0.0, t1, eta, margin, hold)
        edges = np.concatenate([[0.0], w.ravel(), [t1]]).reshape(-1, 2)  # [end of one window, start of the next)
        out.append(edges[edges[:, 1] > edges[:, 0]])
    return out


def _bound_at(curve, t: float) -> float:
    """E*(T) at equal final speed; a trip faster than the curve's grid compares with its fastest
    (E* is non-increasing in T)."""
    return float(curve.energy_kwh_at_equal_final_speed_by(max(t, curve.fastest_arrival_s)))


def evaluate_corridor(sc: Scenario, *, traffic_seeds: tuple[int, ...] = (0,), bound: bool = True) -> dict:
    """ECO-ACC and ACC-only on ``sc`` without traffic and with built-in traffic (each seed of
    ``traffic_seeds``), and the clairvoyant bound at each controller's arrival time without
    traffic.

    ECO-ACC's gap to the bound is split by two more bounds at its arrival time, on the same grid:
    E_rules with the planner's windows of a lane seen empty (crossing no earlier than
    ``crossing_hold_s`` after the onset, up to ``yellow_margin_s`` before red), E_info with its
    windows from the timing sheet (the learned queue delay's eta quantile as well). ``rules_pct``
    = E_rules / E* - 1 is what the ACC's hold and the yellow margin cost, ``information_pct`` =
    E_info / E_rules - 1 what not knowing the queue costs before the lane is seen (an upper
    estimate: in radar range the planner sees the lane, ``eco.see_queues``), ``control_pct`` =
    E / E_info - 1 the closed loop (negative where what it sees en route beats the sheet).
    """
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
            e_b = _bound_at(curve, t)
            e = rec["none"][c]["energy_kwh"]
            rec["bound"][c] = {"arrival_s": t, "energy_kwh": e_b, "gap_kwh": e - e_b,
                               "gap_pct": 100.0 * (e / e_b - 1.0) if e_b > 0 else math.nan}
        if math.isfinite(curve.fastest_arrival_s):
            rec["bound"]["eco-acc"].update(_gap_shares(sc, curve, rec["none"]["eco-acc"]))
    return rec


def _gap_shares(sc: Scenario, curve, trip: dict) -> dict:
    """E_rules, E_info and the shares of ECO-ACC's gap (:func:`evaluate_corridor`) [kWh, %]."""
    from ecoacc.planning.bound import clairvoyant_curve

    t, e = trip["travel_time_s"], trip["energy_kwh"]
    e_free = _bound_at(curve, t)
    out = {}
    for name, queue_delays in (("rules", False), ("information", True)):
        c = clairvoyant_curve(sc, red_windows=planner_reds(sc, curve.horizon_s, queue_delays=queue_delays),
                              horizon_s=curve.horizon_s)
        out[f"{name}_energy_kwh"] = _bound_at(c, t) if math.isfinite(c.fastest_arrival_s) else math.nan
    e_rules, e_info = out["rules_energy_kwh"], out["information_energy_kwh"]

    def pct(a: float, b: float) -> float:
        return 100.0 * (a / b - 1.0) if b > 0 and math.isfinite(a) and math.isfinite(b) else math.nan

    out["rules_pct"], out["information_pct"], out["control_pct"] = pct(e_rules, e_free), pct(e_info, e_rules), pct(
        e, e_info)
    return out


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
    # where ECO-ACC's gap comes from (evaluate_corridor): the ACC's hold and yellow margin, the
    # queue delay not yet seen, the closed loop; and every corridor above GAP_SPLIT_PCT
    split = [r for r in ok if "bound" in r and "rules_pct" in r["bound"]["eco-acc"]]
    out["bound_gap_shares_pct"] = {name: _dist([r["bound"]["eco-acc"][f"{name}_pct"] for r in split])
                                   for name in GAP_SHARES}
    out["bound_gap_above"] = [
        {"corridor": r["corridor"]["name"], "grade": r["corridor"]["grade"],
         "gap_pct": r["bound"]["eco-acc"]["gap_pct"],
         **{f"{name}_pct": r["bound"]["eco-acc"][f"{name}_pct"] for name in GAP_SHARES}}
        for r in sorted(split, key=lambda r: -r["bound"]["eco-acc"]["gap_pct"])
        if r["bound"]["eco-acc"]["gap_pct"] > GAP_SPLIT_PCT]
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
    shares = s.get("bound_gap_shares_pct", {})
    if shares.get("rules", {}).get("n"):
        lines.append("eco-acc's gap, median (max) share: " + ", ".join(
            f"{name} {shares[name]['median']:.1f} % ({shares[name]['max']:.1f})" for name in GAP_SHARES))
        for r in s["bound_gap_above"]:
            parts = " + ".join(f"{name} {r[f'{name}_pct']:.1f}" for name in GAP_SHARES)
            lines.append(f"  above {GAP_SPLIT_PCT:g} %: {r['corridor']}{' (graded)' if r['grade'] else ''} "
                         f"{r['gap_pct']:.1f} % = {parts}")
    return "\n".join(lines)
