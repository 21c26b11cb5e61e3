"""The time-space diagram of a corridor (paper Fig. 8, bottom) and the plan figure.

Time-space diagram
    x: position along the route [m], y: time [s]. At every stop line the red periods (from
    :meth:`~ecoacc.models.signals.SignalTimeline.red_windows`) are drawn as vertical red bars,
    the yellow periods as yellow bars; a trajectory is then the curve ``t(s)``, and a vehicle
    that does not stop at red never touches a red bar.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.models.signals import SignalForecast, SignalTimeline
from ecoacc.plotting.base import PLAN_BLUE, RED, WINDOW_GREEN, YELLOW, new_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from ecoacc.planning.dp import PlanResult

RED_BAR_WIDTH_PT = 4.0  # [pt] line width of a red / yellow period at a stop line
WINDOW_BAR_WIDTH_PT = 11.0  # [pt] line width of a shaded crossing window
WINDOW_ALPHA = 0.25  # [-] opacity of the crossing-window shading
TIME_PAD_FRACTION = 0.05  # [-] head room above the latest time shown
FIGURE_SIZE_IN = (8.0, 7.5)  # [in] width, height of the plan figure
PLAN_DPI = 120  # [dot/in]


def plot_time_space(
    ax: Axes,
    scenario: Scenario,
    t_max_s: float,
    *,
    t_min_s: float = 0.0,
    timelines: Sequence[SignalTimeline] | None = None,
    show_yellow: bool = True,
    label_signals: bool = True,
) -> None:
    """Draw the signals of ``scenario`` on a time-space diagram (x: distance [m], y: time [s]).

    Parameters
    ----------
    ax : matplotlib Axes
        Where to draw.
    scenario : Scenario
        The corridor; one column of bars per stop line.
    t_max_s, t_min_s : float
        Time range shown [s].
    timelines : sequence of SignalTimeline, optional
        The realised timings (one per signal, e.g. with sampled red extensions of adaptive
        signals); default: the nominal programs.
    show_yellow : bool
        Also draw the yellow periods.
    label_signals : bool
        Put the signal numbers (1-based, as in the scenario names) above the stop lines.
    """
    if timelines is None:
        timelines = [SignalTimeline(cfg) for cfg in scenario.signals]
    if len(timelines) != len(scenario.signals):
        raise ValueError(
            f"timelines: got {len(timelines)}; one per signal ({len(scenario.signals)})"
        )
    red_label = "red"
    yellow_label = "yellow"
    for i, (cfg, tl) in enumerate(zip(scenario.signals, timelines, strict=True)):
        reds = tl.red_windows(t_min_s, t_max_s)
        if len(reds):
            ax.vlines(
                np.full(len(reds), cfg.position_m),
                np.maximum(reds[:, 0], t_min_s),
                np.minimum(reds[:, 1], t_max_s),
                colors=RED,
                linewidth=RED_BAR_WIDTH_PT,
                label=red_label,
                zorder=3,
            )
            red_label = None
            if show_yellow:
                y_on = reds[:, 0] - cfg.yellow_s
                keep = (reds[:, 0] > t_min_s) & (y_on < t_max_s)
                if np.any(keep):
                    ax.vlines(
                        np.full(int(keep.sum()), cfg.position_m),
                        np.maximum(y_on[keep], t_min_s),
                        np.minimum(reds[keep, 0], t_max_s),
                        colors=YELLOW,
                        linewidth=RED_BAR_WIDTH_PT,
                        label=yellow_label,
                        zorder=3,
                    )
                    yellow_label = None
        if label_signals:
            ax.annotate(
                str(i + 1),
                (cfg.position_m, 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(0, 2),
                textcoords="offset points",
                ha="center",
                va="bottom",
                fontsize=8,
            )
    ax.set_xlim(0.0, scenario.road.length_m)
    ax.set_ylim(t_min_s, t_max_s)
    ax.set_xlabel("distance [m]")
    ax.set_ylabel("time [s]")


def shade_crossing_windows(
    ax: Axes,
    scenario: Scenario,
    forecasts: Sequence[SignalForecast],
    eta: float,
    t_max_s: float,
    *,
    t_min_s: float = 0.0,
) -> None:
    """Lightly shade the chance-constrained crossing windows ``[onset + q_eta, green end]``."""
    label = f"crossing window (eta = {eta:g})"
    for cfg, fc in zip(scenario.signals, forecasts, strict=True):
        w = fc.crossing_windows(t_min_s, t_max_s, eta, hold_s=scenario.crossing_hold_s)
        if len(w):
            ax.vlines(
                np.full(len(w), cfg.position_m),
                np.maximum(w[:, 0], t_min_s),
                np.minimum(w[:, 1], t_max_s),
                colors=WINDOW_GREEN,
                alpha=WINDOW_ALPHA,
                linewidth=WINDOW_BAR_WIDTH_PT,
                label=label,
                zorder=2,
            )
            label = None


def plot_plan(
    result: PlanResult,
    scenario: Scenario,
    path: str | Path | BinaryIO,
    *,
    forecasts: Sequence[SignalForecast] | None = None,
) -> None:
    """Save the plan figure as PNG: time-space diagram (top) and speed over distance (bottom).

    Parameters
    ----------
    result : PlanResult
        The plan (its trajectory, crossings and reliability).
    scenario : Scenario
        The scenario it was planned on.
    path : path or binary file
        Where the PNG goes (always PNG, whatever the suffix).
    forecasts : sequence of SignalForecast, optional
        The forecasts the plan used (default: the scenario's programs), for the shaded windows.
    """
    tr = result.trajectory
    if forecasts is None:
        forecasts = [SignalForecast(cfg) for cfg in scenario.signals]
    t_end = float(np.max(tr.t_s)) if len(tr.t_s) else 0.0
    t_max = max(t_end, scenario.road.length_m / scenario.road.speed_limit_mps) * (
        1.0 + TIME_PAD_FRACTION
    )
    t_min = min(0.0, float(np.min(tr.t_s))) if len(tr.t_s) else 0.0
    fig = new_figure(FIGURE_SIZE_IN, dpi=PLAN_DPI)
    ax_ts, ax_v = fig.subplots(2, 1, sharex=True, height_ratios=(2.0, 1.0))
    shade_crossing_windows(ax_ts, scenario, forecasts, result.reliability, t_max, t_min_s=t_min)
    plot_time_space(ax_ts, scenario, t_max, t_min_s=t_min)
    ax_ts.set_xlabel("")  # shared with the speed panel below
    ax_ts.plot(tr.s_m, tr.t_s, color=PLAN_BLUE, linewidth=1.5, label="plan", zorder=4)
    if result.crossings:
        ax_ts.plot(
            [c.position_m for c in result.crossings],
            [c.time_s for c in result.crossings],
            linestyle="none",
            marker="o",
            markersize=3,
            color=PLAN_BLUE,
            zorder=5,
        )
    status = "feasible" if result.feasible else "INFEASIBLE"
    fig.suptitle(
        f"{scenario.name}: {status}, {result.travel_time_s:.1f} s, "
        f"{result.wheel_energy_kwh:.4f} kWh "
        f"(lambda = {result.lam:g}, eta = {result.reliability:g})",
        fontsize=10,
    )
    ax_ts.legend(loc="lower center", bbox_to_anchor=(0.5, 1.05), ncol=4, fontsize=8, frameon=False)
    ax_ts.grid(True, alpha=0.3)

    s_lim = np.linspace(0.0, scenario.road.length_m, 1001)
    ax_v.plot(
        s_lim,
        [scenario.road.speed_limit_at(s) for s in s_lim],
        color="0.4",
        linestyle="--",
        linewidth=1.0,
        label="speed limit",
    )
    ax_v.plot(tr.s_m, tr.v_mps, color=PLAN_BLUE, linewidth=1.5, label="plan")
    for cfg in scenario.signals:
        ax_v.axvline(cfg.position_m, color="0.7", linewidth=0.8, linestyle=":")
    ax_v.set_xlabel("distance [m]")
    ax_v.set_ylabel("speed [m/s]")
    ax_v.set_ylim(bottom=0.0)
    ax_v.legend(loc="lower right", fontsize=8)
    ax_v.grid(True, alpha=0.3)
    fig.savefig(path, format="png")
