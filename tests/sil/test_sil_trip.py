"""SIL trips end to end: four node processes over Zenoh and CAN against the deterministic loop.

One 500 m, two-signal corridor (``short_corridor.toml``, about a minute of driving). The trips
whose subject is the nodes' logic run on the lockstep clock (each step waits for its actuation,
so a loaded machine changes their timing, not their outcome); the real-time clock is exercised by
the CLI trip, at a time scale that leaves each step ten times the chain's usual response; its
figures (jitter, misses, latency) are measured by ``benchmarks/bench_sil.py``, not asserted here.
Each test asserts a fact with an independent check: the SIL trip against ``ecoacc run`` of the
same seed (time within a step, energy 1 %, the same green windows), the losses the hub counts
against those the publisher drew, the watchdog's stop against kinematics and the signals, no
process left behind.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("zenoh")
pytest.importorskip("cantools")

from ecoacc.config.scenario import load_scenario  # noqa: E402
from ecoacc.experiments.runs import run_one  # noqa: E402
from ecoacc.models.comfort import ISO_DECEL_MPS2  # noqa: E402
from ecoacc.sil.equivalence import compare_episodes, deterministic_reference  # noqa: E402
from ecoacc.sil.launcher import SilOptions, run_sil  # noqa: E402
from ecoacc.sil.recording import iter_messages, summarize  # noqa: E402
from ecoacc.sil.safe_stop import COMFORT_DECEL_MPS2  # noqa: E402

SCENARIO = Path(__file__).with_name("short_corridor.toml")
LOCKSTEP_SCALE = 20.0  # at most 20 simulated seconds a second: 10 ms of wall time per step at least
REALTIME_SCALE = 2.0  # 100 ms of wall time per 200 ms step
TIME_TOL_S = 1e-9  # [s] the same trip (against ecoacc run without the CAN resolution: one step)
ENERGY_TOL = 1e-9  # [-] the same trip


CLEAN_STEP_TIMEOUT_S = 10.0  # [s] the clean trip's lockstep step timeout (clean_trip)


def lockstep(**kw) -> SilOptions:
    return SilOptions(time_scale=LOCKSTEP_SCALE, clock="lockstep", **kw)


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(SCENARIO)


def gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    try:  # a zombie not yet reaped by its (gone) parent counts as gone
        return Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z"
    except OSError:
        return True


def all_pids(sil: dict) -> list[int]:
    return [p for rec in sil["nodes"].values() for p in rec["pids"]]


@pytest.fixture(scope="module")
def clean_trip(scenario, tmp_path_factory):
    out = tmp_path_factory.mktemp("sil")
    # a step may wait 10 s of wall time for its actuation (not the default 2 s): beside the other
    # test worker on a 2-core host a node was once starved past 2 s, which this trip must not
    # count as a miss; a lost message still is one
    res = run_sil(scenario, lockstep(step_timeout_s=CLEAN_STEP_TIMEOUT_S), out_dir=out)
    return res, out


def _equals_deterministic_run(res, scenario, traffic: str) -> dict:
    """The SIL trip ``res`` against the deterministic closed loop (``ecoacc run``) of the same
    scenario, seed 0 and traffic with the torque commands at the CAN frame's 1 N*m resolution:
    the same planner, ACC, plant, seed and signals, so the same trip to the digit on the lockstep
    clock. (Against ``ecoacc run`` itself the travel time is within a step; the energy is not
    bounded: a re-plan from a state a few mm/s away may pick a neighbouring speed cell.) Returns
    the comparison for the caller's own checks."""
    assert res.ok, res.message
    ref = deterministic_reference(scenario, controller="eco-acc", traffic=traffic, seed=0, can_torque=True)
    c = compare_episodes(res.episode, ref, scenario)
    assert abs(c["travel_time_s"] - c["reference_travel_time_s"]) <= TIME_TOL_S, c
    assert abs(c["energy_rel"]) <= ENERGY_TOL, c
    plain = run_one(scenario, controller="eco-acc", traffic=traffic, seed=0, fuel=False)
    assert abs(plain.summary.travel_time_s - c["travel_time_s"]) <= scenario.acc.dt_s + 1e-9
    return c


def test_a_sil_trip_equals_the_deterministic_run(clean_trip, scenario) -> None:
    res, _ = clean_trip
    c = _equals_deterministic_run(res, scenario, "builtin")
    assert c["completed"] and c["reference_completed"]
    assert c["same_windows"] and None not in c["windows"], c
    assert res.episode.summary.red_light_violations == 0 and res.episode.summary.collisions == 0
    # every step answered in time: the ACC followed the planner's reference of its own instant
    assert res.sil["clock"] == "lockstep" and res.sil["deadline_misses"] == 0
    src = res.sil["degradation"]["reference_sources"]
    assert src["planner_shifted"] == 0 and src["plan"] == 0


def test_an_actuated_sil_trip_plans_on_the_live_spat_as_the_deterministic_run() -> None:
    """The SIL planner node plans the built-in actuated controllers on their learned history and
    live SPaT, as ``ecoacc run`` does: the same trip within the CAN tolerances."""
    import dataclasses

    sc = load_scenario("arcadia")
    sc = dataclasses.replace(sc, signals=tuple(dataclasses.replace(s, control="actuated") for s in sc.signals[:3]),
                             road=dataclasses.replace(sc.road, length_m=800.0))
    res = run_sil(sc, lockstep(traffic="none"))
    c = _equals_deterministic_run(res, sc, "none")
    assert c["completed"] and c["reference_completed"]
    assert res.episode.summary.red_light_violations == 0


def test_a_sumo_sil_trip_equals_the_deterministic_run(scenario) -> None:
    pytest.importorskip("libsumo")
    res = run_sil(scenario, lockstep(traffic="sumo"))
    c = _equals_deterministic_run(res, scenario, "sumo")
    assert c["same_windows"], c
    assert all(gone(p) for p in all_pids(res.sil))


def test_the_trip_records_every_topic_at_its_rate(clean_trip) -> None:
    res, out = clean_trip
    topics = summarize(out / "recording.mcap")
    steps = res.episode.summary.steps
    for t in ("state", "radar", "spat", "reference", "command", "actuation"):
        assert topics[f"ecoacc/{t}"].count >= steps, t
    # lockstep: never faster than the time scale (one state per 0.2 s / scale of wall time at most)
    assert topics["ecoacc/state"].rate_hz <= 1.05 * LOCKSTEP_SCALE / 0.2
    for n in ("traffic", "planner", "acc", "vehicle-interface"):
        assert topics[f"ecoacc/heartbeat/{n}"].count > 0
    assert topics["ecoacc/can/vcan0"].count >= 2 * steps  # a command and a status frame per step
    log = (out / "can.log").read_text().splitlines()
    assert sum(" 2A0#" in line for line in log) >= steps and sum(" 2B0#" in line for line in log) >= steps


def test_no_node_outlives_a_trip(clean_trip) -> None:
    res, _ = clean_trip
    pids = all_pids(res.sil)
    assert len(pids) == 4
    assert all(gone(p) for p in pids)


def test_lost_radar_and_late_spat_degrade_safely_and_are_counted(scenario) -> None:
    res = run_sil(scenario, lockstep(seed=3, faults=("drop:radar=30%", "delay:spat=150ms", "restart:planner@15")))
    assert res.ok, res.message
    s, sil = res.episode.summary, res.sil
    assert s.completed and s.red_light_violations == 0 and s.collisions == 0
    traffic = sil["nodes"]["traffic"]["stats"]
    lost, sent = traffic["dropped_by_fault"]["radar"], traffic["published"]["radar"]
    # the hub sees exactly the sequence gaps of the losses the publisher drew (those before the
    # last message it received: a loss at the very end leaves no gap)
    seen_until = sil["last_seq_received"]["radar"]
    assert sil["dropped_messages"]["radar"] == sum(s < seen_until for s in traffic["dropped_seqs"]["radar"])
    assert len(traffic["dropped_seqs"]["radar"]) == lost
    n = lost + sent
    assert abs(lost - 0.3 * n) <= 4.0 * np.sqrt(n * 0.3 * 0.7)
    assert sil["nodes"]["planner"]["starts"] == 2 and sil["nodes"]["planner"]["killed_at_s"]
    sources = sil["degradation"]["reference_sources"]
    assert sources["plan"] + sources["planner_shifted"] > 0  # while the planner was away
    # the planner's second life (its sequence again from 0) is heard, not discarded as stale
    ref_bus = sil["nodes"]["acc"]["stats"]["bus"]["reference"]
    assert ref_bus["restarts"] == 1 and ref_bus["stale"] == 0
    # and followed: more instants on the planner's own reference than the first life had (up to
    # the kill, and the warm-up's repeats of the first instant)
    kill_steps = round(sil["nodes"]["planner"]["killed_at_s"][0] / 0.2)
    assert sil["nodes"]["planner"]["stats"]["references"] > 0
    assert sources["planner"] > kill_steps + 20
    # the late SPaT (of the step before: 150 ms late at a 200 ms step) is within the guard's age;
    # only the first instant has none yet (its own goes out with the second)
    guard = sil["nodes"]["acc"]["stats"]["guard"]
    assert guard.get("stale_spat_red", 0) <= 1 and guard.get("stale_spat_committed", 0) == 0
    assert all(gone(p) for p in all_pids(sil))


def test_a_dead_acc_is_a_controlled_stop_by_the_vehicle_interface(scenario) -> None:
    res = run_sil(scenario, lockstep(faults=("kill:acc@20",)))
    assert res.ok, res.message
    s, sil = res.episode.summary, res.sil
    deg = sil["degradation"]
    assert sil["outcome"] == "safe_stop" and not s.completed
    kill_t = sil["nodes"]["acc"]["killed_at_s"][0]
    assert kill_t <= deg["safe_stop_at_s"] <= kill_t + 2.0
    assert deg["standstill_at_s"] is not None and s.final_speed_mps == 0.0
    assert s.red_light_violations == 0 and s.collisions == 0
    # the commands stopped: every step from the kill to the safe stop missed its deadline
    steps_without = round((deg["safe_stop_at_s"] - kill_t) / 0.2)
    assert steps_without - 1 <= sil["deadline_misses"] <= steps_without + 3
    # the stop was at the comfort deceleration, inside the ISO limit, in the ground truth too
    t, v = np.asarray(res.episode.truth.t_s), np.asarray(res.episode.truth.v_mps)
    after = t >= deg["safe_stop_at_s"]
    decel = -np.diff(v)[after[1:]] / 0.2
    assert decel.max() <= COMFORT_DECEL_MPS2 + 0.3 < ISO_DECEL_MPS2
    assert all(gone(p) for p in all_pids(sil))


def test_bus_off_stops_the_car_and_a_dead_planner_leaves_the_last_plan(scenario) -> None:
    off = run_sil(scenario, lockstep(faults=("bus-off@20",)))
    assert off.ok, off.message
    assert off.sil["outcome"] == "safe_stop" and off.sil["degradation"]["can"]["bus_off"] > 0
    assert 20.0 <= off.sil["degradation"]["safe_stop_at_s"] <= 22.0
    assert off.episode.summary.red_light_violations == 0 and off.episode.summary.collisions == 0
    dead = run_sil(scenario, lockstep(faults=("kill:planner@10",)))
    assert dead.ok, dead.message
    s = dead.episode.summary
    assert s.completed and s.red_light_violations == 0 and s.collisions == 0
    assert dead.sil["degradation"]["reference_sources"]["plan"] > 0  # the last plan, followed from 10 s


def test_a_killed_launcher_leaves_no_node_behind(tmp_path) -> None:
    cmd = [sys.executable, "-m", "ecoacc", "sil", str(SCENARIO), "--time-scale", "1", "-q"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    children: list[int] = []
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and len(children) < 4:
        time.sleep(0.2)
        try:
            children = [int(c) for f in Path(f"/proc/{proc.pid}/task").glob("*/children")
                        for c in f.read_text().split()]
        except OSError:
            pass
    assert len(children) == 4, "the four nodes did not start"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    end = time.monotonic() + 10.0
    while time.monotonic() < end and not all(gone(p) for p in children):
        time.sleep(0.1)
    assert all(gone(p) for p in children), [p for p in children if not gone(p)]


def test_summary_json_of_the_cli_has_the_sil_section(tmp_path) -> None:
    out = tmp_path / "sil"
    r = subprocess.run([sys.executable, "-m", "ecoacc", "sil", str(SCENARIO), "--time-scale", str(REALTIME_SCALE),
                        "--controller", "acc-only", "--max-time", "20", "--out", str(out), "--no-figures", "-q"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads((out / "summary.json").read_text())
    assert doc["controller"] == "acc-only" and doc["sil_options"]["time_scale"] == REALTIME_SCALE
    assert doc["sil"]["clock"] == "realtime" and doc["sil_options"]["clock"] == "realtime"
    assert doc["sil"]["outcome"] == "time_limit" and doc["travel_time_s"] == pytest.approx(20.0, abs=0.21)
    assert "SPaT->command" in r.stdout and "realtime clock" in r.stdout
    # the real-time clock: one instant per 0.2 s / time scale of wall time, whatever the nodes do
    # (the median period: a slip on a loaded machine is one long period; the first instant repeats
    # at its own pace until all nodes are up)
    states = [m for t, m in iter_messages(out / "recording.mcap") if t == "ecoacc/state"]
    t0 = states[0].stamp_s
    walls = np.asarray([m.wall_ns for m in states if m.stamp_s > t0 + 1e-9], dtype=float)
    assert len(walls) >= 90
    assert float(np.median(np.diff(walls))) * 1e-9 == pytest.approx(0.2 / REALTIME_SCALE, rel=0.05)


def test_a_bad_fault_is_one_error_line_and_no_process() -> None:
    r = subprocess.run([sys.executable, "-m", "ecoacc", "sil", str(SCENARIO), "--fault", "kill:traffic@3"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip().startswith("ecoacc: error: --fault") and "Traceback" not in r.stderr
