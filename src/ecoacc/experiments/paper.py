"""The paper's experiments (Bae et al. 2019, §IV, Figs. 6-9), one function each.

Each function runs the closed loop on a scenario (default: the embedded ``arcadia``), writes
``<name>.json`` (the numbers, with the paper's for comparison), ``<name>.csv`` (the plotted
data) and ``<name>.png`` (headless matplotlib Agg) into ``out_dir`` and returns an
:class:`ExperimentResult`.

- :func:`fig6_cumulative_fuel`: cumulative equivalent fuel over time, ECO-ACC vs ACC-only, as an
  area chart, with the relative reduction (paper: 41.0 %).
- :func:`fig7_pareto` (:mod:`ecoacc.experiments.pareto`): wheel energy vs travel time over a
  list of lambda, ECO-ACC with and without traffic, plus ACC-only; finds the "jump" between
  clusters and explains it by the green windows the runs crossed (paper: between lambda 65
  and 70).
- :func:`fig7_torque_soc`: wheel torque and battery SOC over time (paper Fig. 7).
- :func:`fig8_speed_time`: speed and travel time over distance with the red periods (Fig. 8).
- :func:`fig9_online_offline`: speed profiles of online/offline planning with/without traffic
  (Fig. 9; the paper's offline run with traffic got stranded).

The equivalent fuel comes from FASTSim (:mod:`ecoacc.fuel`); without FASTSim its
numbers are null and the figures that need it say so in the JSON.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.experiments.experiment_output import ExperimentResult, pct_less, scenario_or_default, write_experiment
from ecoacc.experiments.pareto import fig7_pareto
from ecoacc.experiments.runs import run_one
from ecoacc.fuel import fuel_for_trace_of_run
from ecoacc.plotting.base import CONTROLLER_COLORS, new_figure
from ecoacc.plotting.runs import draw_red_bars, plot_run_speed_time
from ecoacc.sim.loop import EpisodeResult

PAPER_FUEL_REDUCTION_PCT = 41.0  # [%] Fig. 6, ECO-ACC vs ACC-only, with traffic
PAPER_BATTERY_EQUIV_G = {"eco-acc": 0.618, "acc-only": 0.556}  # [g] §IV-C
PAPER_EXTRA_TIME_WITH_TRAFFIC_S = 50.0  # [s] §IV-E, online with vs without traffic
PAPER_SPEED_MEAN_STD_REDUCTION_MPS = (0.73, 1.16)  # [m/s] §IV-D


# -- Fig. 6 -----------------------------------------------------------------------------------
def fig6_cumulative_fuel(
    scenario: Scenario | None = None,
    out_dir: Path = Path("fig6"),
    *,
    seeds: Sequence[int] = (0,),
    traffic: str = "builtin",
) -> ExperimentResult:
    """Cumulative equivalent fuel over time, ECO-ACC vs ACC-only (paper Fig. 6).

    The chart shows the first seed; the JSON has every seed and the mean reduction.
    """
    sc = scenario_or_default(scenario)
    per_seed, rows, curves = [], [], {}
    for seed in seeds:
        entry = {"seed": int(seed)}
        for c in ("eco-acc", "acc-only"):
            res = run_one(sc, controller=c, traffic=traffic, seed=seed)
            f = fuel_for_trace_of_run(res.trace, sc)
            entry[c] = {
                "fuel_equiv_g": f.fuel_equiv_g,
                "fuel_g": f.fuel_g,
                "battery_kwh": f.battery_kwh,
                "soc_start": f.soc_start,
                "soc_end": f.soc_end,
                "travel_time_s": res.summary.travel_time_s,
                "wheel_energy_kwh": res.summary.wheel_energy_kwh,
                "fuel_status": f.status,
                "fuel_message": f.message,
            }
            if seed == seeds[0] and f.cumulative is not None:
                curves[c] = f.cumulative
                rows += [
                    {"controller": c, "t_s": float(t), "fuel_g": float(a), "fuel_equiv_g": float(b)}
                    for t, a, b in zip(*f.cumulative, strict=True)
                ]
        entry["reduction_pct"] = pct_less(
            entry["eco-acc"]["fuel_equiv_g"], entry["acc-only"]["fuel_equiv_g"]
        )
        per_seed.append(entry)
    reds = [e["reduction_pct"] for e in per_seed if e["reduction_pct"] is not None]
    data = {
        "experiment": "fig6_cumulative_fuel",
        "scenario": sc.name,
        "traffic": traffic,
        "runs": per_seed,
        "reduction_pct_mean": float(np.mean(reds)) if reds else None,
        "reduction_pct_range": [float(min(reds)), float(max(reds))] if reds else None,
        "paper_reduction_pct": PAPER_FUEL_REDUCTION_PCT,
        "note": "equivalent fuel = fuel + battery energy at 33.7 kWh/gal (FASTSim, Sonata PHEV)",
    }
    fig = new_figure((9, 4), layout=None)
    ax = fig.subplots()
    first = per_seed[0]
    if curves:
        for c in ("acc-only", "eco-acc"):  # the larger area behind
            t, _, eq = curves[c]
            label = f"{c}: {eq[-1]:.1f} g"
            if c == "eco-acc" and first["reduction_pct"] is not None:
                label += f" ({-first['reduction_pct']:+.1f} %)"
            ax.fill_between(t, 0.0, eq, color=CONTROLLER_COLORS[c], alpha=0.45, label=label, step=None)
            ax.plot(t, eq, color=CONTROLLER_COLORS[c], lw=1.0)
        ax.legend(loc="upper left")
    else:
        ax.text(
            0.5,
            0.5,
            first["eco-acc"]["fuel_message"],
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("cumulative equivalent fuel [g]")
    ax.set_title(
        f"{sc.name}: cumulative equivalent fuel, traffic {traffic}, seed {first['seed']} "
        f"(paper: -{PAPER_FUEL_REDUCTION_PCT:.1f} %)"
    )
    ax.grid(alpha=0.3)
    return write_experiment(out_dir, "fig6_cumulative_fuel", data, rows, fig)


# -- Fig. 7 (torque and SOC) ------------------------------------------------------------------
def fig7_torque_soc(
    scenario: Scenario | None = None,
    out_dir: Path = Path("fig7_torque_soc"),
    *,
    seed: int = 0,
    traffic: str = "builtin",
) -> ExperimentResult:
    """Wheel torque (top) and battery SOC (bottom) of ECO-ACC and ACC-only (paper Fig. 7)."""
    sc = scenario_or_default(scenario)
    fig = new_figure((9, 6), layout=None)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    data = {
        "experiment": "fig7_torque_soc",
        "scenario": sc.name,
        "traffic": traffic,
        "seed": seed,
        "paper_battery_equiv_g": PAPER_BATTERY_EQUIV_G,
    }
    rows = []
    for c in ("acc-only", "eco-acc"):
        res = run_one(sc, controller=c, traffic=traffic, seed=seed)
        f = fuel_for_trace_of_run(res.trace, sc)
        t, tq = res.trace.array("t_s"), res.trace.array("wheel_torque_nm")
        ax1.plot(t, tq, lw=0.7, color=CONTROLLER_COLORS[c], label=c)
        if f.soc_trace is not None:
            ax2.plot(f.soc_trace[0], 100.0 * f.soc_trace[1], color=CONTROLLER_COLORS[c], label=c)
            soc_at = np.interp(t, *f.soc_trace)
        else:
            soc_at = np.full_like(t, np.nan)
        from ecoacc.fuel import GASOLINE_G_PER_KWH

        data[c] = {
            "torque_rms_nm": float(np.sqrt(np.mean(tq**2))),
            "torque_max_nm": float(tq.max()),
            "torque_min_nm": float(tq.min()),
            "soc_start": f.soc_start,
            "soc_end": f.soc_end,
            "battery_kwh": f.battery_kwh,
            "fuel_g": f.fuel_g,
            "fuel_equiv_g": f.fuel_equiv_g,
            "battery_equiv_g": None
            if f.battery_kwh is None
            else f.battery_kwh * GASOLINE_G_PER_KWH,
            "fuel_status": f.status,
            "fuel_message": f.message,
        }
        rows += [
            {"controller": c, "t_s": float(a), "wheel_torque_nm": float(b), "soc": float(s)}
            for a, b, s in zip(t, tq, soc_at, strict=True)
        ]
    ax1.axhline(0.0, color="k", lw=0.5)
    ax1.set_ylabel("wheel torque [N m]")
    ax1.legend(loc="upper right")
    ax2.set_ylabel("SOC [%]")
    ax2.set_xlabel("time [s]")
    ax1.set_title(f"{sc.name}: torque and SOC, traffic {traffic}, seed {seed}")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return write_experiment(out_dir, "fig7_torque_soc", data, rows, fig)


# -- Fig. 8 -----------------------------------------------------------------------------------
def fig8_speed_time(
    scenario: Scenario | None = None,
    out_dir: Path = Path("fig8"),
    *,
    seed: int = 0,
    traffic: str = "builtin",
) -> ExperimentResult:
    """Speed and travel time over distance with the red periods, ECO-ACC vs ACC-only (Fig. 8).

    Also writes the per-controller run figure of :mod:`ecoacc.plotting.runs`.
    """
    sc = scenario_or_default(scenario)
    runs = {
        c: run_one(sc, controller=c, traffic=traffic, seed=seed) for c in ("eco-acc", "acc-only")
    }
    out = Path(out_dir)
    extra = []
    for c, res in runs.items():
        p = out / f"fig8_{c}.png"
        plot_run_speed_time(res, sc, p)
        extra.append(p)
    fig = new_figure((9, 7), layout=None)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    rows, data = (
        [],
        {
            "experiment": "fig8_speed_time",
            "scenario": sc.name,
            "traffic": traffic,
            "seed": seed,
            "paper_speed_mean_std_reduction_mps": list(PAPER_SPEED_MEAN_STD_REDUCTION_MPS),
        },
    )
    t_max = max(float(r.trace.array("t_s")[-1]) for r in runs.values())
    draw_red_bars(ax2, sc, runs["eco-acc"].red_windows, t_max + 20.0)
    for c, res in runs.items():
        s, t, v = (res.trace.array(k) for k in ("s_m", "t_s", "v_mps"))
        ax1.plot(s, v, color=CONTROLLER_COLORS[c], lw=1.0, label=c)
        ax2.plot(s, t, color=CONTROLLER_COLORS[c], lw=1.2, label=c)
        moving = v[np.argmax(v > 1.0) :] if np.any(v > 1.0) else v
        sm = res.summary.to_dict()
        data[c] = {
            "travel_time_s": sm["travel_time_s"],
            "stops": sm["stops"],
            "mean_speed_mps": sm["mean_speed_mps"],
            "std_speed_mps": sm["std_speed_mps"],
            "min_speed_after_start_mps": float(moving.min()),
            "red_light_violations": sm["red_light_violations"],
            "completed": sm["completed"],
        }
        rows += [
            {"controller": c, "s_m": float(a), "t_s": float(b), "v_mps": float(x)}
            for a, b, x in zip(s, t, v, strict=True)
        ]
    data["mean_speed_reduction_mps"] = (
        data["acc-only"]["mean_speed_mps"] - data["eco-acc"]["mean_speed_mps"]
    )
    data["std_speed_reduction_mps"] = (
        data["acc-only"]["std_speed_mps"] - data["eco-acc"]["std_speed_mps"]
    )
    ax1.set_ylabel("speed [m/s]")
    ax1.legend(loc="lower right")
    ax2.set_xlabel("distance [m]")
    ax2.set_ylabel("time [s]")
    ax2.set_ylim(0, t_max + 20.0)
    ax2.legend(loc="upper left")
    ax1.set_title(
        f"{sc.name}: speed and travel time, traffic {traffic}, seed {seed} (red: red periods)"
    )
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    res = write_experiment(out_dir, "fig8_speed_time", data, rows, fig)
    return ExperimentResult(res.name, res.files + extra, res.data)


# -- Fig. 9 -----------------------------------------------------------------------------------
FIG9_CASES = (  # (label, controller, traffic): paper's green, purple, orange + offline with traffic
    ("online, traffic", "eco-acc", "traffic"),
    ("online, no traffic", "eco-acc", "none"),
    ("offline, no traffic", "eco-offline", "none"),
    ("offline, traffic", "eco-offline", "traffic"),
    ("ACC-only, traffic", "acc-only", "traffic"),
)
FIG9_STYLE = {
    "online, traffic": ("tab:green", "-"),
    "online, no traffic": ("tab:purple", "-"),
    "offline, no traffic": ("tab:orange", "--"),
    "offline, traffic": ("tab:brown", "-."),
    "ACC-only, traffic": ("tab:blue", ":"),
}


def fig9_online_offline(
    scenario: Scenario | None = None,
    out_dir: Path = Path("fig9"),
    *,
    seed: int = 0,
    traffic: str = "builtin",
) -> ExperimentResult:
    """Speed over distance: online/offline planning with/without traffic, and ACC-only (Fig. 9)."""
    sc = scenario_or_default(scenario)
    fig = new_figure((9, 4.5), layout=None)
    ax = fig.subplots()
    data = {
        "experiment": "fig9_online_offline",
        "scenario": sc.name,
        "traffic": traffic,
        "seed": seed,
        "paper_extra_time_with_traffic_s": PAPER_EXTRA_TIME_WITH_TRAFFIC_S,
        "cases": {},
    }
    rows = []
    runs: dict[str, EpisodeResult] = {}
    for label, c, tr in FIG9_CASES:
        res = run_one(sc, controller=c, traffic=traffic if tr == "traffic" else "none", seed=seed)
        runs[label] = res
        s, t, v = (res.trace.array(k) for k in ("s_m", "t_s", "v_mps"))
        sm = res.summary.to_dict()
        color, ls = FIG9_STYLE[label]
        ax.plot(
            s,
            v,
            color=color,
            ls=ls,
            lw=1.1,
            label=f"{label}: {sm['travel_time_s']:.0f} s"
            + ("" if sm["completed"] else " (did not finish)"),
        )
        data["cases"][label] = {
            "controller": c,
            "traffic": traffic if tr == "traffic" else "none",
            "travel_time_s": sm["travel_time_s"],
            "completed": sm["completed"],
            "distance_m": sm["distance_m"],
            "stops": sm["stops"],
            "red_light_violations": sm["red_light_violations"],
            "collisions": sm["collisions"],
            "fallback_steps": sm["fallback_steps"],
        }
        rows += [
            {"case": label, "s_m": float(a), "t_s": float(b), "v_mps": float(x)}
            for a, b, x in zip(s, t, v, strict=True)
        ]
    cs = data["cases"]
    data["extra_time_online_with_traffic_s"] = (
        cs["online, traffic"]["travel_time_s"] - cs["online, no traffic"]["travel_time_s"]
    )
    on, off = runs["online, no traffic"], runs["offline, no traffic"]
    grid = np.linspace(0.0, min(on.trace.array("s_m")[-1], off.trace.array("s_m")[-1]), 200)
    data["online_vs_offline_no_traffic_rms_mps"] = float(
        np.sqrt(
            np.mean(
                (
                    np.interp(grid, on.trace.array("s_m"), on.trace.array("v_mps"))
                    - np.interp(grid, off.trace.array("s_m"), off.trace.array("v_mps"))
                )
                ** 2
            )
        )
    )
    oft = cs["offline, traffic"]
    if not oft["completed"]:
        data["offline_with_traffic"] = (
            f"did not finish: stranded at {oft['distance_m']:.0f} m of "
            f"{sc.road.length_m:.0f} m after {oft['travel_time_s']:.0f} s (as in the paper)"
        )
    else:
        data["offline_with_traffic"] = (
            f"finished in {oft['travel_time_s']:.0f} s with {oft['stops']} stop(s), "
            f"{oft['red_light_violations']} red violation(s), {oft['collisions']} collision(s) "
            f"(online with traffic: {cs['online, traffic']['travel_time_s']:.0f} s); "
            "the paper's offline run with traffic got stranded"
        )
    ax.set_xlabel("distance [m]")
    ax.set_ylabel("speed [m/s]")
    ax.set_title(f"{sc.name}: online vs offline planning, traffic {traffic}, seed {seed}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    return write_experiment(out_dir, "fig9_online_offline", data, rows, fig)


EXPERIMENTS: dict[str, Callable[..., ExperimentResult]] = {
    "fig6": fig6_cumulative_fuel,
    "fig7-pareto": fig7_pareto,
    "fig7-torque-soc": fig7_torque_soc,
    "fig8": fig8_speed_time,
    "fig9": fig9_online_offline,
}


def run_experiment(
    name: str, scenario: Scenario | None = None, out_dir: Path = Path("experiments"), *,
    progress: bool = False, on_done=None, **options
) -> list[ExperimentResult]:
    """Run one experiment of :data:`EXPERIMENTS` (or ``"all"``) into ``out_dir/<name>``.

    ``on_done(name, done, total)`` after each experiment; ``progress=True`` also shows the
    sweep's own bar in the experiments that run a sweep (``fig7-pareto``)."""
    from ecoacc.errors import ConfigError

    names = list(EXPERIMENTS) if name == "all" else [name]
    for n in names:
        if n not in EXPERIMENTS:
            raise ConfigError("experiment", name, "one of " + ", ".join([*EXPERIMENTS, "all"]))
    import inspect

    results = []
    for n in names:
        fn = EXPERIMENTS[n]
        accepted = inspect.signature(fn).parameters
        unknown = [k for k in options if k not in accepted]
        if unknown and name != "all":
            raise ConfigError(
                unknown[0],
                options[unknown[0]],
                "an option of "
                + fn.__name__
                + ": "
                + ", ".join(k for k in accepted if k not in ("scenario", "out_dir")),
            )
        kw = {k: v for k, v in options.items() if k in accepted}  # "all": each takes what it knows
        if "progress" in accepted:
            kw["progress"] = progress
        results.append(fn(scenario, Path(out_dir) / n, **kw))
        if on_done is not None:
            on_done(n, len(results), len(names))
    return results
