"""Parameter sweeps: every (controller, traffic, lambda, seed) closed-loop run, resumable.

Layout of a sweep folder ``DIR``::

    DIR/scenario.toml         the scenario every run used (a resume must use the same one)
    DIR/runs/<key>.json       one record per finished run, written atomically when it finishes
    DIR/sweep.json, .csv      aggregated at the end (all records, and a table per configuration)

A record is ``{"key", "controller", "traffic", "lambda", "seed", "status", "summary"}`` with
``status`` ``"ok"``, or ``"error"`` with ``error`` and ``traceback`` instead of ``summary``: a
crashing run is recorded and the sweep goes on. Records already on disk are skipped, so an
interrupted sweep (Ctrl-C, a killed job) resumes where it stopped, losing and repeating nothing.

Execution (:mod:`ecoacc.experiments.executor`; every :class:`RunSpec` is a
:class:`~ecoacc.experiments.executor.Job`): a local pool of spawned processes, each running one
simulation at a time, recycled after every run with SUMO traffic (libsumo holds one simulation
per process); with ``scheduler`` (a ``tcp://`` address, a :class:`distributed.Client` or a
``LocalCluster``) the runs go to Dask workers instead (``pip install 'ecoacc[cluster]'``); the
records are written here, by the submitting process. ``acc-only`` ignores lambda, so it runs once
per (traffic, seed) with the scenario's lambda, not once per lambda.
"""

from __future__ import annotations

import csv
import io
import json
import os
import time
import traceback
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ecoacc import __version__
from ecoacc.choices import CONTROLLERS, PROCESS_EXCLUSIVE_TRAFFIC, TRAFFIC_MODES
from ecoacc.config.scenario import Scenario, scenario_to_toml
from ecoacc.errors import ConfigError
from ecoacc.experiments.executor import WARNINGS_KEY, run_jobs
from ecoacc.experiments.runs import run_one
from ecoacc.io import atomic_write_text, to_json
from ecoacc.progress import ProgressBar, forward_warnings

LAMBDA_FREE_CONTROLLERS = ("acc-only",)  # their runs do not depend on lambda
#: Summary fields that measure the computer, not the simulation (excluded when comparing runs).
TIMING_FIELDS = ("wall_time_s", "mpc_solve_ms", "planner_solve_ms", "deadline_misses")
CSV_FIELDS = (
    "key",
    "status",
    "controller",
    "traffic",
    "lambda",
    "seed",
    "completed",
    "travel_time_s",
    "wheel_energy_kwh",
    "wheel_energy_kwh_at_equal_final_speed",
    "fuel_equiv_g",
    "fuel_g",
    "battery_kwh",
    "soc_start",
    "soc_end",
    "stops",
    "mean_speed_mps",
    "std_speed_mps",
    "red_light_violations",
    "collisions",
    "fallback_steps",
    "wall_time_s",
    "error",
)
TABLE_METRICS = (
    "travel_time_s",
    "wheel_energy_kwh",
    "wheel_energy_kwh_at_equal_final_speed",
    "fuel_equiv_g",
    "stops",
)


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run of a sweep."""

    controller: str
    traffic: str
    lam: float | None  # None: the scenario's lambda
    seed: int

    @property
    def key(self) -> str:
        """File-name-safe, unique id: ``eco-acc_builtin_lam50.0_seed3`` (``lam-`` for None)."""
        lam = "-" if self.lam is None else repr(float(self.lam))
        return f"{self.controller}_{self.traffic}_lam{lam}_seed{int(self.seed)}"

    @property
    def needs_own_process(self) -> bool:
        """A SUMO run needs a process of its own (libsumo holds one simulation per process)."""
        return self.traffic in PROCESS_EXCLUSIVE_TRAFFIC

    def run(self, scenario: Scenario) -> dict:
        """Run it and return its record (:func:`execute`)."""
        return execute(scenario, self)

    def error_record(self, message: str) -> dict:
        """The record of a run that could not be executed."""
        rec = self.fields()
        rec.update(status="error", error=message, traceback="", elapsed_s=None, pid=None)
        return rec

    def fields(self) -> dict:
        return {
            "key": self.key,
            "controller": self.controller,
            "traffic": self.traffic,
            "lambda": self.lam,
            "seed": int(self.seed),
        }


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did: every record (old and new) and the aggregated table."""

    out_dir: Path
    records: list[dict]  # one per RunSpec, in sweep order
    table: list[dict]  # one row per (controller, traffic, lambda)
    ran: int  # runs executed in this call
    skipped: int  # records found on disk (resume)
    errors: int  # records with status "error"
    wall_time_s: float


def sweep_specs(
    *,
    lambdas: Sequence[float | None],
    seeds: Sequence[int],
    traffic: Sequence[str] | str,
    controllers: Sequence[str],
) -> list[RunSpec]:
    """Every combination, in a stable order (lambda-free controllers once per traffic and seed)."""
    traffics = [traffic] if isinstance(traffic, str) else list(traffic)
    for t in traffics:
        if t not in TRAFFIC_MODES:
            raise ConfigError("traffic", t, "one of " + ", ".join(TRAFFIC_MODES))
    for c in controllers:
        if c not in CONTROLLERS:
            raise ConfigError("controllers", c, "one of " + ", ".join(CONTROLLERS))
    if not lambdas:
        raise ConfigError(
            "lambdas", list(lambdas), "at least one value (None: the scenario's lambda)"
        )
    if not seeds:
        raise ConfigError("seeds", list(seeds), "at least one seed")
    specs: list[RunSpec] = []
    for t in traffics:
        for c in controllers:
            lams: Iterable[float | None] = [None] if c in LAMBDA_FREE_CONTROLLERS else lambdas
            for lam in lams:
                for s in seeds:
                    specs.append(RunSpec(c, t, None if lam is None else float(lam), int(s)))
    seen: set[str] = set()
    return [sp for sp in specs if not (sp.key in seen or seen.add(sp.key))]


def execute(scenario: Scenario, spec: RunSpec) -> dict:
    """Run one spec and return its record; never raises for a failing run (worker entry point)."""
    rec = spec.fields()
    t0 = time.perf_counter()
    try:
        res = run_one(
            scenario, controller=spec.controller, traffic=spec.traffic, seed=spec.seed, lam=spec.lam
        )
        rec.update(
            status="ok",
            summary=json.loads(to_json(res.summary.to_dict())),
            crossings=signal_crossings(scenario, res.trace.array("t_s"), res.trace.array("s_m")),
        )
    except Exception as exc:  # recorded, the sweep goes on
        rec.update(
            status="error", error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc()
        )
    rec["elapsed_s"] = time.perf_counter() - t0
    rec["pid"] = os.getpid()
    return rec


def signal_crossings(scenario: Scenario, t_s: np.ndarray, s_m: np.ndarray) -> list[dict]:
    """When the ego crossed each stop line and in which signal cycle (its green window).

    The cycle index ``n`` counts cycles of the signal's program (:class:`SignalTimeline`); two
    runs that cross a signal with the same ``n`` used the same green window. ``None`` when the
    run ended before the stop line.
    """
    from ecoacc.models.signals import SignalTimeline

    out = []
    for i, sig in enumerate(scenario.signals):
        k = int(np.searchsorted(s_m, sig.position_m))
        if k == 0 or k >= len(s_m):
            out.append({"signal_index": i, "t_s": None, "cycle": None})
            continue
        w = (sig.position_m - s_m[k - 1]) / max(s_m[k] - s_m[k - 1], 1e-12)
        t = float(t_s[k - 1] + w * (t_s[k] - t_s[k - 1]))
        out.append({"signal_index": i, "t_s": t, "cycle": int(SignalTimeline(sig).cycle_index(t))})
    return out


def _load_done(runs_dir: Path, *, retry_errors: bool) -> dict[str, dict]:
    done = {}
    for p in runs_dir.glob("*.json"):
        try:
            rec = json.loads(p.read_text("utf-8"))
        except (OSError, ValueError):
            continue  # unreadable: run it again (atomic writes make this unlikely)
        if rec.get("key") == p.stem and (rec.get("status") == "ok" or not retry_errors):
            done[p.stem] = rec
    return done


def run_sweep(
    scenario: Scenario,
    *,
    lambdas: Sequence[float | None],
    seeds: Sequence[int],
    traffic: Sequence[str] | str = "builtin",
    controllers: Sequence[str] = ("eco-acc", "acc-only"),
    out_dir: Path,
    scheduler=None,
    workers: int | None = None,
    progress: bool = True,
    retry_errors: bool = False,
) -> SweepResult:
    """Run every (controller, traffic, lambda, seed) combination; resumable (see module docstring).

    Parameters
    ----------
    lambdas : sequence of float or None
        Values of the planner's lambda (paper eq. 7); None means the scenario's.
    traffic : str or sequence of str
        ``none`` / ``builtin`` / ``sumo``, one or several.
    out_dir : Path
        Sweep folder; existing records there are skipped.
    scheduler : str, distributed.Client or cluster, optional
        Run on Dask instead of the local process pool.
    workers : int, optional
        Local pool size (default: the number of CPUs). Ignored with ``scheduler``.
    retry_errors : bool
        Run again the records on disk whose status is ``"error"``.

    Raises
    ------
    ConfigError
        For bad options, or when ``out_dir`` holds a sweep of another scenario.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    specs = sweep_specs(lambdas=lambdas, seeds=seeds, traffic=traffic, controllers=controllers)
    workers = int(workers) if workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise ConfigError("workers", workers, "an integer >= 1")
    scen_text = scenario_to_toml(scenario)
    scen_path = out / "scenario.toml"
    if scen_path.exists() and scen_path.read_text("utf-8") != scen_text:
        raise ConfigError(
            "out_dir",
            str(out),
            f"a new folder, or one whose scenario.toml is this scenario's "
            f"({scen_path} holds another scenario)",
        )
    atomic_write_text(scen_path, scen_text)
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    done = _load_done(runs_dir, retry_errors=retry_errors)
    todo = [sp for sp in specs if sp.key not in done]
    bar = ProgressBar(len(specs), desc="sweep", unit="runs", initial=len(specs) - len(todo), enabled=progress)
    records = dict(done)

    def on_done(rec: dict) -> None:
        rec["ecoacc_version"] = __version__
        atomic_write_text(runs_dir / f"{rec['key']}.json", to_json(rec))
        records[rec["key"]] = rec
        forward_warnings(rec.get(WARNINGS_KEY), rec["key"])
        status = "ok" if rec["status"] == "ok" else "ERROR " + rec.get("error", "")[:80]
        bar.update(note=f"{rec['key']} {status}")

    try:
        run_jobs(todo, scenario, on_done=on_done, scheduler=scheduler, workers=workers)
    finally:
        bar.close()
    ordered = [records[sp.key] for sp in specs if sp.key in records]
    table = aggregate_records(ordered)
    atomic_write_text(out / "sweep.csv", records_csv(ordered))
    atomic_write_text(
        out / "sweep.json",
        to_json(
            {
                "scenario": scenario.name,
                "lambdas": list(lambdas),
                "seeds": [int(s) for s in seeds],
                "traffic": [traffic] if isinstance(traffic, str) else list(traffic),
                "controllers": list(controllers),
                "table": table,
                "runs": ordered,
                "ecoacc_version": __version__,
            }
        ),
    )
    return SweepResult(
        out_dir=out,
        records=ordered,
        table=table,
        ran=len(todo),
        skipped=len(specs) - len(todo),
        errors=sum(r["status"] != "ok" for r in ordered),
        wall_time_s=time.perf_counter() - t0,
    )


def aggregate_records(records: Sequence[dict]) -> list[dict]:
    """Mean and std of the metrics per (controller, traffic, lambda), over the ok runs."""
    groups: dict[tuple, list[dict]] = {}
    for r in records:
        groups.setdefault((r["controller"], r["traffic"], r["lambda"]), []).append(r)
    rows = []
    for (c, t, lam), recs in groups.items():
        ok = [r["summary"] for r in recs if r["status"] == "ok"]
        row = {
            "controller": c,
            "traffic": t,
            "lambda": lam if lam is not None else (ok[0]["lambda"] if ok else None),
            "runs": len(recs),
            "errors": len(recs) - len(ok),
            "completed": sum(bool(s["completed"]) for s in ok),
        }
        for m in TABLE_METRICS:
            vals = [s[m] for s in ok if s.get(m) is not None]
            row[m] = float(np.mean(vals)) if vals else None
            row[f"{m}_std"] = float(np.std(vals)) if vals else None
        rows.append(row)
    return rows


def records_csv(records: Sequence[dict]) -> str:
    """One row per run (CSV_FIELDS)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_FIELDS)
    for r in records:
        s = r.get("summary") or {}
        row = []
        for k in CSV_FIELDS:
            v = (
                r.get(k, s.get(k))
                if k in ("key", "status", "controller", "traffic", "seed", "error")
                else s.get(k)
            )
            if k == "lambda":
                v = s.get("lambda", r.get("lambda"))
            row.append("" if v is None else v)
        w.writerow(row)
    return buf.getvalue()


def strip_timing(summary: dict) -> dict:
    """``summary`` without the fields that measure the computer (:data:`TIMING_FIELDS`)."""
    return {k: v for k, v in summary.items() if k not in TIMING_FIELDS}
