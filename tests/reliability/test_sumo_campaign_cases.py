"""SUMO cases found by the 200-run campaign (seed 2019), re-run without their faults from the
specs pinned in ``cases/`` (a change of the campaign's draws does not change these cases).

* run 23: actuated programs drift off their offset grid (SUMO's actuated controller is not
  coordinated: a red extension stretches the cycle). Under the fixed-cycle forecast the
  planner saw an empty window for the green the signal was showing, crawled towards the next
  one at 0.7 m/s for 70 s on a green with a free road, and ran out of time 141 m short.
* run 28: a car changing into the ego's cleared start slot from the next lane blocked the
  insertion ("SUMO could not insert the ego at the route start").
* run 32 of the 50-run campaign (its draws with random roads): on a drawn 549 m road at
  27.6 m/s SUMO refused to insert the standing ego, since a follower within its braking
  distance at that speed (85 m) was behind the 80 m cleared; the cleared stretch now grows
  with the limit.
* run 147 (acc-only, actuated signals): on yellow, with a go decision for signal 4 (1190 m),
  the lead 32 m ahead turned off at 6.7 m/s just past the stop line. The guard kept the lost
  track as a phantom braking at 6 m/s^2 to a stop inside the junction, the ACC braked behind
  it at up to 7 m/s^2 and crossed the line at 7.6 m/s just after the red onset.
* run 184 of the paired campaign (eco-acc, actuated signals, no fault drawn): the lead 54 m ahead
  changed lanes 35 m past the last stop line, outside the guard's junction zone. The guard kept
  it as a phantom braking at 6 m/s^2; the ACC braked at up to 5.1 m/s^2 from 20.7 m/s with a
  1 s negative jerk of 2.9 m/s^3 (limit 2.5) on a free road: a comfort failure. The radar now
  reports the cut-out and the guard releases the track.
* run 25 of the paired campaign (eco-acc, fixed-time, demand x1.10; it strands with its faults
  and without): its second signal is 15.6 m before a third, and in 29 of its 31 history cycles
  the queue on the ego's lane outlasted the green (spillback). The learned delay was the whole
  green, the plan crawled at 2.3 m/s for 130 s to cross in its last second, and the car stood
  in the growing queue until the time limit (306.5 s; ACC-only: 73.4 s). An oversaturated
  signal's queue is now not planned (:mod:`ecoacc.history.queue_history`).
* run 141 of the paired campaign (acc-only, fixed-time), pinned *with* its faults (radar noise
  of 0.3 m and 0.2 m/s, SPaT latency and loss, an MPC failure burst): behind a lead 28 m ahead
  braking at about 3 m/s^2 from 22 m/s, the noisy deceleration estimate flags an emergency the
  situation does not need; with the MPC's comfort rows dropped in an emergency it braked at
  2.7 kN m at once for the reference drop (a 1 s jerk of 4.2 against 2.5 m/s^3 at 21.5 m/s).
  The rows now stay at ``acc.w_comfort_emergency``.
"""

from __future__ import annotations

import copy
import functools
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("libsumo")
pytestmark = pytest.mark.sumo

from ecoacc.control.guard import JUNCTION_AFTER_M, JUNCTION_BEFORE_M  # noqa: E402
from ecoacc.envs.sumo import SumoCorridorEnv  # noqa: E402
from ecoacc.models.signals import Phase  # noqa: E402
from ecoacc.reliability.campaign import run_spec, spec_parts  # noqa: E402

CRAWL_SPEED_MPS = 2.0  # [m/s] slower than this ...
FREE_ROAD_M = 50.0  # [m] ... with no vehicle this close ahead and the next signal green ...
MAX_CRAWL_S = 5.0  # [s] ... for longer than this is a crawl (run 23 crawled 70 s before the fix)


CASES = Path(__file__).with_name("cases")


@functools.cache
def _pinned(index: int, paired: bool = False) -> dict:
    """The case's spec as pinned in cases/ (campaign run ``index``, of the paired campaign if
    ``paired``, faults removed)."""
    doc = json.loads((CASES / f"sumo_{'paired_' if paired else ''}run{index:06d}.json").read_text())
    doc.pop("_about")
    return doc


def _spec(index: int, paired: bool = False) -> dict:
    return copy.deepcopy(_pinned(index, paired))


def _longest_run_s(mask: np.ndarray, dt_s: float) -> float:
    best = cur = 0
    for m in mask:
        cur = cur + 1 if m else 0
        best = max(best, cur)
    return best * dt_s


def test_eco_acc_follows_a_drifting_actuated_corridor_without_crawling(monkeypatch):
    import ecoacc.sim.controllers as controllers

    spec = _spec(23)
    assert spec["env_options"]["signals"] == "actuated" and spec["controller"] == "eco-acc"
    sc, _ = spec_parts(spec)
    assert all(s.red_extension_model == "stretch" for s in sc.signals)
    infeasible_t = []  # when the plan was infeasible and the cruise reference drove
    cruise = controllers.cruise_reference
    monkeypatch.setattr(controllers, "cruise_reference",
                        lambda scenario, obs, n: infeasible_t.append(obs.t_s) or cruise(scenario, obs, n))
    res = run_spec(spec).result
    s, tr = res.summary.to_dict(), res.trace
    assert s["completed"], (s["travel_time_s"], spec["max_time_s"])
    assert s["red_light_violations"] == 0
    gap = np.nan_to_num(tr.array("gap_m"), nan=np.inf)
    crawl = (tr.array("v_mps") < CRAWL_SPEED_MPS) & (gap > FREE_ROAD_M) & (
        tr.array("next_signal_state") == int(Phase.GREEN))
    assert _longest_run_s(crawl, sc.acc.dt_s) <= MAX_CRAWL_S
    # the planner's forecast was feasible throughout (it was infeasible for 550 steps under the
    # fixed-cycle forecast), except around a stop line the ACC crossed on yellow (legal), after
    # the plan's window (green + the usable yellow) had closed: 2 s on SUMO's live timing
    assert s["planner_infeasible_steps"] == len(infeasible_t) <= 15
    t, d, state = tr.array("t_s"), tr.array("next_signal_m"), tr.array("next_signal_state")
    crossed = np.flatnonzero(np.diff(d) > 0.0)  # the next stop line moved on: one was crossed
    on_yellow = t[crossed[state[crossed] == int(Phase.YELLOW)]]
    assert all(np.any((on_yellow - 3.0 <= x) & (x <= on_yellow + 2.0)) for x in infeasible_t), (infeasible_t, on_yellow)


def test_ego_insertion_blocked_by_a_lane_changer_is_redone_with_every_lane_cleared():
    spec = _spec(28)
    sc, parts = spec_parts(spec)
    env = SumoCorridorEnv(sc, options=parts["env_options"])
    try:
        obs = env.reset(spec["seed"])
        assert env.start_cleared_every_lane
        assert obs.t_s == 0.0 and obs.s_m == 0.0 and obs.v_mps == 0.0
        again = env.reset(spec["seed"])  # deterministic: the same start again
        assert again == obs
    finally:
        env.close()


def test_the_ego_is_inserted_on_a_fast_drawn_road_and_the_cleared_stretch_covers_braking(tmp_path, monkeypatch):
    from ecoacc.envs.sumo.insertion import FOLLOWER_DECEL_MPS2

    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path / "cache"))
    spec = _spec(32)
    sc, parts = spec_parts(spec)
    v = sc.road.speed_limit_at(0.0)
    assert v**2 / (2.0 * FOLLOWER_DECEL_MPS2) > 80.0  # a follower's braking distance beyond the old 80 m
    res = run_spec(spec).result  # was: "SUMO could not insert the ego at the route start"
    s = res.summary.to_dict()
    assert s["completed"] and s["collisions"] == 0 and s["red_light_violations"] == 0


@pytest.mark.parametrize("index", [148, 169])
def test_a_follower_above_the_limit_that_cannot_stop_behind_the_start_is_cleared(index, tmp_path, monkeypatch):
    """Runs 148 and 169 of the 200-run SUMO campaign (drawn roads at 27.9 and 28.6 m/s): a demand
    vehicle on the first edge, faster than the limit by its speed factor and beyond the stretch
    the limit's braking distance clears, could not stop behind the standing ego, and SUMO refused
    to insert it even with every lane cleared. The third attempt removes such followers: the ego
    starts at rest where it should, every vehicle left behind it on the first edge can brake to a
    stop behind its tail at its own deceleration (v^2 / 2 b, oracle), the start is deterministic,
    and the trip completes without a collision or a red-light violation."""
    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path / "cache"))
    spec = _spec(index)
    sc, parts = spec_parts(spec)
    env = SumoCorridorEnv(sc, options=parts["env_options"])
    try:
        obs = env.reset(spec["seed"])
        assert env.start_cleared_every_lane and env.start_cleared_followers
        assert obs.t_s == 0.0 and obs.s_m == 0.0 and obs.v_mps == 0.0
        sim, api = env._ep.sim, env._ep.sim.api
        lane = env.net.route_lanes[0].lane_id
        edge = sim.call(api.lane.getEdgeID, lane)
        tail = env.net.ego_start_pos_m - sc.vehicle.length_m
        behind = 0
        for k in range(int(sim.call(api.edge.getLaneNumber, edge))):
            for vid in sim.call(api.lane.getLastStepVehicleIDs, f"{edge}_{k}"):
                pos = sim.call(api.vehicle.getLanePosition, vid)
                if vid != "ego" and pos < tail:
                    v = sim.call(api.vehicle.getSpeed, vid)
                    assert tail - pos >= v**2 / (2.0 * sim.call(api.vehicle.getDecel, vid)), vid
                    behind += 1
        assert env.reset(spec["seed"]) == obs  # deterministic: the same start again
    finally:
        env.close()
    s = run_spec(spec).result.summary.to_dict()
    assert s["completed"] and s["collisions"] == 0 and s["red_light_violations"] == 0


def test_a_lead_turning_off_in_the_junction_does_not_stop_the_ego_behind_the_line():
    spec = _spec(147)
    assert spec["controller"] == "acc-only" and spec["env_options"]["signals"] == "actuated"
    # found with the ACC's earlier yellow rule (go whenever it clears the line before red, i.e.
    # eco.yellow_margin_s = 0): with the default margin the ego's trip differs and the lead's
    # turn within 4 s of its crossing does not happen, so the case pins the margin it was found with
    assert "[eco]\n" in spec["scenario_toml"]
    spec["scenario_toml"] = spec["scenario_toml"].replace("[eco]\n", "[eco]\nyellow_margin_s = 0.0\n", 1)
    sc, _ = spec_parts(spec)
    ep = run_spec(spec)
    s, tr = ep.result.summary.to_dict(), ep.result.trace
    assert s["red_light_violations"] == 0 and s["collisions"] == 0
    line_m = sc.signals[3].position_m
    t, pos, a = tr.array("t_s"), tr.array("s_m"), tr.array("a_mps2")
    k_cross = int(np.argmax(pos >= line_m))
    assert pos[k_cross] >= line_m
    # the lead leaves the lane within the junction (the case is what it claims to be): its
    # last fix before the crossing lies in the guard's junction zone (5 m before to 30 m past)
    gap = np.nan_to_num(tr.array("gap_m"), nan=np.inf)
    window = (t > t[k_cross] - 4.0) & (t <= t[k_cross])
    lost = np.flatnonzero(window[1:] & (gap[1:] > gap[:-1] + 100.0))
    assert lost.size == 1
    last_lead_m = pos[lost[0]] + gap[lost[0]]
    assert line_m - JUNCTION_BEFORE_M <= last_lead_m <= line_m + JUNCTION_AFTER_M
    # no braking behind a phantom in the junction: within the yellow decision's 3.5 m/s^2
    assert a[window].min() >= -sc.acc.yellow_decel_mps2, a[window].min()


def test_a_lead_changing_lanes_past_the_junction_is_released_not_braked_for():
    spec = _spec(184, paired=True)
    assert spec["controller"] == "eco-acc" and not spec["fault_families"]
    sc, _ = spec_parts(spec)
    ep = run_spec(spec)
    s, tr, ev = ep.result.summary.to_dict(), ep.result.trace, ep.evaluation
    assert s["completed"] and s["collisions"] == 0 and s["red_light_violations"] == 0
    t, pos, a = tr.array("t_s"), tr.array("s_m"), tr.array("a_mps2")
    gap = np.nan_to_num(tr.array("gap_m"), nan=np.inf)
    # the case is what it claims: the lead (within 3 s of time gap) is lost beyond the guard's
    # junction zone of the last stop line, at 20 m/s, with no vehicle in the next 150 m
    line_m = sc.signals[-1].position_m
    lost = np.flatnonzero((gap[1:] > gap[:-1] + 100.0) & (gap[:-1] < 3.0 * tr.array("v_mps")[:-1]))
    assert lost.size == 1, t[lost + 1]
    k = int(lost[0])
    assert pos[k] + gap[k] > line_m + JUNCTION_AFTER_M and gap[k + 1] > 150.0
    # released: no braking for it (the phantom braked at 5.1 m/s^2), and the trip is comfortable
    after = (t > t[k]) & (t <= t[k] + 5.0)
    assert a[after].min() >= -sc.acc.comfort_decel_mps2, a[after].min()
    assert not ev["comfort_exceedance"], ev["comfort_detail"]


def test_an_oversaturated_signal_is_joined_not_crawled_towards():
    from ecoacc.history.queue_history import learned_queue_delays, oversaturated
    from ecoacc.reliability.replay import planner_scenario

    spec = _spec(25, paired=True)
    assert spec["controller"] == "eco-acc" and spec["queue_delays"] == "learned"
    sc, parts = spec_parts(spec)
    eo = parts["env_options"]
    learned = learned_queue_delays(sc, signals=eo.signals, demand_scale=eo.demand_scale, warmup_s=eo.warmup_s)
    # the case is what it claims: signal 1 overflows in most cycles (29 of 31 when found), and
    # it is the only oversaturated signal
    assert [oversaturated(x, sc.eco.reliability) for x in learned] == [i == 1 for i in range(len(learned))]
    assert learned[1].clipped >= 0.8 * learned[1].n_cycles
    planned = planner_scenario(spec, sc, parts)
    assert planned.signals[1].queue_delay_s.values == (0.0,) and "oversaturated" in planned.signals[1].source
    # joined: it completes within 5 % of ACC-only's trip on the same SUMO seed and demand
    eco = run_spec(spec).result.summary.to_dict()
    acc_spec = dict(spec, controller="acc-only")
    acc = run_spec(acc_spec).result.summary.to_dict()
    assert eco["completed"] and eco["collisions"] == 0 and eco["red_light_violations"] == 0
    assert eco["travel_time_s"] <= 1.05 * acc["travel_time_s"], (eco["travel_time_s"], acc["travel_time_s"])


def _with_acc_setting(spec: dict, line: str) -> dict:
    """``spec`` with ``line`` (``key = value``) added to its scenario's ``[acc]`` table."""
    toml = spec["scenario_toml"]
    assert toml.count("\n[acc]\n") == 1
    return dict(spec, scenario_toml=toml.replace("\n[acc]\n", f"\n[acc]\n{line}\n"))


def test_a_false_emergency_behind_a_braking_lead_keeps_the_comfort_limits():
    spec = _spec(141, paired=True)
    assert spec["controller"] == "acc-only" and spec["faults"]["radar_speed_noise_std_mps"] > 0.0
    # the case is what it claims: with the comfort rows dropped in an emergency the trip exceeds
    # the 1 s jerk limit (4.2 against 2.5 m/s^3 when found) ...
    dropped = run_spec(_with_acc_setting(spec, "w_comfort_emergency = 0.0")).evaluation
    assert dropped["comfort_exceedance"] and "jerk" in dropped["comfort_detail"], dropped["comfort_detail"]
    # ... with them kept it keeps every comfort limit, and it is as safe
    ep = run_spec(spec)
    s, ev = ep.result.summary.to_dict(), ep.evaluation
    assert s["completed"] and s["collisions"] == 0 and s["red_light_violations"] == 0
    assert not ev["comfort_exceedance"], ev["comfort_detail"]
    assert ev["d_min_violations_avoidable"] == 0 and ev["d_min_violations_unavoidable"] == 0, ev["d_min_breaches"]
