"""Closed-loop runs and controller comparisons: ``ecoacc run`` and ``ecoacc compare``.

Every output records what determines it (scenario text, controller, traffic, seed, lambda,
reliability, package version), and is written atomically: each file goes to a temporary name
in the output folder and is renamed into place, so an interrupted run leaves no half-written
file.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ecoacc import __version__
from ecoacc.choices import CONTROLLERS, EXTERNAL_CONTROLLER_TRAFFIC, EXTERNAL_CONTROLLERS
from ecoacc.config.scenario import Scenario, scenario_to_toml
from ecoacc.envs.factory import make_env
from ecoacc.errors import ConfigError, SimulatorError
from ecoacc.io import atomic_write_files, atomic_write_text, to_json
from ecoacc.sim.loop import EpisodeResult, LoopOptions, run_episode
from ecoacc.sim.summary import TRACE_COLUMNS, FuelSummary
from ecoacc.v2i.spat_log import spat_log_text

BASELINE = "acc-only"


def run_one(scenario: Scenario, *, controller: str, traffic: str, seed: int, lam: float | None = None,
            reliability: float | None = None, realtime: bool = False, time_scale: float = 1.0,
            progress: Callable[[float, float], None] | None = None, fuel: bool = True) -> EpisodeResult:
    """One closed-loop episode (builds the environment, runs, closes it), with its equivalent fuel.

    ``fuel=False`` leaves the summary's fuel ``"not computed"`` (FASTSim adds about 30 ms to a
    trip: its compiled core is loaded alone, see :mod:`ecoacc.fuel.fastsim`).

    ``controller`` is one of :data:`~ecoacc.choices.CONTROLLERS` (the closed loop with our ACC)
    or an external baseline (:data:`~ecoacc.choices.EXTERNAL_CONTROLLERS`: ``"glosa"``, SUMO's
    own GLOSA device driving the ego, with ``traffic="sumo"`` only; lambda, reliability and
    realtime do not apply to it).
    """
    if controller in EXTERNAL_CONTROLLERS:
        need = EXTERNAL_CONTROLLER_TRAFFIC[controller]
        if traffic != need:
            raise ConfigError("--controller", controller, f"{controller} only with --traffic {need}")
        from ecoacc.baselines.glosa import run_glosa_episode

        result = run_glosa_episode(scenario, seed=seed, progress=progress)
        return with_fuel(result, scenario) if fuel else result
    if controller not in CONTROLLERS:
        raise ConfigError("--controller", controller, "one of " + ", ".join((*CONTROLLERS, *EXTERNAL_CONTROLLERS)))
    options = LoopOptions(controller=controller, lam=lam, reliability=reliability, realtime=realtime,
                          time_scale=time_scale)
    env = make_env(scenario, traffic)
    try:
        result = run_episode(scenario, env, seed=seed, options=options, traffic=traffic, progress=progress)
    finally:
        env.close()
    return with_fuel(result, scenario) if fuel else result


def with_fuel(result: EpisodeResult, scenario: Scenario) -> EpisodeResult:
    """The result with FASTSim's equivalent fuel in its summary (or nulls and the install hint)."""
    from ecoacc.fuel import fuel_for_trace_of_run

    fuel = FuelSummary(**fuel_for_trace_of_run(result.trace, scenario).summary_fields())
    return dataclasses.replace(result, summary=result.summary.with_fuel(fuel))


def controllers_for(traffic: str) -> tuple[str, ...]:
    """The controllers a comparison runs on ``traffic``: ours, and the external baselines it allows."""
    return (*CONTROLLERS, *(c for c in EXTERNAL_CONTROLLERS if EXTERNAL_CONTROLLER_TRAFFIC[c] == traffic))


def trace_csv(result: EpisodeResult) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(TRACE_COLUMNS)
    cols = [result.trace.columns[c] for c in TRACE_COLUMNS]
    for row in zip(*cols, strict=True):
        w.writerow(["" if (isinstance(x, float) and math.isnan(x)) else (f"{x:.6g}" if isinstance(x, float) else x)
                    for x in row])
    return buf.getvalue()


def surrounding_csv(result: EpisodeResult) -> str | None:
    """``traffic.csv``: the other vehicles on the ego's lane (``t_s,vehicle,s_m,v_mps``, one row per
    vehicle and sample; ``None`` when none was sampled)."""
    tr = result.surrounding
    if tr is None or not len(tr):
        return None
    c = tr.columns
    rows = (f"{t:.6g},{k},{x:.6g},{v:.6g}\n" for t, k, x, v in zip(c["t_s"], c["vehicle"], c["s_m"], c["v_mps"],
                                                                   strict=True))
    return "t_s,vehicle,s_m,v_mps\n" + "".join(rows)


def signals_csv(result: EpisodeResult, scenario: Scenario) -> str:
    """``signals.csv``: every red period the signals actually ran over the episode
    (``signal,position_m,yellow_s,red_start_s,red_end_s``; signal numbers 1-based)."""
    rows = ["signal,position_m,yellow_s,red_start_s,red_end_s\n"]
    for i, (cfg, reds) in enumerate(zip(scenario.signals, result.red_windows, strict=True)):
        for a, b in np.asarray(reds, dtype=float).reshape(-1, 2):
            rows.append(f"{i + 1},{cfg.position_m:.6g},{cfg.yellow_s:.6g},{a:.6g},{b:.6g}\n")
    return "".join(rows)


RUN_OUTPUTS = ("trace.csv", "signals.csv", "scenario.toml", "soc.csv", "spat.jsonl", "traffic.csv", "trip.png",
               "torque.png", "speed_time.png", "summary.json")


def write_run(result: EpisodeResult, scenario: Scenario, out_dir: Path, *, figures: bool = True,
              summary_extra: dict | None = None) -> list[Path]:
    """``summary.json``, ``trace.csv``, ``scenario.toml``, ``spat.jsonl`` (the SPaT the ego
    received, J2735 JSON form: :mod:`ecoacc.v2i.spat_log`), ``signals.csv`` (the red periods
    the signals ran), ``traffic.csv`` (the other vehicles
    on the ego's lane, when sampled) and the figures ``trip.png`` (:func:`ecoacc.plotting.trip.trip_figure`)
    and ``torque.png`` in ``out_dir``.

    Everything is staged first and moved into place together (:func:`ecoacc.io.atomic_write_files`),
    ``summary.json`` last: a failure while producing any file leaves the folder as it was, and a
    folder never holds one run's summary beside another run's trace (an earlier run's files
    this one does not produce are removed). ``summary_extra`` adds keys to ``summary.json``
    (``ecoacc sil``'s ``sil`` section).
    """
    from ecoacc.fuel import fuel_for_trace_of_run

    texts = {"trace.csv": trace_csv(result), "signals.csv": signals_csv(result, scenario),
             "scenario.toml": scenario_to_toml(scenario),
             "spat.jsonl": spat_log_text(result.spat)}
    fuel = fuel_for_trace_of_run(result.trace, scenario)
    if fuel.soc_trace is not None:  # SOC at FASTSim's 1 s steps (paper Fig. 7, bottom)
        texts["soc.csv"] = "t_s,soc\n" + "".join(f"{t:.6g},{x:.6g}\n" for t, x in zip(*fuel.soc_trace, strict=True))
    others = surrounding_csv(result)
    if others is not None:
        texts["traffic.csv"] = others
    texts["summary.json"] = to_json({**result.summary.to_dict(), **(summary_extra or {})})
    writers = [(name, _text_writer(text)) for name, text in texts.items() if name != "summary.json"]
    if figures:
        from ecoacc.plotting.runs import plot_run_torque
        from ecoacc.plotting.trip import plot_trip

        for name, fn in (("trip.png", plot_trip), ("torque.png", plot_run_torque)):
            writers.append((name, lambda fh, fn=fn: fn(result, scenario, fh)))
    writers.append(("summary.json", _text_writer(texts["summary.json"])))
    produced = {name for name, _ in writers}
    stale = ["summary.json", *(n for n in RUN_OUTPUTS if n not in produced)]
    return atomic_write_files(Path(out_dir), writers, stale=stale)


def _text_writer(text: str):
    return lambda fh: fh.write(text.encode("utf-8"))


def format_summary(summary: dict) -> str:
    """A readable one-run summary for stdout."""
    s = summary
    lines = [
        f"{s['scenario']}  controller={s['controller']}  traffic={s['traffic']}  seed={s['seed']}  "
        f"lambda={s['lambda']:g}  eta={s['reliability']:g}",
        f"  completed        {s['completed']}",
        f"  travel time      {s['travel_time_s']:.1f} s over {s['distance_m']:.0f} m",
        f"  wheel energy     {s['wheel_energy_kwh']:.4f} kWh positive (traction only), "
        f"{s['wheel_energy_kwh_at_equal_final_speed']:.4f} kWh at equal final speed",
        f"  stops            {s['stops']}",
        f"  speed            mean {s['mean_speed_mps']:.2f} m/s, std {s['std_speed_mps']:.2f} m/s",
        f"  min gap          {'-' if s['min_gap_m'] is None else format(s['min_gap_m'], '.2f') + ' m'}",
        f"  red violations   {s['red_light_violations']}   collisions {s['collisions']}",
        f"  fallback steps   {s['fallback_steps']}",
        f"  MPC solve        median {_ms(s['mpc_solve_ms']['median'])}, p99 {_ms(s['mpc_solve_ms']['p99'])}, "
        f"max {_ms(s['mpc_solve_ms']['max'])}",
        f"  planner solve    median {_ms(s['planner_solve_ms']['median'])}, max {_ms(s['planner_solve_ms']['max'])} "
        f"({s['planner_solves']} solves)",
        f"  wall time        {s['wall_time_s']:.2f} s",
    ]
    if s.get("fuel_equiv_g") is not None:
        note = "" if s.get("fuel_status") == "ok" else f", {s.get('fuel_status')}"
        lines.insert(4, f"  equivalent fuel  {s['fuel_equiv_g']:.1f} g (gasoline {s['fuel_g']:.1f} g, battery "
                        f"{s['battery_kwh']:+.4f} kWh; FASTSim{note})")
    return "\n".join(lines)


def _ms(x) -> str:
    return "-" if x is None else f"{x:.2f} ms"


# -- compare ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class CompareResult:
    """All runs of a comparison and the aggregated table."""

    runs: list[dict]  # summaries
    table: list[dict]  # one row per controller
    text: str


METRICS = (
    ("wheel_energy_kwh_at_equal_final_speed", "energy_kwh"),
    ("travel_time_s", "time_s"),
    ("stops", "stops"),
)


def aggregate(runs: Sequence[dict], controllers: Sequence[str]) -> list[dict]:
    """Mean metrics per controller and mean per-seed relative difference against acc-only."""
    by = {(r["controller"], r["seed"]): r for r in runs}
    seeds = sorted({r["seed"] for r in runs})
    rows = []
    for c in controllers:
        mine = [by[(c, s)] for s in seeds if (c, s) in by]
        row = {"controller": c, "runs": len(mine),
               "completed": sum(r["completed"] for r in mine),
               "red_light_violations": sum(r["red_light_violations"] for r in mine),
               "collisions": sum(r["collisions"] for r in mine),
               "fallback_steps": sum(r["fallback_steps"] for r in mine)}
        gaps = [r["min_gap_m"] for r in mine if r["min_gap_m"] is not None]
        row["min_gap_m"] = min(gaps) if gaps else None
        for key, short in METRICS:
            vals = [float(r[key]) for r in mine]
            row[short] = float(np.mean(vals)) if vals else None
            if c != BASELINE and all((BASELINE, s) in by for s in seeds):
                rel = [(by[(c, s)][key] - by[(BASELINE, s)][key]) / by[(BASELINE, s)][key] * 100.0
                       for s in seeds if (c, s) in by and by[(BASELINE, s)][key]]
                row[f"{short}_vs_acc_only_pct"] = float(np.mean(rel)) if rel else None
                if rel:
                    row[f"{short}_vs_acc_only_pct_range"] = [float(np.min(rel)), float(np.max(rel))]
            else:
                row[f"{short}_vs_acc_only_pct"] = None
        rows.append(row)
    return rows


def add_bound_gaps(scenario: Scenario, runs: Sequence[dict], rows: list[dict]) -> dict:
    """Without traffic: each controller's gap to the clairvoyant bound at its own arrival time
    (:mod:`ecoacc.planning.bound`; free flow, the exact programs, yellow up to red; a run faster
    than the bound's grid allows is compared with the bound's fastest trip). Adds
    ``bound_energy_kwh`` and ``gap_to_bound_pct`` to every row (the mean over its runs) and
    returns what the bound was computed with. Adaptive signals' realised timing differs from
    their program, and so does an actuated signal's: their corridors get no bound (``note`` says
    so)."""
    from ecoacc.planning.bound import BoundGrid, clairvoyant_curve

    kinds = [k for k, has in (("adaptive", any(sg.adaptive for sg in scenario.signals)),
                              ("actuated", any(sg.control != "fixed" for sg in scenario.signals))) if has]
    if kinds:
        for row in rows:
            row["bound_energy_kwh"] = row["gap_to_bound_pct"] = None
        return {"note": f"no clairvoyant bound: the corridor has {' and '.join(kinds)} signals "
                        "(timing not known in advance)"}
    grid = BoundGrid()
    longest = max([float(r["travel_time_s"]) for r in runs if r["completed"]], default=0.0)
    curve = clairvoyant_curve(scenario, grid=grid, horizon_s=max(longest, scenario.eco.max_travel_time_s) + 10.0)
    if not math.isfinite(curve.fastest_arrival_s):
        for row in rows:
            row["bound_energy_kwh"] = row["gap_to_bound_pct"] = None
        return {"grid": dataclasses.asdict(grid), "fastest_arrival_s": None,
                "note": "no clairvoyant bound: no trip within the vehicle's limits reaches the terminal speed "
                        f"{curve.final_speed_mps:g} m/s at the road end (a lower limit too close to the end?)"}
    for row in rows:
        mine = [r for r in runs if r["controller"] == row["controller"] and r["completed"]]
        # E* is non-increasing in T, so a run faster than the grid's fastest trip (within its
        # grid error) is compared with E* there: still a lower bound on the run's energy
        bounds = [float(curve.energy_kwh_at_equal_final_speed_by(max(r["travel_time_s"], curve.fastest_arrival_s)))
                  for r in mine]
        gaps = [100.0 * (r["wheel_energy_kwh_at_equal_final_speed"] / b - 1.0)
                for r, b in zip(mine, bounds, strict=True) if 0.0 < b < math.inf]
        row["bound_energy_kwh"] = float(np.mean(bounds)) if bounds else None
        row["gap_to_bound_pct"] = float(np.mean(gaps)) if gaps else None
    parts = [f"{r['controller']} {r['gap_to_bound_pct']:+.1f}% (bound {r['bound_energy_kwh']:.4f} kWh)"
             for r in rows if r.get("gap_to_bound_pct") is not None]
    return {"grid": dataclasses.asdict(grid), "fastest_arrival_s": float(curve.fastest_arrival_s),
            "note": "gap to the clairvoyant bound at the controller's own arrival time: " + ", ".join(parts)}


def format_table(rows: Sequence[dict], *, traffic: str, n_seeds: int) -> str:
    def pct(x):
        return "" if x is None else f"{x:+.1f}%"

    head = (f"{'controller':<12} {'runs':>4} {'energy kWh':>11} {'vs ACC':>8} {'time s':>8} {'vs ACC':>8} "
            f"{'stops':>6} {'red':>4} {'coll':>5} {'done':>5}")
    out = [f"traffic={traffic}, {n_seeds} seed(s); energy = wheel energy at equal final speed", head, "-" * len(head)]
    for r in rows:
        out.append(
            f"{r['controller']:<12} {r['runs']:>4} {r['energy_kwh']:>11.4f} {pct(r['energy_kwh_vs_acc_only_pct']):>8} "
            f"{r['time_s']:>8.1f} {pct(r['time_s_vs_acc_only_pct']):>8} {r['stops']:>6.1f} "
            f"{r['red_light_violations']:>4} {r['collisions']:>5} {r['completed']:>5}"
        )
    return "\n".join(out)


def table_csv(rows: Sequence[dict]) -> str:
    keys = ["controller", "runs", "completed", "energy_kwh", "energy_kwh_vs_acc_only_pct", "time_s",
            "time_s_vs_acc_only_pct", "stops", "stops_vs_acc_only_pct", "red_light_violations", "collisions",
            "min_gap_m", "fallback_steps", "bound_energy_kwh", "gap_to_bound_pct"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for r in rows:
        w.writerow(["" if r.get(k) is None else r.get(k) for k in keys])
    return buf.getvalue()


def seed_independent(scenario: Scenario, traffic: str) -> bool:
    """Whether every seed gives the same trip: no traffic (``"none"``: no vehicles, no scripted
    events, no cut-ins, no radar) and fixed-time signals without random red extensions (the
    seed draws only those and the actuations of actuated signals)."""
    return traffic == "none" and all(s.control == "fixed" and not s.adaptive for s in scenario.signals)


@dataclass(frozen=True)
class CompareJob:
    """One run of a comparison (a :class:`~ecoacc.experiments.executor.Job`): the episode, its
    folder written by the worker, and back its summary (and, for the first seed, the episode
    drawn in compare.png). A bad option raises its ConfigError, in the caller's process too."""

    scenario: Scenario
    controller: str
    traffic: str
    seed: int
    lam: float | None
    reliability: float | None
    out_dir: str | None
    first_seed: bool

    @property
    def key(self) -> str:
        return f"{self.controller}_seed{self.seed}"

    @property
    def needs_own_process(self) -> bool:
        return self.traffic == "sumo"  # libsumo holds one simulation per process

    def run(self, context=None) -> dict:
        res = run_one(self.scenario, controller=self.controller, traffic=self.traffic, seed=self.seed,
                      lam=self.lam, reliability=self.reliability)
        if self.out_dir is not None:
            write_run(res, self.scenario, Path(self.out_dir) / self.key, figures=self.first_seed)
        # compare.png draws the first seed's trajectories: its summary, trace and red periods go back
        episode = dataclasses.replace(res, initial_plan=None, truth=None, evaluation=None, spat=(),
                                      surrounding=None) if self.first_seed else None
        return {"key": self.key, "summary": res.summary.to_dict(), "episode": episode}

    def error_record(self, message: str) -> dict:
        return {"key": self.key, "error": f"{self.key}: {message}"}  # its worker process died every time


def compare(scenario: Scenario, *, traffic: str, seeds: Sequence[int], lam: float | None = None,
            reliability: float | None = None, out_dir: Path | None = None,
            controllers: Sequence[str] | None = None,
            progress: Callable[[int, int, str], None] | None = None, workers: int = 1) -> CompareResult:
    """Run every controller on the same scenario, traffic and seeds; write per-run folders.

    Default controllers: eco-acc, acc-only, eco-offline, and SUMO's GLOSA with ``traffic="sumo"``.
    Where every seed gives the same trip (:func:`seed_independent`) only the first seed runs,
    and the table says so. ``progress(done, total, note)`` after each run.

    ``workers`` > 1 runs the trips on a local pool of that many processes
    (:func:`ecoacc.experiments.executor.run_local`; SUMO trips on a fresh process each). Every
    trip is determined by its scenario, controller, traffic and seed, so the results are those of
    ``workers=1`` to the last bit (``tests/experiments/test_compare_workers.py``); only the order
    of the ``progress`` calls follows the completions.
    """
    if workers < 1:
        raise ConfigError("workers", workers, "an integer >= 1")
    if controllers is None:
        controllers = controllers_for(traffic)
    asked = list(seeds)
    one_seed = seed_independent(scenario, traffic) and len(asked) > 1
    seeds = asked[:1] if one_seed else asked
    jobs = [CompareJob(scenario, c, traffic, seed, lam, reliability, None if out_dir is None else str(out_dir),
                       seed == seeds[0]) for seed in seeds for c in controllers]
    total = len(jobs)
    records: dict[str, dict] = {}

    def done(rec: dict) -> None:
        if "error" in rec:
            raise SimulatorError(rec["error"])
        from ecoacc.experiments.executor import WARNINGS_KEY
        from ecoacc.progress import forward_warnings

        forward_warnings(rec.get(WARNINGS_KEY), rec["key"])
        records[rec["key"]] = rec
        if progress is not None:
            s = rec["summary"]
            c, seed = rec["key"].rsplit("_seed", 1)
            progress(len(records), total, f"{c} seed {seed}: {s['travel_time_s']:.1f} s, "
                     f"{s['wheel_energy_kwh_at_equal_final_speed']:.3f} kWh at equal final speed, "
                     f"stops {s['stops']}")

    if workers == 1 or total == 1:  # in this process, one run after the other
        for job in jobs:
            done(job.run())
    else:
        from ecoacc.experiments.executor import run_local

        run_local(jobs, None, workers=min(workers, total), on_done=done)
    runs = [records[j.key]["summary"] for j in jobs]
    overlay = {j.controller: records[j.key]["episode"] for j in jobs if j.first_seed}
    rows = aggregate(runs, controllers)
    bound = add_bound_gaps(scenario, runs, rows) if traffic == "none" else None
    text = format_table(rows, traffic=traffic, n_seeds=len(seeds))
    if one_seed:
        text += (f"\none seed run for the {len(asked)} asked: without traffic and with fixed-time signals "
                 "every seed gives the same trip")
    if bound is not None:
        text += "\n" + bound["note"]
    if out_dir is not None:
        out = Path(out_dir)
        atomic_write_text(out / "compare.csv", table_csv(rows))
        atomic_write_text(out / "compare.txt", text + "\n")
        atomic_write_text(out / "scenario.toml", scenario_to_toml(scenario))
        from ecoacc.plotting.base import save_png
        from ecoacc.plotting.trip import compare_figure

        save_png(compare_figure(runs, scenario, overlay), out / "compare.png")
        atomic_write_text(out / "compare.json", to_json({
            "scenario": scenario.name, "traffic": traffic, "seeds": list(seeds), "seeds_asked": asked,
            "lambda": lam if lam is not None else scenario.eco.lam,
            "reliability": reliability if reliability is not None else scenario.eco.reliability,
            "controllers": list(controllers), "table": rows, "runs": runs, "ecoacc_version": __version__,
            "bound": bound,
        }))
    return CompareResult(runs=runs, table=rows, text=text)
