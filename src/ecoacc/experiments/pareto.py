"""Fig. 7 of the paper: the Pareto front of wheel energy against travel time over lambda.

:func:`fig7_pareto` sweeps the planner's travel-time weight lambda (paper eq. 4) with and
without traffic (:func:`~ecoacc.experiments.sweep.run_sweep`, resumable), plots wheel energy
against travel time with ACC-only for reference, and :func:`find_jump` finds the jump between
the two clusters (the paper's: between lambda 65 and 70) and explains it by the green windows
the runs crossed: the windows are discrete, so the trade-off jumps.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.experiments.experiment_output import ExperimentResult, scenario_or_default, write_experiment
from ecoacc.plotting.base import new_figure

PAPER_JUMP_LAMBDAS = (65.0, 70.0)  # §IV-B: the jump between the two clusters of Fig. 7
PAPER_WHEEL_ENERGY_REDUCTION_PCT = 32.91  # [%] §IV-B
# [-] the paper's 65/70 and small values: on arcadia without traffic the jump is between 0.1 and 0.2
DEFAULT_LAMBDAS = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 65.0, 70.0, 100.0, 200.0)
JUMP_FACTOR = 3.0  # a time gap this many times the median gap between neighbours is a jump


def find_jump(points: Sequence[dict]) -> dict | None:
    """The largest travel-time gap between neighbouring lambdas, if it stands out.

    ``points``: ``{"lambda", "travel_time_s", "wheel_energy_kwh", "windows"}`` (windows: the
    green-window index per signal, or None) of one traffic mode, any order. A jump is a gap
    larger than :data:`JUMP_FACTOR` times the median gap; the signals whose window changed
    explain it.
    """
    pts = sorted(points, key=lambda p: p["lambda"])
    if len(pts) < 3:
        return None
    gaps = [
        abs(b["travel_time_s"] - a["travel_time_s"]) for a, b in zip(pts, pts[1:], strict=False)
    ]
    k = int(np.argmax(gaps))
    median = float(np.median(gaps))
    if gaps[k] <= max(JUMP_FACTOR * median, 1.0):
        return None
    a, b = pts[k], pts[k + 1]
    changed = []
    if a.get("windows") and b.get("windows"):
        for i, (wa, wb) in enumerate(zip(a["windows"], b["windows"], strict=True)):
            if wa != wb:
                changed.append({"signal_index": i, "window_before": wa, "window_after": wb})
    text = (
        f"between lambda={a['lambda']:g} and lambda={b['lambda']:g} the travel time changes by "
        f"{b['travel_time_s'] - a['travel_time_s']:+.1f} s and the wheel energy by "
        f"{b['wheel_energy_kwh'] - a['wheel_energy_kwh']:+.4f} kWh"
    )
    if changed:
        text += (
            "; the ego crosses "
            + ", ".join(
                f"signal {c['signal_index'] + 1} in green window {c['window_after']} "
                f"instead of {c['window_before']}"
                for c in changed
            )
            + " (the crossing windows are discrete, so the trade-off jumps)"
        )
    return {
        "lambda_before": a["lambda"],
        "lambda_after": b["lambda"],
        "travel_time_gap_s": gaps[k],
        "median_gap_s": median,
        "changed_windows": changed,
        "explanation": text,
    }


def fig7_pareto(
    scenario: Scenario | None = None,
    out_dir: Path = Path("fig7_pareto"),
    *,
    lambdas: Sequence[float] = DEFAULT_LAMBDAS,
    seeds: Sequence[int] = (0,),
    traffic: Sequence[str] = ("builtin", "none"),
    scheduler=None,
    workers: int | None = None,
    progress: bool = False,
) -> ExperimentResult:
    """Wheel energy vs travel time over ``lambdas`` (paper Fig. 7), via :func:`run_sweep`.

    The runs are kept in ``out_dir/sweep`` (resumable). With several seeds each point is the
    mean over seeds and the windows are the first seed's.
    """
    from ecoacc.experiments.sweep import run_sweep

    # the paper's weighting: eq. 4 alone (no time budget, which would pin every lambda to it,
    # and no energy term)
    sc = scenario_or_default(scenario).with_eco(trade_off="lambda", energy_weight=0.0)
    sw = run_sweep(
        sc,
        lambdas=lambdas,
        seeds=seeds,
        traffic=traffic,
        controllers=("eco-acc", "acc-only"),
        out_dir=Path(out_dir) / "sweep",
        scheduler=scheduler,
        workers=workers,
        progress=progress,
    )
    rows, groups = [], {}
    for r in sw.records:
        if r["status"] != "ok":
            continue
        s = r["summary"]
        windows = [c["cycle"] for c in r.get("crossings", [])]
        rows.append(
            {
                "controller": r["controller"],
                "traffic": r["traffic"],
                "lambda": s["lambda"],
                "seed": r["seed"],
                "travel_time_s": s["travel_time_s"],
                "wheel_energy_kwh": s["wheel_energy_kwh"],
                "fuel_equiv_g": s.get("fuel_equiv_g"),
                "stops": s["stops"],
                "completed": s["completed"],
                "windows": " ".join("-" if w is None else str(w) for w in windows),
            }
        )
        g = groups.setdefault(
            (r["controller"], r["traffic"], s["lambda"]), {"runs": [], "windows": windows}
        )
        g["runs"].append(s)
    points = []
    for (c, t, lam), g in groups.items():
        points.append(
            {
                "controller": c,
                "traffic": t,
                "lambda": lam,
                "travel_time_s": float(np.mean([s["travel_time_s"] for s in g["runs"]])),
                "wheel_energy_kwh": float(np.mean([s["wheel_energy_kwh"] for s in g["runs"]])),
                "windows": g["windows"],
                "runs": len(g["runs"]),
            }
        )
    jumps = {
        t: find_jump([p for p in points if p["controller"] == "eco-acc" and p["traffic"] == t])
        for t in ([traffic] if isinstance(traffic, str) else traffic)
    }
    data = {
        "experiment": "fig7_pareto",
        "scenario": sc.name,
        "lambdas": list(lambdas),
        "seeds": list(seeds),
        "points": points,
        "jumps": jumps,
        "errors": sw.errors,
        "paper_jump_lambdas": list(PAPER_JUMP_LAMBDAS),
        "paper_wheel_energy_reduction_pct": PAPER_WHEEL_ENERGY_REDUCTION_PCT,
    }
    fig = new_figure((8, 5.5), layout=None)
    ax = fig.subplots()
    markers = {"builtin": "o", "sumo": "o", "none": "s"}
    for t in sorted({p["traffic"] for p in points}):
        eco = sorted(
            (p for p in points if p["controller"] == "eco-acc" and p["traffic"] == t),
            key=lambda p: p["lambda"],
        )
        if eco:
            ax.plot(
                [p["travel_time_s"] for p in eco],
                [p["wheel_energy_kwh"] for p in eco],
                ls=":",
                lw=0.8,
                color="tab:red" if t != "none" else "tab:purple",
                marker=markers.get(t, "o"),
                label=f"ECO-ACC, traffic {t}",
            )
            for p in eco:
                ax.annotate(
                    f"{p['lambda']:g}",
                    (p["travel_time_s"], p["wheel_energy_kwh"]),
                    fontsize=7,
                    xytext=(3, 3),
                    textcoords="offset points",
                )
        for p in points:
            if p["controller"] == "acc-only" and p["traffic"] == t:
                ax.plot(
                    p["travel_time_s"],
                    p["wheel_energy_kwh"],
                    marker="*",
                    ms=14,
                    ls="",
                    color="tab:blue" if t != "none" else "tab:cyan",
                    label=f"ACC-only, traffic {t}",
                )
    ax.set_xlabel("travel time [s]")
    ax.set_ylabel("wheel energy [kWh]")
    ax.set_title(
        f"{sc.name}: Pareto over lambda (labels), max travel time {sc.eco.max_travel_time_s:g} s"
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return write_experiment(out_dir, "fig7_pareto", data, rows, fig)
