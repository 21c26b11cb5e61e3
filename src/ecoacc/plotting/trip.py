"""The trip figure (``trip.png`` of ``ecoacc run --out``) and the controller comparison figure
(``compare.png`` of ``ecoacc compare --out``).

Trip figure
    Top: a time-space diagram with time [s] across and distance [m] up. At every stop line the
    red periods the signal actually ran (the environment's realised timing: sampled red
    extensions of adaptive signals, the actuated programs' as they ran) are red bars along the
    time axis, each preceded by its yellow (``yellow_s``); for the eco-driving controllers the
    crossing windows of the nominal forecast at the plan's reliability are shaded green. The
    ego's trajectory is black, the initial plan dotted, and the other vehicles on the ego's lane
    (sampled every ``LoopOptions.surrounding_period_s``) light grey, so that queues at red are
    visible as grey lines stopped below a red bar. Bottom: speed [m/s] over distance [m] with the
    reference, the local speed limit (zones included) and the stop lines.

Comparison figure
    Left: energy at equal final speed against travel time, one marker per run, controllers by
    colour and marker. Right: distance over time of every controller on one seed, with that
    seed's red and yellow periods.

Every artist that a test or a reader may look for carries a ``gid`` (:data:`GID_RED`, ...).
Energies are labelled with their definition (:data:`ENERGY_LABEL`, :data:`ENERGY_EQ_LABEL`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.models.signals import SignalForecast
from ecoacc.plotting.base import CONTROLLER_COLORS, PLAN_BLUE, RED, WINDOW_GREEN, YELLOW, new_figure

if TYPE_CHECKING:  # pragma: no cover
    from ecoacc.sim.loop import EpisodeResult

ENERGY_LABEL = "positive wheel energy"  # integral of max(F_wheel v, 0) dt: traction only, no regen
ENERGY_EQ_LABEL = "wheel energy at equal final speed"  # the above + kinetic energy still missing at the end
GID_RED, GID_YELLOW, GID_WINDOW = "red", "yellow", "crossing-window"
GID_EGO, GID_PLAN, GID_OTHERS = "ego", "initial-plan", "surrounding"
BAR_WIDTH_PT = 4.0  # [pt] line width of a red / yellow period
WINDOW_WIDTH_PT = 10.0  # [pt] line width of a crossing window
WINDOW_ALPHA = 0.25  # [-]
OTHERS_GREY = "0.72"  # colour of the other vehicles' trajectories
OTHERS_WIDTH_PT = 0.7  # [pt]
GAP_FACTOR = 1.5  # [-] samples of one vehicle farther apart than this many periods start a new line
TIME_PAD_FRACTION = 0.03  # [-] head room after the arrival
TRIP_SIZE_IN = (10.0, 8.0)  # [in] width, height of the trip figure
COMPARE_SIZE_IN = (12.0, 4.8)  # [in]
MARKERS = {"eco-acc": "o", "acc-only": "s", "eco-offline": "^", "glosa": "D"}
# the trajectories of two controllers can coincide (eco-acc and eco-offline without traffic): each
# has its own dash pattern, and each line drawn is narrower than the one before and above it, so
# a line under another still shows at its edges
FILLED = ("eco-acc", "acc-only")  # the others hollow: a run under another still shows
LINESTYLES = {"eco-acc": "-", "acc-only": "-", "eco-offline": (0, (5, 2)), "glosa": (0, (3, 1, 1, 1))}
TRAJECTORY_LW = 2.6  # [pt] the first trajectory's width ...
TRAJECTORY_LW_STEP = 0.6  # [pt] ... each next one this much narrower (at least 0.8)
LEGEND_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": 8, "frameon": False}


def draw_signal_bars(ax, scenario: Scenario, red_windows: Sequence[np.ndarray], t_min_s: float,
                     t_max_s: float, *, label: bool = True) -> None:
    """Red periods of every signal, each preceded by its yellow, as horizontal bars at the stop
    line on a (time across, distance up) axis, clipped to ``[t_min_s, t_max_s]``. One
    ``hlines`` collection per signal and colour (``gid`` :data:`GID_RED` / :data:`GID_YELLOW`)."""
    red_label, yellow_label = ("red", "yellow") if label else (None, None)
    for cfg, reds in zip(scenario.signals, red_windows, strict=True):
        r = np.asarray(reds, dtype=float).reshape(-1, 2)
        r = r[(r[:, 1] > t_min_s) & (r[:, 0] < t_max_s)]
        if not len(r):
            continue
        y = np.full(len(r), cfg.position_m)
        ax.hlines(y, np.maximum(r[:, 0], t_min_s), np.minimum(r[:, 1], t_max_s), colors=RED,
                  linewidth=BAR_WIDTH_PT, label=red_label, zorder=3, gid=GID_RED)
        red_label = None
        y_on = r[:, 0] - cfg.yellow_s
        keep = (r[:, 0] > t_min_s) & (y_on < t_max_s) & (cfg.yellow_s > 0)
        if np.any(keep):
            ax.hlines(y[keep], np.maximum(y_on[keep], t_min_s), np.minimum(r[keep, 0], t_max_s),
                      colors=YELLOW, linewidth=BAR_WIDTH_PT, label=yellow_label, zorder=3, gid=GID_YELLOW)
            yellow_label = None


def draw_crossing_windows(ax, scenario: Scenario, eta: float, t_min_s: float, t_max_s: float) -> None:
    """The nominal forecast's crossing windows ``[onset + q_eta, green end]`` (light green); none for
    an actuated signal, whose windows come from its live SPaT, not from its sheet."""
    label = f"crossing window (nominal forecast, eta = {eta:g})"
    for cfg in scenario.signals:
        if cfg.control != "fixed":
            continue
        w = SignalForecast(cfg).crossing_windows(t_min_s, t_max_s, eta, scenario.eco.yellow_margin_s,
                                                 scenario.crossing_hold_s)
        if len(w):
            ax.hlines(np.full(len(w), cfg.position_m), np.maximum(w[:, 0], t_min_s),
                      np.minimum(w[:, 1], t_max_s), colors=WINDOW_GREEN, alpha=WINDOW_ALPHA,
                      linewidth=WINDOW_WIDTH_PT, label=label, zorder=2, gid=GID_WINDOW)
            label = None


def vehicle_lines(t_s: np.ndarray, vehicle: np.ndarray, s_m: np.ndarray, period_s: float) -> list[np.ndarray]:
    """The (time, distance) polylines of every vehicle: its samples in time order, split where
    two samples are more than ``GAP_FACTOR`` periods apart (it left the lane and came back)."""
    lines = []
    if not len(t_s):
        return lines
    order = np.lexsort((t_s, vehicle))
    t, k, s = t_s[order], vehicle[order], s_m[order]
    breaks = np.flatnonzero((np.diff(k) != 0) | (np.diff(t) > GAP_FACTOR * period_s)) + 1
    for a, b in zip(np.r_[0, breaks], np.r_[breaks, len(t)], strict=True):
        if b - a >= 2:
            lines.append(np.column_stack([t[a:b], s[a:b]]))
    return lines


def draw_surrounding(ax, surrounding, t_max_s: float) -> int:
    """The other vehicles' trajectories (light grey, one ``LineCollection``, gid
    :data:`GID_OTHERS`); returns the number of vehicles drawn."""
    from matplotlib.collections import LineCollection

    if surrounding is None or not len(surrounding):
        return 0
    t = surrounding.array("t_s")
    keep = t <= t_max_s
    lines = vehicle_lines(t[keep], surrounding.array("vehicle")[keep], surrounding.array("s_m")[keep],
                          surrounding.period_s)
    if not lines:
        return 0
    ax.add_collection(LineCollection(lines, colors=OTHERS_GREY, linewidths=OTHERS_WIDTH_PT, zorder=1,
                                     label="other vehicles on the lane", gid=GID_OTHERS))
    return len({int(v) for v in surrounding.array("vehicle")[keep]})


def trip_title(summary) -> str:
    """``scenario: controller, traffic, seed: time, both energies`` (each named by its definition)."""
    s = summary
    return (f"{s.scenario}: {s.controller}, traffic {s.traffic}, seed {s.seed}: {s.travel_time_s:.1f} s, "
            f"{ENERGY_LABEL} {s.wheel_energy_kwh:.3f} kWh "
            f"({ENERGY_EQ_LABEL} {s.wheel_energy_kwh_at_equal_final_speed:.3f} kWh)")


def trip_figure(result: EpisodeResult, scenario: Scenario) -> Any:
    """The trip figure (see the module docstring) of one closed-loop episode."""
    tr = result.trace
    t, s, v, vr = tr.array("t_s"), tr.array("s_m"), tr.array("v_mps"), tr.array("v_ref_mps")
    t0 = float(t[0]) if len(t) else 0.0
    t_end = float(t[-1]) if len(t) else 1.0
    t_max = t_end + max(t_end - t0, 1.0) * TIME_PAD_FRACTION
    length = scenario.road.length_m
    fig = new_figure(TRIP_SIZE_IN, layout="constrained")
    ax_ts, ax_v = fig.subplots(2, 1, height_ratios=(2.0, 1.0))
    if result.initial_plan is not None:
        draw_crossing_windows(ax_ts, scenario, result.summary.reliability, t0, t_max)
    draw_signal_bars(ax_ts, scenario, result.red_windows, t0, t_max)
    draw_surrounding(ax_ts, result.surrounding, t_max)
    if result.initial_plan is not None:
        tp = result.initial_plan.trajectory
        ax_ts.plot(tp.t_s, tp.s_m, ls=":", color=PLAN_BLUE, lw=1.2, label="initial plan", zorder=4,
                   gid=GID_PLAN)
    ax_ts.plot(t, s, color="k", lw=1.4, label="ego", zorder=5, gid=GID_EGO)
    for i, cfg in enumerate(scenario.signals):
        ax_ts.annotate(f"S{i + 1}", (1.0, cfg.position_m), xycoords=("axes fraction", "data"),
                       xytext=(2, 0), textcoords="offset points", ha="left", va="center", fontsize=7)
    ax_ts.set_xlim(t0, t_max)
    ax_ts.set_ylim(0.0, length)
    ax_ts.set_xlabel("time [s]")
    ax_ts.set_ylabel("distance [m]")
    ax_ts.set_title(trip_title(result.summary), fontsize=9)
    ax_ts.legend(**{**LEGEND_OUTSIDE, "bbox_to_anchor": (1.04, 1.0)})
    ax_ts.grid(alpha=0.3)

    grid = np.linspace(0.0, length, 1001)
    ax_v.plot(grid, [scenario.road.speed_limit_at(x) for x in grid], color="0.4", ls="--", lw=1.0,
              label="speed limit")
    ax_v.plot(s, vr, color="tab:orange", lw=0.8, ls="-.", label="reference")
    ax_v.plot(s, v, color="k", lw=1.2, label="ego speed", gid=GID_EGO)
    for i, cfg in enumerate(scenario.signals):
        ax_v.axvline(cfg.position_m, color=RED, lw=0.8, ls=":", label="stop line" if i == 0 else None)
    ax_v.set_xlim(0.0, length)
    ax_v.set_ylim(bottom=0.0)
    ax_v.set_xlabel("distance [m]")
    ax_v.set_ylabel("speed [m/s]")
    ax_v.legend(**LEGEND_OUTSIDE)
    ax_v.grid(alpha=0.3)
    return fig


def plot_trip(result: EpisodeResult, scenario: Scenario, path) -> None:
    """Save :func:`trip_figure` as PNG (a path, written atomically, or an open binary file)."""
    from ecoacc.plotting.base import save_png

    save_png(trip_figure(result, scenario), path)


def compare_figure(runs: Sequence[Mapping[str, Any]], scenario: Scenario,
                   overlay: Mapping[str, EpisodeResult] | None = None) -> Any:
    """The comparison figure (see the module docstring).

    Parameters
    ----------
    runs : sequence of mapping
        Every run's ``summary.json`` mapping (``controller``, ``seed``, ``travel_time_s``,
        ``wheel_energy_kwh_at_equal_final_speed``).
    scenario : Scenario
        The corridor (stop lines, yellow times).
    overlay : mapping controller -> EpisodeResult, optional
        One episode per controller on the same seed, for the trajectory panel (none: one panel).
    """
    fig = new_figure(COMPARE_SIZE_IN if overlay else (7.0, 4.8), layout="constrained")
    axes = fig.subplots(1, 2 if overlay else 1, squeeze=False)[0]
    ax = axes[0]
    for c in dict.fromkeys(r["controller"] for r in runs):
        mine = [r for r in runs if r["controller"] == c]
        ax.scatter([r["travel_time_s"] for r in mine], [r["wheel_energy_kwh_at_equal_final_speed"] for r in mine],
                   s=28, marker=MARKERS.get(c, "o"), edgecolors=CONTROLLER_COLORS.get(c, "k"), alpha=0.8,
                   facecolors=CONTROLLER_COLORS.get(c, "k") if c in FILLED else "none",
                   label=f"{c} (n = {len(mine)})", gid=f"runs:{c}")
    ax.set_xlabel("travel time [s]")
    ax.set_ylabel(f"{ENERGY_EQ_LABEL} [kWh]")
    seeds = sorted({r["seed"] for r in runs})
    ax.set_title(f"every run: one marker per controller and seed ({len(seeds)} seed(s))", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if overlay:
        ax2 = axes[1]
        first = next(iter(overlay.values()))
        t_end = max(float(res.trace.array("t_s")[-1]) for res in overlay.values() if len(res.trace))
        t0 = min(float(res.trace.array("t_s")[0]) for res in overlay.values() if len(res.trace))
        t_max = t_end + max(t_end - t0, 1.0) * TIME_PAD_FRACTION
        draw_signal_bars(ax2, scenario, first.red_windows, t0, t_max)
        for i, (c, res) in enumerate(overlay.items()):
            ax2.plot(res.trace.array("t_s"), res.trace.array("s_m"), color=CONTROLLER_COLORS.get(c),
                     lw=max(TRAJECTORY_LW - i * TRAJECTORY_LW_STEP, 0.8), ls=LINESTYLES.get(c, "-"),
                     label=c, gid=f"trajectory:{c}", zorder=4 + i)
        ax2.set_xlim(t0, t_max)
        ax2.set_ylim(0.0, scenario.road.length_m)
        ax2.set_xlabel("time [s]")
        ax2.set_ylabel("distance [m]")
        ax2.set_title(f"trajectories on seed {first.summary.seed} (traffic {first.summary.traffic})", fontsize=9)
        ax2.grid(alpha=0.3)
        ax2.legend(**LEGEND_OUTSIDE)
    fig.suptitle(f"{scenario.name}: controllers compared", fontsize=10)
    return fig
