"""Every safety counter counts: a blind driver (constant speed, no signal, no lead) is driven
through reds and into a stopped car, and the loop's counters must equal an oracle computed
from the signal programs and the kinematics by hand, not from the project's metrics. The summary
holds the ground-truth evaluator's counts; ``counter_mismatches`` must be empty, so the live
counters of the loop count the same."""

from __future__ import annotations

import numpy as np
import pytest
from test_energy_oracles import HoldSpeed  # the blind driver: holds its speed, sees nothing

from ecoacc.config.scenario import RoadConfig, SignalConfig, TrafficConfig, TrafficEvent, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv, EnvOptions
from ecoacc.sim.loop import LoopOptions, run_episode

V_MPS = 12.0  # [m/s] the blind driver's speed (the road allows 15)
SIGNALS = (  # t at the line = x / 12 (+ 0 s): 25, 41.67, 58.33 s
    SignalConfig(position_m=300.0, cycle_s=60.0, red_s=30.0, yellow_s=3.0, offset_s=-10.0),  # red at 25 s
    SignalConfig(position_m=500.0, cycle_s=60.0, red_s=30.0, yellow_s=3.0, offset_s=-20.0),  # green at 41.7 s
    SignalConfig(position_m=700.0, cycle_s=80.0, red_s=40.0, yellow_s=4.0, offset_s=10.0),  # red at 58.3 s
)


def red_at(sig: SignalConfig, t_s: float) -> bool:
    """The program by hand: each cycle starts at ``offset`` with green, then yellow, then red."""
    u = (t_s - sig.offset_s) % sig.cycle_s
    return u >= sig.cycle_s - sig.red_s


def _drive(sc, *, traffic: TrafficConfig | None = None, max_time_s: float = 80.0):
    env = BuiltinCorridorEnv(sc, traffic="builtin" if traffic is not None else "none",
                             options=EnvOptions(initial_v_mps=V_MPS))
    return run_episode(sc, env, seed=0, acc=HoldSpeed(sc),
                       options=LoopOptions(controller="acc-only", max_time_s=max_time_s))


def _scenario(**kw):
    base = load_scenario("arcadia")
    return base.replace(road=RoadConfig(length_m=900.0, speed_limit_mps=15.0), **kw)


def test_every_red_crossed_is_counted_once_and_no_green_one():
    sc = _scenario(signals=SIGNALS)
    res = _drive(sc)
    t, s = res.trace.array("t_s"), res.trace.array("s_m")
    assert np.allclose(res.trace.array("v_mps"), V_MPS, atol=0.05)  # the driver is what it claims
    oracle = []
    for i, sig in enumerate(SIGNALS):
        k = int(np.argmax(s >= sig.position_m))
        # the trace holds the state at each step's start: the line is passed in step k - 1
        tc = t[k - 1] + (sig.position_m - s[k - 1]) / V_MPS
        if red_at(sig, tc):
            oracle.append((i, tc))
    assert [i for i, _ in oracle] == [0, 2]  # the design above: red, green, red
    summ = res.summary
    assert summ.red_light_violations == len(oracle)
    assert summ.counter_mismatches == {}  # the loop's live counter agrees with the evaluator
    got = [(e.signal_index, e.t_s, e.v_mps) for e in summ.red_light_violation_events]
    assert [g[0] for g in got] == [i for i, _ in oracle]
    for (_, tc), (_, te, ve) in zip(oracle, got, strict=True):
        assert te == pytest.approx(tc, abs=0.05)  # [s] a 12 m/s step is 2.4 m: interpolated
        assert ve == pytest.approx(V_MPS, abs=0.05)


def test_driving_into_a_stopped_car_is_one_collision():
    """A car appears 15 m ahead at rest at t = 5 s (then it starts off, like any car of the
    built-in traffic); the driver at 12 m/s hits it between 15 / 12 s later (had it stayed) and
    15 / (12 - v_L) s later (v_L: its speed at the contact, reached monotonically from 0), and
    the contact counts once."""
    ev = TrafficEvent(kind="cut_in", t_s=5.0, gap_m=15.0, speed_mps=0.0)
    tr = TrafficConfig(density_veh_per_km=0.0, side_inflow_veh_per_h=0.0, events=(ev,))
    sc = _scenario(signals=(), traffic=tr)
    res = _drive(sc, traffic=tr, max_time_s=20.0)
    t = res.trace.array("t_s")
    gap_raw = res.trace.array("gap_m")  # at each step's start
    gap, v_lead = np.nan_to_num(gap_raw, nan=np.inf), res.trace.array("lead_v_mps")
    k_cut = int(np.argmax(np.isfinite(gap_raw)))
    assert t[k_cut] == pytest.approx(5.0, abs=1e-9) and gap[k_cut] == pytest.approx(15.0, abs=0.01)
    hit = np.flatnonzero(gap <= 0.0)
    assert hit.size >= 1
    k_hit = int(hit[0])  # the contact began within step k_hit - 1
    assert np.all(np.diff(v_lead[k_cut:k_hit + 1]) >= -1e-9)
    t_lo = t[k_cut] + 15.0 / V_MPS
    t_hi = t[k_cut] + 15.0 / (V_MPS - v_lead[k_hit])
    assert t_lo - 1e-9 <= t[k_hit] and t[k_hit - 1] <= t_hi + 1e-9
    assert res.summary.collisions == 1
    assert res.summary.counter_mismatches == {}
