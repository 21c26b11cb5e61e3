"""Closed-loop maneuvers of the ECO-ACC on the built-in corridor (openpilot style).

Each maneuver runs ``run_episode`` against :class:`BuiltinCorridorEnv` with scripted traffic
only and asserts physical outcomes with stated tolerances; a failed check says what was
measured. The ACC design facts used as references (``[acc]`` of arcadia): following a
constant-speed lead the steady gap is ``d_min + stop_margin + time_gap v_L`` (14.0 m at
10 m/s); at a red the ego stands 0-3 m before the line; comfort ``|a| <= 3 m/s^2`` outside
emergencies.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest
from maneuvers import (
    Maneuver,
    ManeuverResult,
    abs_accel_at_most,
    build_scenario,
    constant_lead,
    crossed_line,
    failed_checks,
    green_until,
    min_accel_at_least,
    min_gap_at_least,
    min_speed_before_line_at_least,
    never_past_line_on_red,
    no_collision,
    no_red_violation,
    no_stop,
    red_until,
    run_maneuver,
    standing_queue,
    stopped_before_line,
)

import ecoacc.control.mpc as mpc_module
from ecoacc.config.scenario import TrafficEvent, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv
from ecoacc.models.comfort import decel_limit_mps2
from ecoacc.sim.loop import LoopOptions, run_episode

ACC = load_scenario("arcadia").acc
TRAFFIC = load_scenario("arcadia").traffic
D_MIN_M = ACC.d_min_m  # [m] 3.0
GAP_TOL_M = 0.1  # [m] slack on d_min for the discrete-time plant
STOP_LINE_MAX_M = 3.0  # [m] the ego stands at most this far before a red line
STOPPED_MPS = 0.1  # [m/s] below this the ego stands
COMFORT_MPS2 = 3.0  # [m/s^2] comfort bound on |a| outside emergencies
HARD_BRAKE_MPS2 = -5.0  # [m/s^2] a yellow "go" must not brake harder than this
CONTROLLERS = ("acc-only", "eco-acc")
V_CRUISE_MPS = 15.0  # [m/s] initial speed and speed limit of the approach maneuvers


def steady_gap_m(v_lead_mps: float) -> float:
    """ACC steady following gap behind a constant-speed lead [m]."""
    return ACC.d_min_m + ACC.stop_margin_m + ACC.time_gap_s * v_lead_mps


# -- maneuver-specific checks -------------------------------------------------------------------
def settled_following(
    gap_m: float, gap_tol_m: float, v_mps: float, v_tol_mps: float, after_s: float
):
    def check(r: ManeuverResult) -> str | None:
        t, g, v = r.col("t_s"), r.col("gap_m"), r.col("v_mps")
        m = t >= after_s
        if not np.isfinite(g[m]).all():
            return f"lost the lead after t={after_s} s"
        problems = []
        g_err, v_err = np.abs(g[m] - gap_m), np.abs(v[m] - v_mps)
        if g_err.max() > gap_tol_m:
            k = int(np.argmax(g_err))
            problems.append(
                f"gap {g[m][k]:.2f} m at t={t[m][k]:.1f} s, want {gap_m:.2f} +- {gap_tol_m} m"
            )
        if v_err.max() > v_tol_mps:
            k = int(np.argmax(v_err))
            problems.append(
                f"speed {v[m][k]:.2f} m/s at t={t[m][k]:.1f} s, want {v_mps:.2f} +- {v_tol_mps} m/s"
            )
        return "; ".join(problems) or None

    return check


def stopped_behind_lead(max_gap_m: float):
    """At the end: standing, with the lead ahead at a gap in [d_min - tol, max_gap_m]."""

    def check(r: ManeuverResult) -> str | None:
        v_end, g_end = r.summary.final_speed_mps, r.col("gap_m")[-1]
        problems = []
        if v_end >= STOPPED_MPS:
            problems.append(f"still moving at {v_end:.2f} m/s")
        if not (D_MIN_M - GAP_TOL_M <= g_end <= max_gap_m):
            problems.append(
                f"final gap {g_end:.2f} m outside [{D_MIN_M - GAP_TOL_M:.2f}, {max_gap_m:.2f}] m"
            )
        return "; ".join(problems) or None

    return check


def gap_recovers(
    t_event_s: float, *, d_min_within_s: float, time_gap_within_s: float, tol_m: float = 0.5
):
    """After a cut-in at ``t_event_s``: gap >= d_min from ``t_event + d_min_within_s`` on, and
    gap >= the time-gap target ``d_min + stop_margin + time_gap v`` - tol by
    ``t_event + time_gap_within_s``."""

    def check(r: ManeuverResult) -> str | None:
        t, g, v = r.col("t_s"), r.col("gap_m"), r.col("v_mps")
        after = t >= t_event_s + d_min_within_s - 1e-9
        low = after & (g < D_MIN_M)
        if low.any():
            k = int(np.flatnonzero(low)[-1])
            return (
                f"gap {g[k]:.2f} m < d_min {D_MIN_M} m at t={t[k]:.1f} s "
                f"(> {d_min_within_s} s after the cut-in)"
            )
        ok = (t >= t_event_s) & (g >= D_MIN_M + ACC.stop_margin_m + ACC.time_gap_s * v - tol_m)
        k = np.flatnonzero(ok)
        if not k.size or t[k[0]] > t_event_s + time_gap_within_s + 1e-9:
            when = f"t={t[k[0]]:.1f} s" if k.size else "never"
            return (
                f"time gap restored {when}, want within {time_gap_within_s} s "
                f"of the cut-in at t={t_event_s} s"
            )
        return None

    return check


def stands_at_red_then_crosses_after_green(
    green_at_s: float, *, move_within_s: float, signal_index: int = 0
):
    """Standing when the light turns green, moving (v > 1 m/s) within ``move_within_s`` of it,
    past the line by the end."""

    def check(r: ManeuverResult) -> str | None:
        t, v = r.col("t_s"), r.col("v_mps")
        line = r.scenario.signals[signal_index].position_m
        k_g = int(np.searchsorted(t, green_at_s - 1e-9))
        problems = []
        if v[k_g] >= STOPPED_MPS:
            problems.append(
                f"moving at {v[k_g]:.2f} m/s at green onset (t={green_at_s} s): never stood"
            )
        k_mv = np.flatnonzero((t > green_at_s) & (v > 1.0))
        if not k_mv.size or t[k_mv[0]] > green_at_s + move_within_s:
            when = f"t={t[k_mv[0]]:.1f} s" if k_mv.size else "never"
            problems.append(
                f"moved off {when}, want within {move_within_s} s of green at t={green_at_s} s"
            )
        if r.final_s_m <= line:
            problems.append(
                f"never crossed the line at {line:.1f} m (ended at {r.final_s_m:.1f} m)"
            )
        return "; ".join(problems) or None

    return check


def holds_while_lead_stands(max_creep_m: float, react_within_s: float):
    """While the lead stands the ego moves at most ``max_creep_m``; it follows (v > 0.5 m/s)
    within ``react_within_s`` of the lead moving off (v_L > 0.5 m/s)."""

    def check(r: ManeuverResult) -> str | None:
        t, s, v, vl = r.col("t_s"), r.col("s_m"), r.col("v_mps"), r.col("lead_v_mps")
        k_l = np.flatnonzero(vl > 0.5)
        if not k_l.size:
            return "the lead never moved off"
        creep = s[k_l[0]] - s[0]
        problems = []
        if creep > max_creep_m:
            problems.append(f"crept {creep:.2f} m while the lead stood (> {max_creep_m} m)")
        k_e = np.flatnonzero(v > 0.5)
        if not k_e.size or t[k_e[0]] > t[k_l[0]] + react_within_s:
            when = f"t={t[k_e[0]]:.1f} s" if k_e.size else "never"
            problems.append(
                f"ego moved off {when}, lead at t={t[k_l[0]]:.1f} s "
                f"(want within {react_within_s} s)"
            )
        return "; ".join(problems) or None

    return check


def speed_stays_near_lead(max_below_mps: float, t_event_s: float):
    """After the cut-in the ego stays within ``max_below_mps`` of the lead's slowest speed."""

    def check(r: ManeuverResult) -> str | None:
        t, v, vl = r.col("t_s"), r.col("v_mps"), r.col("lead_v_mps")
        m = t >= t_event_s
        v_floor = np.nanmin(vl[m]) - max_below_mps
        k = int(np.argmin(v[m]))
        if v[m][k] < v_floor:
            a_min = r.col("a_mps2")[m].min()
            return (
                f"ego slowed to {v[m][k]:.2f} m/s at t={t[m][k]:.1f} s behind a lead at >= "
                f"{np.nanmin(vl[m]):.2f} m/s (floor {v_floor:.2f} m/s); "
                f"peak braking {a_min:.2f} m/s^2"
            )
        return None

    return check


# -- the maneuvers ------------------------------------------------------------------------------
RED_LINE_M = 150.0  # [m]
YELLOW_AT_S = 2.0  # [s] yellow onset of the yellow maneuvers (ego then ~30 m from the start)
CUT_IN_AT_S = 5.0  # [s]
QUEUE_SPACING_M = 2.5  # [m] bumper to bumper in the standing queue
QUEUE_PITCH_M = TRAFFIC.vehicle_length_m + QUEUE_SPACING_M
QUEUE_LINE_M = 200.0  # [m]
QUEUE_GREEN_AT_S = 40.0  # [s]
QUEUE_N = 3
REST_GREEN_AT_S = 5.0  # [s]
REST_GAP_M = steady_gap_m(0.0)  # [m] the ego stands at its own standstill gap


def _queue_at_line(line_m: float, n: int) -> tuple[TrafficEvent, ...]:
    """``n`` vehicles standing at t = 0, the first one's front bumper 1 m before ``line_m``."""
    rear_of_last = line_m - 1.0 - TRAFFIC.vehicle_length_m - (n - 1) * QUEUE_PITCH_M
    return standing_queue(
        rear_of_last, n, spacing_m=QUEUE_SPACING_M, vehicle_length_m=TRAFFIC.vehicle_length_m
    )


REST_EVENTS = standing_queue(
    REST_GAP_M, QUEUE_N, spacing_m=QUEUE_SPACING_M, vehicle_length_m=TRAFFIC.vehicle_length_m
)
REST_LINE_M = REST_GAP_M + (QUEUE_N - 1) * QUEUE_PITCH_M + TRAFFIC.vehicle_length_m + 1.0

RED_STOP = Maneuver(
    "approach a red from 15 m/s and stop before the line",
    40.0,
    V_CRUISE_MPS,
    400.0,
    # red for the whole maneuver (and beyond eco.max_travel_time_s: the eco plan cannot wait
    # it out at v_min, so eco-acc relies on the ACC's hard red constraint)
    signals=(red_until(RED_LINE_M, 300.0, red_s=350.0),),
    checks=(
        ("stopped 0-3 m before the line", stopped_before_line(STOP_LINE_MAX_M)),
        ("no red crossing", no_red_violation),
        ("never past the line on red", never_past_line_on_red()),
        ("comfort", abs_accel_at_most(COMFORT_MPS2)),
    ),
)
GREEN_CROSS = Maneuver(
    "cross on a green that lasts the whole approach",
    20.0,
    V_CRUISE_MPS,
    400.0,
    signals=(green_until(RED_LINE_M, 60.0),),
    checks=(
        ("crossed", crossed_line()),
        ("no stop", no_stop),
        (
            "speed >= 80 % of initial on the approach",
            min_speed_before_line_at_least(0.8 * V_CRUISE_MPS),
        ),
        ("no red crossing", no_red_violation),
    ),
)
YELLOW_STOP = Maneuver(
    # at the onset the line is ~70 m ahead: 15^2 / (2 * 70) = 1.6 m/s^2 stops (< yellow_decel 3.5)
    "yellow onset 70 m before the line: stop",
    30.0,
    V_CRUISE_MPS,
    400.0,
    signals=(green_until(100.0, YELLOW_AT_S),),
    checks=(
        ("stopped 0-3 m before the line", stopped_before_line(STOP_LINE_MAX_M)),
        ("no red crossing", no_red_violation),
        ("comfort", abs_accel_at_most(COMFORT_MPS2)),
    ),
)
YELLOW_STOP_ECO = dataclasses.replace(
    # eco-acc sees the coming red in SPaT and slows down early to arrive after it (it does not
    # stand at the line within the maneuver); the outcome to check is that it never runs the red
    YELLOW_STOP,
    title="yellow onset 70 m before the line, eco anticipates: never runs the red",
    checks=(
        ("no red crossing", no_red_violation),
        ("never past the line on red", never_past_line_on_red()),
        ("comfort", abs_accel_at_most(COMFORT_MPS2)),
    ),
)
YELLOW_GO = Maneuver(
    # at the onset the line is ~15 m ahead: stopping needs 15^2 / (2 * 15) = 7.5 m/s^2 > 3.5
    "yellow onset 15 m before the line: cross before red",
    10.0,
    V_CRUISE_MPS,
    400.0,
    signals=(green_until(45.0, YELLOW_AT_S),),
    checks=(
        ("crossed", crossed_line()),
        ("no red crossing", no_red_violation),
        ("no hard braking", min_accel_at_least(HARD_BRAKE_MPS2)),
    ),
)
FOLLOW = Maneuver(
    "follow a lead at constant 10 m/s",
    60.0,
    10.0,
    1500.0,
    events=(constant_lead(20.0, 10.0),),
    checks=(
        ("no collision", no_collision),
        (
            "settled gap and speed after 30 s",
            settled_following(steady_gap_m(10.0), 0.5, 10.0, 0.2, after_s=30.0),
        ),
        ("comfort", abs_accel_at_most(COMFORT_MPS2)),
    ),
)
LEAD_BRAKES = Maneuver(
    "the lead brakes at 3 m/s^2 to a stop",
    30.0,
    10.0,
    1500.0,
    events=(
        constant_lead(steady_gap_m(10.0), 10.0),
        TrafficEvent(kind="hard_brake", t_s=10.0, decel_mps2=3.0, duration_s=60.0),
    ),
    checks=(
        ("no collision", no_collision),
        ("min gap >= d_min - 0.1 m", min_gap_at_least(D_MIN_M - GAP_TOL_M)),
        ("stopped behind the lead", stopped_behind_lead(steady_gap_m(0.0) + 1.0)),
        ("braking no harder than the lead + 0.5", abs_accel_at_most(3.0 + 0.5)),
    ),
)
# Opening the 19 - 7 = 12 m missing after the cut-in with the ego at most 2 m/s below the lead
# (``gap_open_speed_mps``; the proportionate-braking test below) takes >= 12 / 2 = 6 s once the
# 2 m/s closing speed is braked away (~1 s at comfort): 8 s is that bound with 1 s to spare.
CUT_IN_RECOVERY_S = 8.0  # [s]
CUT_IN = Maneuver(
    "a cut-in 7 m ahead at ego speed - 2 m/s",
    20.0,
    V_CRUISE_MPS,
    1500.0,
    events=(TrafficEvent(kind="cut_in", t_s=CUT_IN_AT_S, gap_m=7.0, speed_mps=V_CRUISE_MPS - 2.0),),
    checks=(
        ("no collision", no_collision),
        ("min gap >= d_min - 0.1 m", min_gap_at_least(D_MIN_M - GAP_TOL_M)),
        ("gap recovers", gap_recovers(CUT_IN_AT_S, d_min_within_s=0.0, time_gap_within_s=CUT_IN_RECOVERY_S)),
    ),
)
CUT_IN_CLOSE = Maneuver(
    "a cut-in 4 m ahead at ego speed - 3 m/s",
    20.0,
    V_CRUISE_MPS,
    1500.0,
    events=(TrafficEvent(kind="cut_in", t_s=CUT_IN_AT_S, gap_m=4.0, speed_mps=V_CRUISE_MPS - 3.0),),
    checks=(
        ("no collision", no_collision),
        ("gap recovers", gap_recovers(CUT_IN_AT_S, d_min_within_s=2.0, time_gap_within_s=6.0)),
    ),
)
QUEUE_STOP_AND_GO = Maneuver(
    "stop and go behind a queue at a red",
    70.0,
    V_CRUISE_MPS,
    400.0,
    signals=(red_until(QUEUE_LINE_M, QUEUE_GREEN_AT_S),),
    events=_queue_at_line(QUEUE_LINE_M, QUEUE_N),
    checks=(
        ("no collision", no_collision),
        ("no red crossing", no_red_violation),
        ("min gap >= d_min - 0.1 m", min_gap_at_least(D_MIN_M - GAP_TOL_M)),
        (
            "stands, then goes after green",
            stands_at_red_then_crosses_after_green(QUEUE_GREEN_AT_S, move_within_s=8.0),
        ),
        ("comfort", abs_accel_at_most(COMFORT_MPS2)),
    ),
)
START_FROM_REST = Maneuver(
    "start from rest behind a queue at a red",
    30.0,
    0.0,
    300.0,
    signals=(red_until(REST_LINE_M, REST_GREEN_AT_S),),
    events=REST_EVENTS,
    checks=(
        ("no collision", no_collision),
        ("no red crossing", no_red_violation),
        ("min gap >= d_min - 0.1 m", min_gap_at_least(D_MIN_M - GAP_TOL_M)),
        ("holds, then follows the lead", holds_while_lead_stands(0.3, react_within_s=2.0)),
        ("crossed after green", crossed_line()),
        ("comfort", abs_accel_at_most(COMFORT_MPS2)),
    ),
)

CASES = (
    (RED_STOP, CONTROLLERS),
    (GREEN_CROSS, CONTROLLERS),
    (YELLOW_STOP, ("acc-only",)),
    (YELLOW_STOP_ECO, ("eco-acc",)),
    (YELLOW_GO, CONTROLLERS),
    (FOLLOW, CONTROLLERS),
    (LEAD_BRAKES, CONTROLLERS),
    (CUT_IN, CONTROLLERS),
    (CUT_IN_CLOSE, CONTROLLERS),
    (QUEUE_STOP_AND_GO, CONTROLLERS),
    (START_FROM_REST, CONTROLLERS),
)


def _params():
    for m, controllers in CASES:
        for c in controllers:
            yield pytest.param(m.with_controller(c), id=f"{m.title}[{c}]")


def _assert_passes(m: Maneuver) -> ManeuverResult:
    result = run_maneuver(m)
    failures = failed_checks(result)
    assert not failures, f"{m.title} [{m.controller}]:\n  " + "\n  ".join(failures)
    return result


@pytest.mark.parametrize("maneuver", list(_params()))
def test_maneuver(maneuver: Maneuver) -> None:
    _assert_passes(maneuver)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_cut_in_braking_is_proportionate(controller: str) -> None:
    """A mild cut-in must not turn into an emergency stop: the ego stays within 2 m/s of the
    cut-in vehicle's slowest speed (a follower behind the ego would otherwise be put at risk),
    and brakes within the ISO 15622 comfort limit: 7 m ahead closing at 2 m/s needs only
    2^2 / (2 (7 - 3)) = 0.5 m/s^2 to keep d_min. (Before the comfort constraints of the MPC the
    time-gap slack bought its gap at the brake limit, -7 m/s^2, down to 6-7 m/s.)"""
    m = dataclasses.replace(
        CUT_IN,
        title="a cut-in 7 m ahead at ego speed - 2 m/s: proportionate braking",
        checks=(
            ("speed within 2 m/s of the lead", speed_stays_near_lead(2.0, CUT_IN_AT_S)),
            ("braking within the ISO 15622 limit at 15 m/s", abs_accel_at_most(float(decel_limit_mps2(V_CRUISE_MPS)))),
        ),
    )
    _assert_passes(m.with_controller(controller))


# -- determinism and the full corridor -------------------------------------------------------------
DETERMINISM_SPAN_S = 40.0  # [s] simulated span of the determinism runs
NUMERIC_COLUMNS = (
    "t_s",
    "s_m",
    "v_mps",
    "a_mps2",
    "wheel_torque_nm",
    "v_ref_mps",
    "gap_m",
    "lead_v_mps",
)


def _arcadia_run(seed: int, traffic: str, max_time_s: float | None = None):
    sc = load_scenario("arcadia")
    env = BuiltinCorridorEnv(sc, traffic=traffic)
    try:
        return run_episode(
            sc,
            env,
            seed=seed,
            options=LoopOptions(controller="eco-acc", max_time_s=max_time_s),
            traffic=traffic,
        )
    finally:
        env.close()


def test_loop_is_deterministic_per_seed() -> None:
    """Same seed: identical traces (every column, bit for bit); another seed: a different one.

    (The ACC treats a solve slower than ``acc.max_solve_ms`` of wall clock as late and falls
    back, so a heavily loaded host could in principle break this; see the report.)"""
    a = _arcadia_run(1, "builtin", DETERMINISM_SPAN_S).trace
    b = _arcadia_run(1, "builtin", DETERMINISM_SPAN_S).trace
    c = _arcadia_run(2, "builtin", DETERMINISM_SPAN_S).trace
    assert len(a) == len(b) > 0
    for name in NUMERIC_COLUMNS:
        np.testing.assert_array_equal(
            a.array(name), b.array(name), err_msg=f"column {name} differs for seed 1"
        )
    assert a.columns["source"] == b.columns["source"]
    assert a.columns["mpc_status"] == b.columns["mpc_status"]
    differs = [
        n
        for n in ("gap_m", "lead_v_mps", "s_m")
        if len(a) != len(c) or not np.array_equal(a.array(n), c.array(n), equal_nan=True)
    ]
    assert differs, "seeds 1 and 2 gave identical traffic and ego traces"


class _SlowHostClock:
    """Stand-in for the ``time`` module of :mod:`ecoacc.control.mpc`: every reading is
    ``SLOW_SOLVE_S`` later than the previous one, so each MPC solve appears to take that long."""

    def __init__(self) -> None:
        self._calls = 0

    def perf_counter(self) -> float:
        self._calls += 1
        return time.perf_counter() + SLOW_SOLVE_S * self._calls


SLOW_SOLVE_S = 0.025  # [s] apparent MPC solve time on a slow host (> acc.max_solve_ms)


def test_closed_loop_outcome_does_not_depend_on_host_speed(monkeypatch: pytest.MonkeyPatch) -> None:
    """Same scenario and seed on a fast and on a slow host: the same trajectory (realtime=False)."""
    m = dataclasses.replace(FOLLOW, duration_s=20.0)
    fast = run_maneuver(m).episode.trace
    monkeypatch.setattr(mpc_module, "time", _SlowHostClock())
    slow = run_maneuver(m)
    problems = []
    if slow.summary.fallback_steps:
        problems.append(
            f"{slow.summary.fallback_steps} fallback steps {slow.summary.control_sources}"
        )
    dv = np.max(np.abs(slow.col("v_mps") - fast.array("v_mps")))
    if dv > 1e-9:
        problems.append(f"speed differs by up to {dv:.2f} m/s")
    assert not problems, "slow host changed the outcome: " + "; ".join(problems)


def test_arcadia_free_flow_eco_acc_completes_without_stops() -> None:
    """The full 2.6 km corridor, no traffic: eco-acc gets through every green window."""
    s = _arcadia_run(0, "none").summary.to_dict()
    problems = []
    if not s["completed"]:
        problems.append(f"did not complete (travel {s['travel_time_s']:.1f} s)")
    if s["red_light_violations"]:
        problems.append(f"red-light violations: {s['red_light_violation_events']}")
    if s["stops"]:
        problems.append(f"{s['stops']} stop(s)")
    assert not problems, "; ".join(problems)


def test_scenario_builder_keeps_only_scripted_traffic() -> None:
    """The maneuver scenario has no random traffic sources (density, inflow, turns, cut-ins)."""
    sc = build_scenario(FOLLOW)
    t = sc.traffic
    sources = (t.density_veh_per_km, t.side_inflow_veh_per_h, t.turn_prob, t.cut_in_rate_per_km)
    assert sources == (0.0, 0.0, 0.0, 0.0)
    assert sc.road.length_m == FOLLOW.road_length_m and sc.signals == ()


def test_negative_position_at_reset_keeps_the_loop_running() -> None:
    """A corrupted reset observation (s = -1 m, e.g. an injected sensor fault) must not reach the
    eco planner (it rejects a negative position with ConfigError): the loop keeps running."""

    class NegativeStart:
        def __init__(self, env):
            self.env = env

        def __getattr__(self, name):
            return getattr(self.env, name)

        def reset(self, *a, **k):
            return dataclasses.replace(self.env.reset(*a, **k), s_m=-1.0)

    sc = load_scenario("arcadia")
    env = NegativeStart(BuiltinCorridorEnv(sc, traffic="none"))
    try:
        res = run_episode(sc, env, seed=0, options=LoopOptions(controller="eco-acc", max_time_s=20.0), traffic="none")
    finally:
        env.close()
    assert res.trace.array("s_m")[-1] > 100.0  # drove on (20 s at up to 15 m/s)


def test_infeasible_plan_falls_back_to_the_cruise_reference() -> None:
    """A deadline of 56 s on arcadia's first 800 m (free flow at 15 m/s: 53 s) that no schedule
    through its two crossing windows meets: the eco planner reports the plan infeasible, and
    eco-acc must then drive on the ACC-only cruise reference (and say so) instead of following
    the penalised policy (which crawled at the minimum speed on SUMO's actuated programs)."""
    base = load_scenario("arcadia")
    sc = base.replace(road=dataclasses.replace(base.road, length_m=800.0),
                      signals=tuple(sg for sg in base.signals if sg.position_m < 500.0))
    sc = sc.with_eco(max_travel_time_s=56.0)
    assert len(sc.signals) == 2
    env = BuiltinCorridorEnv(sc, traffic="none")
    try:
        res = run_episode(sc, env, seed=0, options=LoopOptions(controller="eco-acc", max_time_s=600.0), traffic="none")
    finally:
        env.close()
    s = res.summary.to_dict()
    assert s["initial_plan_feasible"] is False
    assert s["completed"], f"stopped at {res.trace.array('s_m')[-1]:.0f} m"
    assert s["planner_infeasible_steps"] > 0
    assert s["red_light_violations"] == 0
    # on the cruise reference: at the speed limit whenever the ACC is free to follow it (no red
    # ahead): the trip takes at most the free-flow time plus the waits at the two reds
    v_ref = res.trace.array("v_ref_mps")
    infeasible = s["planner_infeasible_steps"]
    assert np.sum(np.isclose(v_ref, sc.road.speed_limit_mps)) >= infeasible
