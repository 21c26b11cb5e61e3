"""GLOSA baseline: SUMO's GLOSA-equipped ego through SUMO traffic, measured as run_episode."""

from __future__ import annotations

import functools
import math

import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.errors import ConfigError

pytest.importorskip("libsumo")
pytestmark = pytest.mark.sumo

from ecoacc.baselines.glosa import GlosaCorridor, GlosaOptions, run_glosa_episode  # noqa: E402
from ecoacc.envs.base import Environment  # noqa: E402
from ecoacc.envs.sumo import SumoCorridorEnv, SumoOptions  # noqa: E402
from ecoacc.sim.loop import LoopOptions, run_episode  # noqa: E402
from ecoacc.sim.summary import TRACE_COLUMNS  # noqa: E402

SHORT_TRIP_S = 20.0  # [s] reference episode, only for its keys
SUMMARY_KEYS_NULL = ("mpc_solve_ms", "planner_solve_ms")


@functools.cache
def _arcadia():
    return load_scenario("arcadia")


@functools.cache
def _glosa_trip():
    return run_glosa_episode(_arcadia(), seed=0)


def test_glosa_trip_completes_safely():
    """A whole GLOSA trip on arcadia: reaches the end, no collision, no red-light crossing."""
    res = _glosa_trip()
    s = res.summary.to_dict()
    assert s["completed"], f"stopped at {s['distance_m']:.0f} m after {s['travel_time_s']} s"
    assert s["collisions"] == 0, s
    assert s["red_light_violations"] == 0, s["red_light_violation_events"]
    assert s["controller"] == "glosa" and s["traffic"] == "sumo"
    assert s["min_gap_m"] is None or s["min_gap_m"] > 0.0
    assert 0.0 < s["wheel_energy_kwh"] <= s["wheel_energy_kwh_at_equal_final_speed"]
    assert s["planner_solves"] == 0 and s["initial_plan_feasible"] is None
    for key in SUMMARY_KEYS_NULL:
        assert s[key] == {"median": None, "p99": None, "max": None}
    # the speed never exceeds the limit (max-speedfactor 1)
    assert max(res.trace.columns["v_mps"]) <= _arcadia().road.speed_limit_mps + 1e-6


def test_glosa_has_the_summary_and_trace_of_run_episode():
    env = SumoCorridorEnv(_arcadia())
    try:
        ref = run_episode(_arcadia(), env, seed=0,
                          options=LoopOptions(controller="acc-only", max_time_s=SHORT_TRIP_S))
    finally:
        env.close()
    res = _glosa_trip()
    assert list(res.summary.to_dict()) == list(ref.summary.to_dict())
    assert tuple(res.trace.columns) == TRACE_COLUMNS
    assert len({len(v) for v in res.trace.columns.values()}) == 1
    assert set(res.trace.columns["source"]) == {"glosa"}
    assert all(math.isnan(x) for x in res.trace.columns["v_ref_mps"])
    assert len(res.red_windows) == len(_arcadia().signals)


def test_glosa_energy_is_the_plant_energy_of_sumos_motion():
    """E = sum max(F ds, 0) with F = m a + F_res(v): recomputed from the trace."""
    res = _glosa_trip()
    sc = _arcadia()
    tr = res.trace
    s = tr.array("s_m")
    torque = tr.array("wheel_torque_nm")
    ds = list(s[1:] - s[:-1]) + [sc.road.length_m - s[-1]]
    e = sum(max(t / sc.vehicle.wheel_radius_m * d, 0.0) for t, d in zip(torque, ds, strict=True))
    # the last step overshoots the road end: it is counted in full by the run
    assert res.summary.wheel_energy_kwh * 3.6e6 == pytest.approx(e, rel=2e-2)


def test_glosa_corridor_is_driven_by_sumo_not_commanded():
    """GLOSA is a driver: its corridor takes no torque (not an Environment) and advances in
    steps of dt with SUMO's motion; the plant environment has no SUMO-driven mode."""
    env = GlosaCorridor(_arcadia(), options=SumoOptions(warmup_s=10.0))
    try:
        assert not isinstance(env, Environment) and not hasattr(env, "step")
        env.reset(0)
        obs, info = env.advance()
        assert obs.t_s == pytest.approx(env.dt_s)
        assert info.true_gap_m is None or info.true_gap_m > 0.0
    finally:
        env.close()
    assert isinstance(SumoCorridorEnv(_arcadia()), Environment)
    assert not hasattr(SumoCorridorEnv, "advance")


def test_bad_glosa_option_is_refused():
    with pytest.raises(ConfigError, match="glosa.range_m"):
        GlosaOptions(range_m=-1.0)
    with pytest.raises(ConfigError, match="glosa.max_speedfactor"):
        GlosaOptions(max_speedfactor=0.5)


def test_glosa_records_the_other_vehicles_on_its_lane_like_the_closed_loop():
    """The trip figure of a GLOSA run shows its traffic: the same sampling and the same check as
    the closed loop's in SUMO (the nearest vehicle ahead a vehicle length beyond the true gap)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "envs" / "sumo"))
    from test_sumo_env import _check_surrounding  # noqa: PLC0415 - the closed loop's own check

    _check_surrounding(_glosa_trip())
