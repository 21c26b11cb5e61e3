"""The deterministic braking fallback (``ecoacc.control.fallback``), case by case.

Each expected deceleration is worked out by hand from the rule and arcadia's numbers: braking
profile 4 m/s^2, d_min 3 m, a lead assumed to brake at up to 6 m/s^2, dt 0.2 s, a margin of 1.1
on the bare ``v^2 / (2 d)``, the brake limit passed in (8 m/s^2 here). The distance to stop in
is the obstacle's less the half step of travel ``0.1 v``; the profile coasts while that distance
exceeds ``v^2 / 8 + 0.2 v`` and the requirement is below 4 m/s^2, brakes at least 4 m/s^2
otherwise, at most the limit; above a speed limit it brings the excess off (within 1 s at the
limit itself, in time for a lower limit ahead).
"""

from __future__ import annotations

import logging

import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.control.fallback import RateLimitedLog, braking_decel_mps2, braking_torque_nm
from ecoacc.models.vehicle import VehicleModel

LIMIT = 8.0


@pytest.fixture(scope="module")
def acc():
    a = load_scenario("arcadia").acc
    assert (a.brake_decel_mps2, a.d_min_m, a.lead_decel_max_mps2, a.dt_s) == (4.0, 3.0, 6.0, 0.2)
    return a


@pytest.mark.parametrize(("v", "stop", "gap", "lead", "targets", "expected", "why"), [
    (10.0, None, None, None, (), 0.0, "nothing ahead: coast"),
    (0.0, 5.0, None, None, (), LIMIT, "standing before an obstacle: hold with the full brake"),
    (0.0, None, None, None, (), 0.0, "standing, nothing ahead"),
    (10.0, 100.0, None, None, (), 0.0, "d 99 > 14.5 and 1.1 x 100 / 198 = 0.56 < 4: coast"),
    (10.0, 16.0, None, None, (), 0.0, "d 15 > 14.5 and 110 / 30 = 3.67 < 4: still coast"),
    (10.0, 15.0, None, None, (), 4.0, "d 14 <= 14.5: brake, at least the profile's 4 (110 / 28 = 3.93)"),
    (10.0, 13.0, None, None, (), 110.0 / 24.0, "d 12: 1.1 x 100 / 24 = 4.58"),
    (10.0, 1.0, None, None, (), LIMIT, "d 0 (the line within the half step): full brake"),
    (20.0, 20.0, None, None, (), LIMIT, "d 18: 1.1 x 400 / 36 = 12.2, capped at the limit"),
    (15.0, None, 20.0, 10.0, (), 1.1 * 225.0 / (2.0 * (17.0 + 100.0 / 12.0 - 1.5)),
     "a lead at 10 m/s 20 m ahead: room 20 - 3 + 100 / 12 - 1.5 = 23.8 m, 5.19"),
    (15.0, None, 20.0, None, (), 1.1 * 225.0 / 31.0, "a lead of unknown speed counts as standing: 15.5 m, 7.98"),
    (15.0, 40.0, 20.0, 10.0, (), 1.1 * 225.0 / (2.0 * (17.0 + 100.0 / 12.0 - 1.5)), "the nearer of line and lead"),
    (12.0, None, None, None, ((0.0, 10.0),), 2.0, "2 m/s over the limit here: off within 1 s"),
    (20.0, None, None, None, ((0.01, 0.0),), LIMIT, "20 m/s over a 0 limit: 20 m/s^2, capped"),
    (15.0, None, None, None, ((30.0, 10.0),), 0.0, "a 10 m/s zone 30 m ahead: 30 > 125 / 8 + 3 = 18.6, not yet"),
    (15.0, None, None, None, ((15.0, 10.0),), 1.1 * 125.0 / 30.0, "15 m ahead: 1.1 x 125 / 30 = 4.58"),
    (8.0, None, None, None, ((15.0, 10.0),), 0.0, "below the zone's limit: nothing to do"),
    (15.0, None, None, None, ((0.0, 20.0), (15.0, 10.0)), 1.1 * 125.0 / 30.0, "a limit not exceeded, then one ahead"),
    (0.5, 5.0, None, None, (), 0.0, "creeping 5 m before a line: 0.03 m/s^2 needed, coast"),
    (15.0, 100.0, None, None, ((15.0, 10.0),), 1.1 * 125.0 / 30.0, "a far line coasts, the zone still brakes"),
    (15.0, 13.0, None, None, ((15.0, 10.0),), 1.1 * 225.0 / 21.0, "a near line needs more than the zone"),
])
def test_braking_profile(acc, v, stop, gap, lead, targets, expected, why):
    got = braking_decel_mps2(v, acc=acc, brake_limit_mps2=LIMIT, stop_distance_m=stop, gap_m=gap,
                             lead_speed_mps=lead, speed_targets=targets)
    assert got == pytest.approx(min(expected, LIMIT), abs=1e-9), why


def test_the_braking_torque_is_the_plant_inverted_within_the_brake_range():
    sc = load_scenario("arcadia")
    veh = VehicleModel(sc.vehicle)
    cfg = sc.vehicle
    assert braking_torque_nm(veh, 10.0, 0.0) == 0.0 and braking_torque_nm(veh, 10.0, -1.0) == 0.0
    f_res = veh.resistance_force_n(10.0)
    expect = cfg.wheel_radius_m * (cfg.mass_kg * -3.0 + f_res)
    assert braking_torque_nm(veh, 10.0, 3.0) == pytest.approx(expect, rel=1e-9) and expect < 0.0
    assert braking_torque_nm(veh, 10.0, 3.0, grade_rad=-0.05) < braking_torque_nm(veh, 10.0, 3.0)  # downhill
    assert braking_torque_nm(veh, 10.0, 50.0) == cfg.wheel_torque_min_nm  # beyond the brakes: the limit
    assert braking_torque_nm(veh, -1.0, 3.0) == braking_torque_nm(veh, 0.0, 3.0)
    slow = cfg.wheel_radius_m * (cfg.mass_kg * -0.5 + veh.resistance_force_n(0.5))
    assert braking_torque_nm(veh, 0.5, 0.5) == pytest.approx(slow, rel=1e-9)  # a gentle stop at walking pace
    assert braking_torque_nm(veh, 10.0, 0.1, grade_rad=0.05) == 0.0  # uphill slows it more: no drive torque


def test_the_fallback_log_says_each_status_once_per_period(caplog):
    log = RateLimitedLog(logging.getLogger("ecoacc.test"), period_s=5.0)
    with caplog.at_level(logging.WARNING, logger="ecoacc.test"):
        said = [log.warning("a", 0.0, "a at 0"), log.warning("a", 4.9, "a at 4.9"), log.warning("b", 4.9, "b"),
                log.warning("a", 5.0, "a at 5"), log.warning("a", float("nan"), "a at nan")]
    assert said == [True, False, True, True, True]  # a NaN time counts as a period later
    assert log.suppressed == 1 and [r.getMessage() for r in caplog.records] == ["a at 0", "b", "a at 5", "a at nan"]
    assert log.warning("a", 5.5, "suppressed again") is False and log.suppressed == 2
    log.reset()
    assert log.warning("a", 5.1, "again") is True
    with caplog.at_level(logging.WARNING, logger="ecoacc.test"):
        assert log.warning("c", float("nan"), "c %s", "first") and log.warning("c", 1.0, "c %s", "then")
    assert [r.getMessage() for r in caplog.records][-2:] == ["c first", "c then"]
