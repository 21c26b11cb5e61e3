"""The trip, comparison and Fig. 5 figures as facts (labels, counts, data), not pixels; the
surrounding-vehicle trace of the built-in traffic; the report's number formatting."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.models.signals import Phase, Pmf, SignalTimeline
from ecoacc.sim.loop import LoopOptions, run_episode

SEED = 0
QUEUE_SPEED_MPS = 0.5  # [m/s] a vehicle this slow is standing in the queue
QUEUE_REACH_M = 30.0  # [m] ... when its front is this close before a stop line


@functools.cache
def _scenario():
    return load_scenario("arcadia")  # long enough (2.6 km, 8 signals) for queues at red


@functools.cache
def _run(controller: str = "eco-acc", period_s: float | None = 1.0):
    sc = _scenario()
    env = BuiltinCorridorEnv(sc, traffic="builtin")
    try:
        return run_episode(sc, env, seed=SEED, traffic="builtin",
                           options=LoopOptions(controller=controller, surrounding_period_s=period_s))
    finally:
        env.close()


def _segments(ax, gid: str) -> list:
    return [seg for c in ax.collections if c.get_gid() == gid for seg in c.get_segments()]


def test_sampling_the_other_vehicles_changes_no_result():
    """The loop reads the traffic every second: the trace is bit-for-bit the one without it."""
    with_others, without = _run("acc-only"), _run("acc-only", period_s=None)
    assert without.surrounding is None and len(with_others.surrounding) > 0
    for name, col in with_others.trace.columns.items():
        assert col == without.trace.columns[name], name
    assert with_others.summary.wheel_energy_kwh == without.summary.wheel_energy_kwh


def test_the_surrounding_trace_shows_a_queue_at_red():
    """Some vehicle stands (< 0.5 m/s) within 30 m before a stop line while that signal is red,
    and the vehicle just ahead of the ego is where the ego's true gap says (exact, 1e-6 m)."""
    res, sc = _run(), _scenario()
    tr = res.surrounding
    t, s, v = tr.array("t_s"), tr.array("s_m"), tr.array("v_mps")
    queued = 0
    for cfg, reds in zip(sc.signals, res.red_windows, strict=True):
        red = np.zeros(len(t), dtype=bool)
        for a, b in reds:
            red |= (t > a) & (t < b)
        queued += int(np.sum(red & (v < QUEUE_SPEED_MPS) & (s < cfg.position_m) & (s > cfg.position_m - QUEUE_REACH_M)))
    assert queued > 0
    # the trace row at a sample time holds the true gap at that time (start of its step)
    rows = {round(x, 6): k for k, x in enumerate(res.trace.columns["t_s"])}
    checked = 0
    for ts in np.unique(t):
        k = rows.get(round(float(ts), 6))
        gap = res.trace.columns["gap_m"][k] if k is not None else np.nan
        if k is None or not np.isfinite(gap):
            continue
        ego = res.trace.columns["s_m"][k]
        ahead = s[(t == ts) & (s > ego)]
        assert ahead.min() - sc.traffic.vehicle_length_m - ego == pytest.approx(gap, abs=1e-6)
        checked += 1
    assert checked > 10


def test_trip_figure_facts():
    """Axes and units; one red bar per red interval of the programs in the plotted time
    (counted from the signal programs); the ego line is the trace; the legend is outside."""
    from ecoacc.plotting.trip import GID_EGO, GID_OTHERS, GID_RED, GID_YELLOW, trip_figure

    res, sc = _run(), _scenario()
    fig = trip_figure(res, sc)
    ax_ts, ax_v = fig.axes[:2]
    assert (ax_ts.get_xlabel(), ax_ts.get_ylabel()) == ("time [s]", "distance [m]")
    assert (ax_v.get_xlabel(), ax_v.get_ylabel()) == ("distance [m]", "speed [m/s]")
    t0, t1 = ax_ts.get_xlim()
    expected = 0
    for cfg in sc.signals:  # fixed-time programs: the realised timing is the program
        assert cfg.control == "fixed" and not cfg.adaptive
        expected += len(SignalTimeline(cfg).red_windows(t0, t1))
    reds = _segments(ax_ts, GID_RED)
    assert len(reds) == expected > 0
    assert {float(seg[0][1]) for seg in reds} == {cfg.position_m for cfg in sc.signals}
    assert 0 < len(_segments(ax_ts, GID_YELLOW)) <= expected
    ego = next(line for line in ax_ts.get_lines() if line.get_gid() == GID_EGO)
    assert np.array_equal(ego.get_xdata(), res.trace.array("t_s"))
    assert np.array_equal(ego.get_ydata(), res.trace.array("s_m"))
    assert len(_segments(ax_ts, GID_OTHERS)) >= len(set(res.surrounding.columns["vehicle"])) // 2
    assert "positive wheel energy" in ax_ts.get_title() and "at equal final speed" in ax_ts.get_title()
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in (ax_ts, ax_v):
        assert ax.get_legend().get_window_extent(renderer).x0 >= ax.get_window_extent(renderer).x1


def test_compare_figure_facts():
    """One marker per run, the energy axis named by its definition, one trajectory per controller."""
    from ecoacc.plotting.trip import ENERGY_EQ_LABEL, compare_figure

    sc = _scenario()
    overlay = {"eco-acc": _run(), "acc-only": _run("acc-only")}
    runs = [r.summary.to_dict() for r in overlay.values()]
    fig = compare_figure(runs, sc, overlay)
    ax, ax2 = fig.axes[:2]
    assert ax.get_ylabel() == f"{ENERGY_EQ_LABEL} [kWh]" and ax.get_xlabel() == "travel time [s]"
    pts = {c.get_gid(): c.get_offsets() for c in ax.collections}
    for r in runs:
        assert pts[f"runs:{r['controller']}"].tolist() == [[r["travel_time_s"],
                                                            r["wheel_energy_kwh_at_equal_final_speed"]]]
    lines = {line.get_gid(): line for line in ax2.get_lines()}
    for c, res in overlay.items():
        assert np.array_equal(lines[f"trajectory:{c}"].get_ydata(), res.trace.array("s_m"))


def test_pmf_bars_do_not_overlap_and_say_n():
    """Uneven PMF values (spacings 2.0, 0.5, 3.5 s): bars side by side, y-label, n in the legend."""
    from ecoacc.history.estimate import IntersectionDistributions
    from ecoacc.plotting.history import distributions_figure

    pmf = Pmf(values=(0.0, 2.0, 2.5, 6.0), probs=(0.1, 0.4, 0.3, 0.2))
    d = IntersectionDistributions(queue_delay_s=pmf, n_cycles=37, red_duration_s=None,
                                  red_extension_s=Pmf(values=(0.0,), probs=(1.0,)), adaptive=False)
    fig = distributions_figure([d, d])
    for ax in fig.axes[:2]:
        bars = sorted((p.get_x(), p.get_x() + p.get_width()) for p in ax.patches if p.get_gid() != "legend")
        bars = [b for b in bars if b[1] > b[0]][: len(pmf.values)]
        assert len(bars) == 4
        assert all(a[1] <= b[0] for a, b in zip(bars, bars[1:], strict=False))
        assert ax.get_ylabel() == "probability [-]"
        assert "n = 37" in " ".join(t.get_text() for t in ax.get_legend().get_texts())


def test_report_numbers_are_rounded_to_their_precision():
    from ecoacc.experiments.report import column_label, figure_caption, format_value

    assert format_value("time_s", 309.26000000000005) == "309.3"
    assert format_value("energy_kwh", 0.28943) == "0.289"
    assert format_value("wheel_energy_kwh_at_equal_final_speed", 0.19731) == "0.197"
    assert format_value("energy_kwh_vs_acc_only_pct_range", [-38.47621008243275, -12.04]) == "[-38.5, -12.0]"
    assert format_value("time_s_vs_acc_only_pct", 1.46) == "+1.5"
    assert format_value("min_gap_m", 3.9412) == "3.9"
    assert format_value("lambda", 5.0) == "5" and format_value("completed", True) == "yes"
    assert column_label("energy_kwh") == "wheel energy at equal final speed [kWh]"
    assert column_label("max_speed_excess_mps") == "max speed excess [m/s]"
    from pathlib import Path

    assert figure_caption(Path("eco-acc_seed0/torque.png")) == "The wheel torque applied over time of eco-acc seed0."


def test_phase_codes_of_the_trip_view():
    from ecoacc.plotting.interactive import signal_state

    assert [signal_state(int(p)) for p in Phase] == ["green", "yellow", "red"]
    assert signal_state("-1") == "none" and signal_state("") == "none"


def test_coinciding_trajectories_and_runs_both_show():
    """eco-acc and eco-offline without traffic can drive the same trip: in the comparison figure
    the later line is narrower than the earlier one and dashed (the earlier shows at its edges),
    and the later marker is hollow (the filled one under it shows through)."""
    from ecoacc.plotting.trip import compare_figure

    sc = _scenario()
    same = _run()
    overlay = {"eco-acc": same, "eco-offline": same}
    runs = [dict(same.summary.to_dict(), controller=c) for c in overlay]
    fig = compare_figure(runs, sc, overlay)
    ax, ax2 = fig.axes[:2]
    lines = {line.get_gid(): line for line in ax2.get_lines()}
    under, over = lines["trajectory:eco-acc"], lines["trajectory:eco-offline"]
    assert over.get_linewidth() < under.get_linewidth() and over.get_zorder() > under.get_zorder()
    assert under.get_linestyle() == "-" and over.get_linestyle() != "-"
    faces = {c.get_gid(): c.get_facecolors() for c in ax.collections}
    hollow = faces["runs:eco-offline"]
    assert faces["runs:eco-acc"][0][3] > 0.0 and (len(hollow) == 0 or hollow[0][3] == 0.0)  # no face


def test_crossing_windows_are_drawn_for_the_sheets_signals_only():
    """A fixed-time signal's windows come from its sheet and are drawn at its stop line; an
    actuated one's come from its live SPaT, so none is drawn for it."""
    import dataclasses

    import matplotlib.pyplot as plt

    from ecoacc.plotting.trip import GID_WINDOW, draw_crossing_windows

    sc = _scenario()
    mixed = dataclasses.replace(sc, signals=tuple(
        dataclasses.replace(s, control="actuated") if i % 2 else s for i, s in enumerate(sc.signals)))
    fig, ax = plt.subplots()
    try:
        draw_crossing_windows(ax, mixed, 0.9, 0.0, 300.0)
        drawn = {float(seg[0][1]) for seg in _segments(ax, GID_WINDOW)}
    finally:
        plt.close(fig)
    assert drawn == {s.position_m for s in mixed.signals if s.control == "fixed"}
