"""Property: on any legal road (grades, speed zones, limits, close signals, short yellows) the car
never crosses a stop line on red and never speeds beyond 0.5 m/s.

Oracle: the fixed-time signal programs evaluated by hand (``red_at`` of test_road_limits) and
the zone limits of the scenario; the controller and the metrics are not asked.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_road_limits import crossings_on_red, episode

from ecoacc.config.scenario import GradeProfile, RoadConfig, SignalConfig, SpeedZone
from ecoacc.envs.builtin import EnvOptions

SPEEDING_TOL_MPS = 0.5


@st.composite
def roads(draw):
    limit = draw(st.floats(8.0, 30.0))
    n_sig = draw(st.integers(1, 3))
    pos = [draw(st.floats(60.0, 150.0))]
    for _ in range(n_sig - 1):
        pos.append(pos[-1] + draw(st.one_of(st.floats(15.0, 60.0), st.floats(120.0, 250.0))))
    length = pos[-1] + draw(st.floats(50.0, 150.0))
    signals = []
    for p in pos:
        cycle = draw(st.floats(40.0, 100.0))
        yellow = draw(st.floats(2.5, 6.0))
        red = draw(st.floats(0.25, 0.5)) * cycle
        signals.append(SignalConfig(position_m=round(p, 1), cycle_s=cycle, red_s=red, yellow_s=yellow,
                                    offset_s=draw(st.floats(0.0, cycle))))
    grade = None
    if draw(st.booleans()):
        xs = sorted({round(draw(st.floats(0.0, length)), 1) for _ in range(draw(st.integers(1, 4)))})
        grade = GradeProfile(positions_m=tuple(xs), grade_percent=tuple(draw(st.floats(-10.0, 10.0)) for _ in xs))
    zones = ()
    if draw(st.booleans()):
        start = draw(st.floats(0.0, length - 80.0))
        end = min(start + draw(st.floats(60.0, 300.0)), length)
        zones = (SpeedZone(start_m=round(start, 1), end_m=round(end, 1),
                           limit_mps=float(np.clip(limit * draw(st.floats(0.4, 1.4)), 5.0, 30.0))),)
    road = RoadConfig(length_m=round(length, 1), speed_limit_mps=limit, grade=grade, speed_zones=zones)
    # an initial speed from which the first line, and a lower zone ahead, can be braked for at 4 m/s^2
    v0 = min(road.speed_limit_at(0.0), math.sqrt(2 * 4.0 * (pos[0] - 1.0)))
    for z in zones:
        if z.start_m > 0:
            v0 = min(v0, math.sqrt(z.limit_mps**2 + 2 * 4.0 * z.start_m))
    v0 *= draw(st.floats(0.0, 1.0))
    return road, tuple(signals), v0, draw(st.sampled_from(["acc-only", "eco-acc"]))


@settings(max_examples=20, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(roads())
def test_no_red_crossed_and_no_speeding_on_random_legal_roads(case):
    road, signals, v0, controller = case
    sc, ep = episode(road, controller, signals=signals, traffic="none",
                     env=EnvOptions(initial_v_mps=v0, density_veh_per_km=0.0))
    tr = ep.result.trace
    t, s, v = tr.array("t_s"), tr.array("s_m"), tr.array("v_mps")
    for sig in signals:
        assert crossings_on_red(sig, t, s, v) == [], (sig, controller)
    limit = np.array([road.speed_limit_at(min(max(x, 0.0), road.length_m)) for x in s])
    assert np.max(v - limit) <= SPEEDING_TOL_MPS, (float(np.max(v - limit)), controller)
