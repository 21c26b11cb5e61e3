"""Fault models: validation, exact SPaT latency, loss and outage, timing error size, determinism."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ecoacc.config.scenario import RoadConfig, load_scenario
from ecoacc.envs.builtin import BuiltinCorridorEnv, EnvOptions
from ecoacc.errors import ConfigError
from ecoacc.models.signals import Phase, SignalTimeline
from ecoacc.reliability.faults import FaultSpec, FaultyEnv

STEPS = 400  # [-] 80 s of simulated time


@pytest.fixture(scope="module")
def corridor():
    sc = load_scenario("arcadia")
    return sc.replace(road=RoadConfig(length_m=2600.0, speed_limit_mps=15.0))


def _drive(sc, faults, seed=0, steps=STEPS, torque=0.0):
    env = FaultyEnv(BuiltinCorridorEnv(sc, traffic="none", options=EnvOptions()), faults)
    obs = [env.reset(seed)]
    for _ in range(steps):
        o, _ = env.step(torque)  # standing still: every signal stays ahead
        obs.append(o)
    return env, obs


@pytest.mark.parametrize(
    "bad",
    [{"spat_loss_prob": 1.5}, {"spat_latency_s": -0.1}, {"mpc_failure_prob": math.nan}, {"radar_dropout_prob": -1.0}],
)
def test_fault_spec_rejects_bad_values(bad):
    with pytest.raises(ConfigError, match=next(iter(bad))):
        FaultSpec(**bad)


def test_fault_spec_from_dict_rejects_unknown_key():
    with pytest.raises(ConfigError, match="no such key"):
        FaultSpec.from_dict({"spat_los_prob": 0.1})


@pytest.mark.parametrize("latency_s", [0.0015, 0.07, 0.15, 1.3])
def test_latency_messages_describe_the_past_exactly(corridor, latency_s):
    _, obs = _drive(corridor, FaultSpec(spat_latency_s=latency_s))
    tls = [SignalTimeline(s) for s in corridor.signals]
    checked = 0
    for o in obs:
        for m in o.spat:
            assert m.timestamp_s == pytest.approx(o.t_s - latency_s)
            tl = tls[m.signal_index]
            t_l = m.timestamp_s
            assert m.phase == tl.phase_at(t_l + 1e-6)
            assert m.time_to_change_s == pytest.approx(tl.time_to_change_s(t_l + 1e-6), abs=1e-5)
            checked += 1
    assert checked > STEPS


@pytest.mark.parametrize("p", [0.1, 0.3, 0.5])
def test_loss_rate(corridor, p):
    env, obs = _drive(corridor, FaultSpec(spat_loss_prob=p))
    n = len(corridor.signals) * len(obs)
    lost = env.injected["spat_lost"]
    assert lost / n == pytest.approx(p, abs=4.0 * math.sqrt(p * (1 - p) / n))


@pytest.mark.parametrize("length_s", [1.0, 3.0, 10.0])
def test_outage_silences_spat(corridor, length_s):
    _, obs = _drive(corridor, FaultSpec(spat_outage_s=length_s, spat_outage_start_s=20.0))
    silent = [o.t_s for o in obs if not o.spat]
    assert silent[0] == pytest.approx(20.0) and silent[-1] == pytest.approx(20.0 + length_s - 0.2)
    assert len(silent) == round(length_s / 0.2)


def test_actuated_timing_error_has_the_stated_mean_absolute_error(corridor):
    errors = []
    for seed in range(6):
        env, obs = _drive(corridor, FaultSpec(spat_timing_mae_s=1.1), seed=seed, steps=1500)
        errors.extend(env._timing_errors.values())
    e = np.asarray(errors)
    assert len(e) > 150
    assert np.mean(np.abs(e)) == pytest.approx(1.1, rel=0.2)


def test_yellow_is_broadcast_exactly(corridor):
    _, obs = _drive(corridor, FaultSpec(spat_timing_mae_s=3.0), steps=800)
    tls = [SignalTimeline(s) for s in corridor.signals]
    yellows = [(o.t_s, m) for o in obs for m in o.spat if m.phase == Phase.YELLOW]
    assert yellows
    for t, m in yellows:
        assert m.time_to_change_s == pytest.approx(tls[m.signal_index].time_to_change_s(t), abs=1e-6)


def test_invalid_values_are_injected_and_deterministic(corridor):
    f = FaultSpec(invalid_value_prob=0.3)
    env1, o1 = _drive(corridor, f, seed=3, steps=100)
    env2, o2 = _drive(corridor, f, seed=3, steps=100)
    assert env1.injected == env2.injected and sum(env1.injected.values()) > 10
    assert [repr(a) for a in o1] == [repr(b) for b in o2]


def test_truth_log_is_not_corrupted(corridor):
    env, _ = _drive(corridor, FaultSpec(invalid_value_prob=1.0), steps=50)
    assert all(math.isfinite(r.v_mps) and math.isfinite(r.s_m) for r in env.truth)


def test_faults_do_not_change_the_environment_draws(corridor):
    sc = dataclasses.replace(corridor)
    clean = BuiltinCorridorEnv(sc, traffic="builtin", options=EnvOptions(initial_v_mps=10.0))
    faulty = FaultyEnv(
        BuiltinCorridorEnv(sc, traffic="builtin", options=EnvOptions(initial_v_mps=10.0)),
        FaultSpec(spat_loss_prob=0.5, invalid_value_prob=0.5),
    )
    clean.reset(5)
    faulty.reset(5)
    for _ in range(100):
        _, i1 = clean.step(0.0)
        _, i2 = faulty.step(0.0)
        assert i1 == i2


def test_a_blind_radar_reports_no_cut_out():
    """A radar dropout covers every step (probability 1): the tracker sees nothing, so a cut-out
    the environment reports is not passed on; without the dropout it is."""
    from ecoacc.models.observation import RadarTrack

    sc = load_scenario("arcadia")

    class _CutOutEnv(BuiltinCorridorEnv):
        def step(self, torque):
            obs, info = super().step(torque)
            return dataclasses.replace(obs, radar=RadarTrack(gap_m=20.0, rel_speed_mps=0.0), radar_cut_out=True), info

    for prob, expect in ((1.0, False), (0.0, True)):
        env = FaultyEnv(_CutOutEnv(sc, traffic="none", options=EnvOptions()), FaultSpec(radar_dropout_prob=prob))
        env.reset(0)
        obs = [env.step(0.0)[0] for _ in range(5)]
        assert all(o.radar_cut_out is expect for o in obs)
        assert all((o.radar is None) == (prob == 1.0) for o in obs)
