"""Behaviour of the built-in corridor beyond the shared contract: events, options, errors."""

from __future__ import annotations

import dataclasses
import functools
import math

import pytest
from env_contract import (
    check_determinism,
    check_radar_matches_true_gap,
    check_spat_matches_red_windows,
    follow_driver,
)

from ecoacc.config.scenario import (
    Pmf,
    TrafficEvent,
    load_scenario,
    scenario_from_mapping,
    scenario_to_mapping,
)
from ecoacc.envs.builtin import BuiltinCorridorEnv, EnvOptions
from ecoacc.errors import ConfigError, SimulatorError
from ecoacc.models.vehicle import VehicleModel


@functools.cache
def _arcadia():
    return load_scenario("arcadia")


def _adaptive():
    sc = _arcadia()
    ext = Pmf(values=(0.0, 5.0, 10.0), probs=(0.5, 0.3, 0.2))
    return sc.replace(
        signals=tuple(
            dataclasses.replace(s, adaptive=True, red_extension_s=ext) for s in sc.signals
        )
    )


def _empty_road(**opts):
    """Built-in traffic mode but no vehicles of its own: only the scripted ones appear."""
    sc = _arcadia()
    sc = sc.replace(
        traffic=dataclasses.replace(sc.traffic, side_inflow_veh_per_h=0.0, turn_prob=0.0)
    )
    return BuiltinCorridorEnv(sc, options=EnvOptions(density_veh_per_km=0.0, **opts))


def _cruise(env, obs, v_target=10.0, steps=1):
    model = VehicleModel(env.scenario.vehicle)
    info = None
    for _ in range(steps):
        a = max(min(0.8 * (v_target - obs.v_mps), 2.0), -3.0)
        obs, info = env.step(float(model.torque_for_accel_nm(a, obs.v_mps)))
    return obs, info


def test_no_traffic_means_no_vehicles():
    env = BuiltinCorridorEnv(
        _arcadia(),
        traffic="none",
        options=EnvOptions(events=(TrafficEvent(kind="cut_in", t_s=1.0),)),
    )
    obs = env.reset(3)
    policy = follow_driver(env)
    for _ in range(500):
        obs, info = env.step(policy(obs))
        assert obs.radar is None and info.true_gap_m is None and not info.collision


def test_builtin_traffic_has_vehicles_ahead_over_the_trip():
    env = BuiltinCorridorEnv(_arcadia())
    obs = env.reset(0)
    policy = follow_driver(env)
    seen = 0
    for _ in range(2000):
        obs, info = env.step(policy(obs))
        seen += info.true_gap_m is not None
        if obs.done:
            break
    assert obs.done and seen > 0.8 * obs.t_s / env.dt_s


def test_adaptive_signals_depend_on_the_seed_and_match_spat():
    check_determinism(lambda: BuiltinCorridorEnv(_adaptive(), traffic="none"), seed_dependent=True)
    check_spat_matches_red_windows(lambda: BuiltinCorridorEnv(_adaptive(), traffic="none"))


def test_radar_noise_within_stated_bound_and_range():
    # the noise is Gaussian with std 0.1 m: 6 std bounds it for this test's few hundred samples
    opts = EnvOptions(radar_gap_noise_std_m=0.1, radar_range_m=60.0)
    check_radar_matches_true_gap(
        lambda: BuiltinCorridorEnv(_arcadia(), options=opts), radar_noise_m=0.6, radar_range_m=60.0
    )


def test_spat_range_limits_messages():
    env = BuiltinCorridorEnv(_arcadia(), traffic="none", options=EnvOptions(spat_range_m=400.0))
    obs = env.reset(0)
    assert [m.signal_index for m in obs.spat] == [0, 1]  # 42 m and 351 m


def test_cut_in_appears_at_its_time_with_its_gap():
    env = _empty_road(events=(TrafficEvent(kind="cut_in", t_s=10.0, gap_m=12.0, speed_mps=8.0),))
    obs = env.reset(0)
    obs, info = _cruise(env, obs, steps=49)
    assert info.true_gap_m is None and obs.t_s == pytest.approx(9.8)
    obs, info = _cruise(env, obs)
    assert info.true_gap_m == pytest.approx(12.0) and info.lead_v_mps == pytest.approx(8.0)
    assert obs.radar is not None and obs.radar.gap_m == pytest.approx(12.0)


def test_slow_vehicle_by_ego_position_and_hard_brake():
    events = (
        TrafficEvent(kind="slow_vehicle", ego_s_m=20.0, gap_m=30.0, speed_mps=4.0),
        TrafficEvent(kind="hard_brake", t_s=30.0, decel_mps2=3.0, duration_s=1.0),
    )
    env = _empty_road(events=events)
    obs = env.reset(0)
    while obs.s_m < 20.0:
        obs, info = _cruise(env, obs, v_target=5.0)
    assert info.true_gap_m == pytest.approx(30.0) and info.lead_v_mps == pytest.approx(4.0)
    while obs.t_s < 30.0 - 1e-6:  # the hard braking is triggered by the step ending at t = 30 s
        obs, info = _cruise(env, obs, v_target=4.0)
    v_before = info.lead_v_mps
    assert v_before == pytest.approx(4.0, abs=0.05)
    obs, info = _cruise(env, obs, v_target=4.0, steps=5)
    assert v_before - info.lead_v_mps == pytest.approx(3.0, abs=0.05)  # 3 m/s^2 for 1 s


def test_collision_is_reported_and_the_vehicle_removed():
    env = _empty_road(
        events=(TrafficEvent(kind="slow_vehicle", t_s=1.0, gap_m=5.0, speed_mps=0.1),)
    )
    obs = env.reset(0)
    veh = env.scenario.vehicle
    collided = False
    for _ in range(100):
        obs, info = env.step(veh.wheel_torque_max_nm)
        if info.collision:
            collided = True
            assert info.true_gap_m <= 0.0
            break
    assert collided
    obs, info = env.step(0.0)
    assert info.true_gap_m is None and not info.collision


def test_actuator_lag_and_mismatch():
    sc = _arcadia()
    env = BuiltinCorridorEnv(sc, traffic="none", options=EnvOptions(actuator_tau_s=0.5))
    env.reset(0)
    _, info = env.step(1000.0)
    assert info.applied_torque_nm == pytest.approx(1000.0 * (1.0 - math.exp(-0.2 / 0.5)))
    _, info = env.step(1e9)  # commands are clamped to the torque limit before the lag
    assert info.applied_torque_nm < sc.vehicle.wheel_torque_max_nm
    heavy = BuiltinCorridorEnv(sc, traffic="none", options=EnvOptions(mass_factor=1.2))
    light = BuiltinCorridorEnv(sc, traffic="none")
    heavy.reset(0)
    light.reset(0)
    oh, _ = heavy.step(1500.0)
    ol, _ = light.step(1500.0)
    assert oh.v_mps < ol.v_mps


def test_initial_state_options():
    env = BuiltinCorridorEnv(
        _arcadia(),
        traffic="none",
        options=EnvOptions(initial_s_m=500.0, initial_v_mps=10.0, initial_t_s=30.0),
    )
    obs = env.reset(0)
    assert (obs.t_s, obs.s_m, obs.v_mps) == (30.0, 500.0, 10.0)
    assert obs.spat[0].signal_index == 2
    hold_nm = float(VehicleModel(env.scenario.vehicle).torque_for_accel_nm(0.0, 10.0))
    obs, info = env.step(hold_nm)
    assert obs.v_mps == pytest.approx(10.0, abs=1e-3)
    assert info.applied_torque_nm == pytest.approx(hold_nm)


def test_errors_are_clear():
    with pytest.raises(ConfigError, match="traffic"):
        BuiltinCorridorEnv(_arcadia(), traffic="sumo")
    with pytest.raises(ConfigError, match="options.actuator_tau_s"):
        EnvOptions(actuator_tau_s=-1.0)
    with pytest.raises(ConfigError, match="exactly one of t_s and ego_s_m"):
        TrafficEvent(kind="cut_in")
    env = BuiltinCorridorEnv(
        _arcadia(), traffic="none", options=EnvOptions(initial_s_m=2598.0, initial_v_mps=15.0)
    )
    with pytest.raises(SimulatorError, match="reset"):
        env.step(0.0)
    env.reset(0)
    with pytest.raises(ConfigError, match="torque_nm"):
        env.step(float("nan"))
    obs, _ = env.step(0.0)
    assert obs.done
    with pytest.raises(SimulatorError, match="done"):
        env.step(0.0)
    env.close()
    with pytest.raises(SimulatorError, match="closed"):
        env.reset(0)


def test_traffic_events_round_trip_through_toml_mapping():
    sc = _arcadia()
    ev = TrafficEvent(kind="hard_brake", t_s=12.0, decel_mps2=5.0)
    sc = sc.replace(traffic=dataclasses.replace(sc.traffic, events=(ev,)))
    assert scenario_from_mapping(scenario_to_mapping(sc)).traffic.events == (ev,)


def test_random_cut_ins_follow_the_rate():
    """With cut_in_rate_per_km on an empty road, vehicles appear 8-25 m ahead of the ego."""
    sc = _arcadia()
    traffic = dataclasses.replace(
        sc.traffic, side_inflow_veh_per_h=0.0, turn_prob=0.0, cut_in_rate_per_km=5.0
    )
    env = BuiltinCorridorEnv(
        sc.replace(traffic=traffic), options=EnvOptions(density_veh_per_km=0.0)
    )
    obs = env.reset(4)
    appeared, prev_gap = [], None
    policy = follow_driver(env)
    while not obs.done and obs.t_s < 600.0:
        obs, info = env.step(policy(obs))
        gap = info.true_gap_m
        if gap is not None and (prev_gap is None or gap < prev_gap - 5.0):
            appeared.append(gap)
        prev_gap = gap
    assert obs.done
    assert 3 <= len(appeared) <= 30, f"{len(appeared)} cut-ins over 2.6 km at 5 per km"
    assert all(8.0 - 1.0 <= g <= 25.0 for g in appeared), appeared


@pytest.mark.parametrize("v_mps", [15.0, 30.0])
def test_a_collision_cannot_tunnel_through_a_car(v_mps):
    """A stopped car cuts in 0.1 m ahead; the ego keeps its speed for one step. At 30 m/s it
    moves v dt = 6 m, more than gap + car length (0.1 + 4.5 m): the bodies overlapped within
    the step, so a collision is reported, with the gap negative, at 15 m/s as at 30 m/s."""
    sc = _arcadia()
    sc = sc.replace(road=dataclasses.replace(sc.road, speed_limit_mps=30.0), signals=())
    sc = sc.replace(traffic=dataclasses.replace(sc.traffic, side_inflow_veh_per_h=0.0, turn_prob=0.0))
    env = BuiltinCorridorEnv(sc, options=EnvOptions(density_veh_per_km=0.0, initial_v_mps=v_mps, events=(
        TrafficEvent(kind="cut_in", t_s=1.0, gap_m=0.1, speed_mps=0.0),)))
    model = VehicleModel(sc.vehicle)
    obs = env.reset(0)
    hits, first_contact_gap = 0, None
    for _ in range(10):
        obs, info = env.step(float(model.torque_for_accel_nm(0.0, obs.v_mps)))
        hits += info.collision
        if info.collision and first_contact_gap is None:
            first_contact_gap = info.true_gap_m
    assert hits == 1
    # the oracle: the gap after the step is the cut-in gap minus the ego's travel in it
    assert first_contact_gap == pytest.approx(0.1 - v_mps * env.dt_s, abs=0.2)


@pytest.mark.parametrize("turn_prob", [0.0, 0.5])
def test_a_lead_that_turns_off_is_reported_as_a_radar_cut_out(turn_prob):
    """Half the vehicles that cross a stop line turn off: a loss of the tracked lead within
    radar range (no track, or the next one >= 5 m farther) is flagged ``radar_cut_out`` exactly
    when it turned. Oracle: at the previous step the lead's front (ego + gap + its length) was
    within the step's travel (its speed dt, + 1 m) before a stop line, where vehicles turn
    (nothing else removes a vehicle here); with turn_prob 0 the radar never reports a cut-out."""
    sc = _arcadia()
    sc = sc.replace(traffic=dataclasses.replace(sc.traffic, side_inflow_veh_per_h=0.0, turn_prob=turn_prob))
    env = BuiltinCorridorEnv(sc, options=EnvOptions(density_veh_per_km=40.0))
    obs = env.reset(1)
    policy = follow_driver(env)
    lines = [s.position_m for s in sc.signals]
    flagged = 0
    while not obs.done and obs.t_s < 900.0:
        prev = obs
        obs, _info = env.step(policy(obs))
        lost = prev.radar is not None and (obs.radar is None or obs.radar.gap_m > prev.radar.gap_m + 5.0)
        turned = False
        if lost and prev.radar.gap_m < 140.0:
            front = prev.s_m + prev.radar.gap_m + sc.traffic.vehicle_length_m
            v_lead = prev.radar.lead_speed_mps(prev.v_mps)
            turned = any(-1.0 <= line - front <= v_lead * env.dt_s + 1.0 for line in lines)
        assert obs.radar_cut_out == turned, (obs.t_s, prev.radar, obs.radar)
        flagged += obs.radar_cut_out
    assert obs.done
    assert flagged >= (3 if turn_prob else 0) and (turn_prob or flagged == 0)
