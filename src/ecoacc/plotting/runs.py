"""Figures of a closed-loop trip (the trip figure of ``ecoacc run`` is :mod:`ecoacc.plotting.trip`).

- :func:`plot_run_speed_time`: speed and travel time over distance with the red periods as bars
  at each stop line (paper Fig. 8, the layout of the paper; legends beside the axes);
- :func:`plot_run_torque`: the applied wheel torque over time (paper Fig. 7, top).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.plotting.base import RED, new_figure, save_png

if TYPE_CHECKING:  # pragma: no cover
    from ecoacc.sim.loop import EpisodeResult

RED_BAR_WIDTH_PT = 3.0  # [pt] width of a red period at a stop line
TIME_HEADROOM_S = 20.0  # [s] shown above the arrival time


def draw_red_bars(ax, scenario: Scenario, red_windows, t_max_s: float) -> None:
    """Red periods of each signal as vertical bars at its stop line on a (distance, time) axis."""
    for sig, reds in zip(scenario.signals, red_windows, strict=True):
        for a, b in np.asarray(reds).reshape(-1, 2):
            if b < 0 or a > t_max_s:
                continue
            ax.plot([sig.position_m, sig.position_m], [max(a, 0.0), min(b, t_max_s)], color=RED,
                    lw=RED_BAR_WIDTH_PT, solid_capstyle="butt")


def speed_time_figure(result: EpisodeResult, scenario: Scenario):
    """Speed (top) and travel time (bottom) over distance, red periods as bars (Fig. 8)."""
    tr = result.trace
    s, t, v, vr = tr.array("s_m"), tr.array("t_s"), tr.array("v_mps"), tr.array("v_ref_mps")
    fig = new_figure((10, 7), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(s, v, label="speed")
    ax1.plot(s, vr, lw=0.8, ls="--", label="reference")
    ax1.set_ylabel("speed [m/s]")
    ax1.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    summ = result.summary
    ax1.set_title(f"{summ.scenario}: {summ.controller}, traffic {summ.traffic}, seed {summ.seed} — "
                  f"{summ.travel_time_s:.1f} s, positive wheel energy {summ.wheel_energy_kwh:.3f} kWh", fontsize=9)
    t_max = float(t[-1]) if len(t) else 1.0
    draw_red_bars(ax2, scenario, result.red_windows, t_max + TIME_HEADROOM_S)
    ax2.plot(s, t, color="k", lw=1.2, label="ego")
    if result.initial_plan is not None:
        tp = result.initial_plan.trajectory
        ax2.plot(tp.s_m, tp.t_s, ls=":", color="tab:green", label="initial plan")
    ax2.set_xlabel("distance [m]")
    ax2.set_ylabel("time [s]")
    ax2.set_ylim(0, t_max + TIME_HEADROOM_S)
    ax2.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return fig


def plot_run_speed_time(result: EpisodeResult, scenario: Scenario, path: Path) -> None:
    """Save :func:`speed_time_figure` as PNG."""
    save_png(speed_time_figure(result, scenario), path)


def plot_run_torque(result: EpisodeResult, scenario: Scenario, path: Path) -> None:
    """Applied wheel torque over time (Fig. 7, top), saved as PNG."""
    tr = result.trace
    fig = new_figure((9, 3.5), layout=None)
    ax = fig.subplots()
    ax.plot(tr.array("t_s"), tr.array("wheel_torque_nm"), lw=0.8)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("wheel torque [N m]")
    ax.set_title(f"{result.summary.controller}: wheel torque")
    ax.grid(alpha=0.3)
    save_png(fig, path)
