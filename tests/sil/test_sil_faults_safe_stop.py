"""The fault specs of ``ecoacc sil --fault`` and the vehicle interface's controlled stop.

The controlled stop is checked against kinematics: the car, integrated step by step under the
commanded deceleration, stops before a red stop line within reach, stops behind a lead braking
to a stop, goes through a green it clears, and stays within the comfort limits when it can.
"""

from __future__ import annotations

import math

import pytest

from ecoacc.errors import ConfigError
from ecoacc.sil.faults import DEFAULT_AT_S, Fault, parse_fault, parse_faults
from ecoacc.sil.safe_stop import (
    COMFORT_DECEL_MPS2,
    COMFORT_JERK_MPS3,
    LEAD_DECEL_MPS2,
    StopInput,
    safe_stop_accel,
)

DT_S = 0.2
MAX_DECEL_MPS2 = 7.0


@pytest.mark.parametrize(("spec", "want"), [
    ("kill:planner@60", Fault("kill", "planner", 60.0, spec="kill:planner@60")),
    ("kill:acc@12.5s", Fault("kill", "acc", 12.5, spec="kill:acc@12.5s")),
    ("restart:planner", Fault("restart", "planner", DEFAULT_AT_S, spec="restart:planner")),
    ("delay:spat=150ms", Fault("delay", "spat", delay_s=0.15, spec="delay:spat=150ms")),
    ("delay:radar=0.4s", Fault("delay", "radar", delay_s=0.4, spec="delay:radar=0.4s")),
    ("drop:radar=30%", Fault("drop", "radar", probability=0.3, spec="drop:radar=30%")),
    ("bus-off@45", Fault("bus-off", "acc", 45.0, spec="bus-off@45")),
])
def test_each_fault_form_parses_to_its_fault(spec: str, want: Fault) -> None:
    got = parse_fault(spec)
    assert got == want


@pytest.mark.parametrize(("spec", "says"), [
    ("kill:traffic@10", "traffic is the simulation itself"),
    ("kill:brakes@10", "a node among planner, acc"),
    ("kill:vehicle-interface@10", "a node among planner, acc"),
    ("delay:state=100ms", "a topic among spat, radar, reference"),
    ("delay:spat=20s", "a delay in (0, 10] s"),
    ("drop:radar=130%", "a loss in (0, 100] %"),
    ("drop:spat=0%", "a loss in (0, 100] %"),
    ("explode:acc", "one of the forms"),
    ("delay:spat=150", "one of the forms"),
])
def test_a_bad_fault_names_the_spec_and_what_is_allowed(spec: str, says: str) -> None:
    with pytest.raises(ConfigError) as e:
        parse_fault(spec)
    assert spec in str(e.value) and says in str(e.value)


def test_one_fault_per_node_and_per_topic() -> None:
    with pytest.raises(ConfigError, match="one fault per node"):
        parse_faults(["kill:acc@10", "bus-off@20"])
    with pytest.raises(ConfigError, match="one fault per topic"):
        parse_faults(["drop:radar=10%", "drop:radar=20%"])
    assert len(parse_faults(["drop:radar=10%", "delay:radar=100ms", "kill:planner@5"])) == 3


@pytest.mark.parametrize(("kw", "field", "says"), [
    ({"clock": "sync"}, "--clock", "one of realtime, lockstep"),
    ({"clock": "lockstep", "step_timeout_s": 0.0}, "--step-timeout", "[0.05, 600]"),
    ({"step_timeout_s": float("nan")}, "--step-timeout", "[0.05, 600]"),
    ({"time_scale": 0.0}, "--time-scale", "(0, 100]"),
])
def test_a_bad_sil_option_names_the_field_and_what_is_allowed(kw: dict, field: str, says: str) -> None:
    pytest.importorskip("cantools")
    from ecoacc.sil.launcher import SilOptions

    with pytest.raises(ConfigError) as e:
        SilOptions(**kw)
    assert field in str(e.value) and says in str(e.value)


def drive(x0_m: float, v0_mps: float, *, line_m: float | None = None, phase: str | None = None,
          time_to_red_s: float | None = None, lead_x_m: float | None = None, lead_v_mps: float = 0.0,
          lead_decel_mps2: float = 0.0, steps: int = 400) -> dict:
    """Integrate the car under the controlled stop (exact kinematics per step) until it stands."""
    x, v, a_prev, t = x0_m, v0_mps, 0.0, 0.0
    xl, vl = lead_x_m, lead_v_mps
    going = False
    min_gap = math.inf
    worst_decel = 0.0
    emergency = False
    crossed_at = None
    for _ in range(steps):
        ttr = None if time_to_red_s is None else max(time_to_red_s - t, 0.0)
        ph = phase if ttr is None or ttr > 0.0 else "red"
        inp = StopInput(v_mps=v, a_prev_mps2=a_prev, dt_s=DT_S, max_decel_mps2=MAX_DECEL_MPS2,
                        stop_line_m=None if line_m is None or x > line_m else line_m - x, phase=ph,
                        time_to_red_s=ttr, gap_m=None if xl is None else xl - x, lead_v_mps=vl)
        out = safe_stop_accel(inp, going=going)
        going = going or out.decision == "go"
        a = out.accel_mps2
        assert a <= 0.0
        worst_decel = max(worst_decel, -a)
        emergency |= out.emergency
        t_stop = v / -a if a < 0 else math.inf
        tau = min(DT_S, t_stop)
        x_new = x + v * tau + 0.5 * a * tau * tau
        if line_m is not None and x < line_m <= x_new and crossed_at is None:
            crossed_at = t
        x, v = x_new, max(v + a * DT_S, 0.0)
        if xl is not None:
            tl = min(DT_S, vl / lead_decel_mps2) if lead_decel_mps2 > 0 else DT_S
            xl += vl * tl - 0.5 * lead_decel_mps2 * tl * tl
            vl = max(vl - lead_decel_mps2 * DT_S, 0.0)
            min_gap = min(min_gap, xl - x)
        a_prev, t = a, t + DT_S
        if v <= 0.0 and (xl is None or vl <= 0.0):
            break
    return {"x": x, "v": v, "min_gap": min_gap, "worst_decel": worst_decel, "emergency": emergency,
            "crossed_at": crossed_at, "t": t}


def test_an_open_road_stop_is_at_the_comfort_deceleration_reached_at_the_comfort_jerk() -> None:
    r = drive(0.0, 15.0)
    assert r["v"] == 0.0 and not r["emergency"]
    assert r["worst_decel"] == pytest.approx(COMFORT_DECEL_MPS2, abs=1e-9)
    # distance: the jerk ramp then the constant deceleration; within one step's travel of the analytic
    ramp_s = COMFORT_DECEL_MPS2 / COMFORT_JERK_MPS3
    v_after = 15.0 - 0.5 * COMFORT_DECEL_MPS2 * ramp_s
    analytic = 15.0 * ramp_s - COMFORT_JERK_MPS3 * ramp_s**3 / 6 + v_after**2 / (2 * COMFORT_DECEL_MPS2)
    assert r["x"] == pytest.approx(analytic, abs=15.0 * DT_S)


def test_a_red_line_within_comfort_reach_is_never_crossed() -> None:
    for d in (20.0, 35.0, 50.0):  # comfort needs about 60 m from 15 m/s: these need more braking
        r = drive(0.0, 15.0, line_m=d, phase="red", time_to_red_s=0.0)
        assert r["crossed_at"] is None and r["x"] <= d, d
        assert r["emergency"] == (15.0**2 / (2 * (d - 1.0)) > COMFORT_DECEL_MPS2)


def test_a_yellow_that_cannot_be_cleared_is_a_stop_and_a_green_that_can_is_a_go() -> None:
    stop = drive(0.0, 15.0, line_m=40.0, phase="yellow", time_to_red_s=1.0)
    assert stop["crossed_at"] is None
    go = drive(0.0, 15.0, line_m=40.0, phase="green", time_to_red_s=10.0)
    assert go["crossed_at"] is not None and go["crossed_at"] <= 10.0 - 0.5


def test_the_stop_stays_behind_a_lead_braking_to_a_stop() -> None:
    for gap, decel in ((30.0, 3.0), (15.0, LEAD_DECEL_MPS2), (50.0, 1.0)):
        r = drive(0.0, 15.0, lead_x_m=gap, lead_v_mps=15.0, lead_decel_mps2=decel)
        assert r["min_gap"] > 0.0, (gap, decel)
