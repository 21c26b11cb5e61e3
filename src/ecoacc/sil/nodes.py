"""The SIL nodes: traffic, planner, ACC and vehicle interface, one process each.

Every node is started by the launcher (:mod:`ecoacc.sil.launcher`) as
``python -m ecoacc.sil.nodes NAME CONFIG.json`` and talks to the others only through the wire
(:mod:`ecoacc.sil.messages` over :class:`~ecoacc.sil.bus.SilBus`, the command as CAN frames of
:mod:`ecoacc.sil.can`). One clock: the **simulation clock** of the traffic node, carried in
every message's ``stamp_s``; the traffic node paces it to the wall clock at ``time_scale``
simulated seconds per wall second.

``traffic``
    Owns the environment (built-in or SUMO) and the plant. Every control step ``acc.dt_s`` it
    publishes the ego ``state``, the ``radar`` track and the ``spat`` of that instant, waits for
    the wall-clock tick of the next step, applies the last ``actuation`` the vehicle interface
    sent (a command that had not arrived by the tick is a **deadline miss**: the previous one
    is held; after :data:`PLANT_TIMEOUT_STEPS` steps without any, as when the vehicle interface
    is gone, the actuators brake on their own) and steps the environment. It records the
    episode on the environment's ground truth, exactly as :func:`ecoacc.sim.loop.run_episode`
    does.
``planner``
    The eco-driving task (:class:`~ecoacc.sim.controllers.OnlineEcoController` in its realtime
    mode: the DP re-solves in a worker thread, double-buffered) and the 200 ms reference task:
    for each state it publishes the ``reference`` over the ACC's horizon, and the plan itself
    whenever a new one is published.
``acc``
    The 200 ms task: for each state (with the radar, SPaT and reference of the same instant, or
    what it last had when they are late) the observation guard and the ACC MPC
    (:class:`~ecoacc.control.controller.AccController`) give the wheel torque, sent as an
    ``ECOACC_ACCEL_CMD`` CAN frame (and published on ``command`` for the record). Without a
    fresh reference it follows the last plan, and without a plan the cruise reference.
``vehicle-interface``
    Between the ACC and the plant: decodes and checks the CAN frames (checksum, counter, range),
    publishes the ``actuation`` the plant applies, answers with ``ECOACC_VEHICLE_STATUS`` frames
    and runs the watchdog: a few control steps without a valid command and it brings the car to
    a controlled stop (:mod:`ecoacc.sil.safe_stop`) and holds it (latched);
    :mod:`ecoacc.sil.vehicle_interface`.

Each node publishes a ``heartbeat/<node>`` every :data:`~ecoacc.sil.node.HEARTBEAT_S` of wall time, leaves when
the launcher is gone (its parent changes), and writes its counters to ``nodes/<name>.json`` in
the run's work folder when it stops.
"""


from __future__ import annotations

import dataclasses
import gc
import json
import math
import os
import pickle
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np

from ecoacc.blas_threads import limit_blas_threads
from ecoacc.errors import ConfigError
from ecoacc.models.observation import Observation
from ecoacc.models.vehicle import VehicleModel
from ecoacc.sil.messages import Command, EgoState, Heartbeat, RadarTrack, Reference, Spat
from ecoacc.sil.node import (
    ACCEL_FRAME_LIMITS,
    NODE_NAMES,
    TORQUE_FRAME_LIMIT_NM,
    Inbox,
    Node,
    Publisher,
    env_options_of,
    node_rng,
    timing_ms,
    torque_within_limits_nm,
)
from ecoacc.sil.vehicle_interface import VehicleInterfaceNode

PLANT_TIMEOUT_STEPS = 5  # steps without any actuation (no vehicle interface) before the plant brakes ...
PLANT_TIMEOUT_DECEL_MPS2 = 2.0  # [m/s^2] ... at this deceleration: the actuators' own safe state
STANDSTILL_END_S = 2.0  # [s] a trip held at standstill by the watchdog this long is over
START_TIMEOUT_S = 120.0  # [s] of wall time the traffic node waits for the others to be ready
MAX_REFERENCE_LAG_STEPS = 5  # a horizon this many steps old is still shifted into use (1 s)
REPEAT_S = 0.05  # [s] of wall time between the repeats of the first instant before the clock starts
SETTLE_REPEATS = 3  # repeats once every node is running, before the clock starts
WARMUP_STEPS = 5  # the ACC answers the first instant this often before it reports ready (compiles, caches)
PLAN_POINTS_M = 10.0  # [m] spacing of the plan published with the reference
# lockstep: the ACC waits this part of the step timeout for the reference of its instant (while
# the planner beats), so that it still answers before the traffic node goes on without it
LOCKSTEP_REFERENCE_WAIT = 0.8


# -- traffic ----------------------------------------------------------------------------------------
class TrafficNode(Node):
    name = "traffic"
    WAIT_FOR = ("planner", "acc", "vehicle-interface")

    def __init__(self, config: dict) -> None:
        super().__init__(config)
        self.pubs = {t: Publisher(self, t) for t in ("state", "radar", "spat")}
        self._act_lock = threading.Condition()
        # (command, arrival on this process's monotonic clock [ns]: an NTP step of the wall clock must
        # not make a fresh command look older than the state it answers)
        self._actuation: tuple[Command, int] | None = None
        self._ready: dict[str, str] = {}
        self.bus.subscribe("actuation", Command, self._on_actuation)
        for n in self.WAIT_FOR:
            self.bus.subscribe(f"heartbeat/{n}", Heartbeat, self._on_heartbeat)
        self.inbox = Inbox(self, {"reference": Reference})
        self.latency_ms: list[float] = []
        self.deadline_misses = 0
        self.overruns: list[tuple[float, float]] = []  # (instant, how late [ms]): the clock slipped
        self.env_ms: list[float] = []
        self.plant_timeout_steps = 0
        self.radar_gap_clamped = 0
        self.unpublishable: dict[str, int] = {}
        self.outcome = "running"

    def _on_actuation(self, cmd: Command) -> None:
        with self._act_lock:
            self._actuation = (cmd, time.monotonic_ns())
            self._act_lock.notify_all()

    def _wait_actuation(self, stamp_s: float, after_ns: int, timeout_s: float) -> tuple[Command, int] | None:
        """Lockstep: the last actuation once one answering the instant ``stamp_s`` came in after
        ``after_ns`` (monotonic clock; or ``timeout_s`` of wall time passed: the last there is)."""
        deadline = time.perf_counter() + timeout_s
        with self._act_lock:
            while self._actuation is None or self._actuation[0].stamp_s < stamp_s - 1e-9 \
                    or self._actuation[1] <= after_ns:
                left = deadline - time.perf_counter()
                if left <= 0 or self.stop.is_set():
                    break
                self._act_lock.wait(min(left, 0.1))
            return self._actuation

    def _on_heartbeat(self, hb: Heartbeat) -> None:
        self._ready[hb.node] = hb.state

    def _publish_obs(self, obs: Observation, wall_ns: int) -> None:
        """The state, radar track and SPaT of ``obs``. A value the wire cannot carry never stops the
        trip: a radar gap below 0 (the vehicles overlap) goes out as 0, the closest there is; a
        message that still does not encode (a NaN speed) is not sent (``unpublishable``), which
        its receivers see as a lost message."""
        sc = self.scenario
        radar_obs = obs.radar
        if radar_obs is not None and radar_obs.gap_m < 0.0:
            self.radar_gap_clamped += 1
            radar_obs = dataclasses.replace(radar_obs, gap_m=0.0)

        def make(topic: str, build):
            seq = self.pubs[topic].seq()
            try:
                return build(seq)
            except (ConfigError, ValueError, TypeError):
                self.unpublishable[topic] = self.unpublishable.get(topic, 0) + 1
                return None

        st = make("state", lambda seq: EgoState(
            seq=seq, stamp_s=obs.t_s, wall_ns=wall_ns, s_m=obs.s_m, v_mps=max(obs.v_mps, 0.0), a_mps2=obs.a_mps2,
            grade_rad=sc.road.grade_rad_at(min(max(obs.s_m, 0.0), sc.road.length_m))))
        radar = make("radar", lambda seq: RadarTrack.from_observation(radar_obs, obs.v_mps, seq=seq, stamp_s=obs.t_s,
                                                                      wall_ns=wall_ns, cut_out=obs.radar_cut_out))
        spat = make("spat", lambda seq: Spat.from_observation(obs.spat, seq=seq, stamp_s=obs.t_s, wall_ns=wall_ns))
        # SPaT and radar first: a consumer wakes on the state and finds them there
        for topic, msg in (("spat", spat), ("radar", radar), ("state", st)):
            if msg is not None:
                self.pubs[topic].send(msg)

    def run(self) -> None:
        from ecoacc.envs.base import surrounding_vehicles
        from ecoacc.envs.factory import make_env
        from ecoacc.sim.loop import EpisodeClock, EpisodeResult
        from ecoacc.sim.summary import EpisodeRecorder, SurroundingTrace

        sc, cfg = self.scenario, self.config
        env_opts = env_options_of(cfg["traffic"], cfg.get("env_options"))
        if cfg["traffic"] != "sumo":  # compile and load caches before the clock (SUMO: one instance a process)
            warm = make_env(sc, cfg["traffic"], env_opts)
            try:
                o = warm.reset(int(cfg["seed"]))
                for _ in range(WARMUP_STEPS):
                    if o.done:
                        break
                    o, _ = warm.step(0.0)
                surrounding_vehicles(warm)
            finally:
                warm.close()
        env = make_env(sc, cfg["traffic"], env_opts)
        model = VehicleModel(sc.vehicle)
        try:
            recorder = EpisodeRecorder(sc, controller=cfg["controller"], traffic=cfg["traffic"], seed=int(cfg["seed"]),
                                       lam=sc.eco.lam, reliability=sc.eco.reliability)
            obs = env.reset(int(cfg["seed"]))
            recorder.begin(obs)
            others = SurroundingTrace(period_s=1.0)
            others.add(obs.t_s, surrounding_vehicles(env))
            spat_log = [(obs.t_s, obs.spat)]
            # the others get the first instant until all are ready (the planner's initial plan),
            # then a few times more: an answer still on its way when the clock starts is then one
            # made with the planner's reference, as the first step's own is
            wait_end = time.perf_counter() + START_TIMEOUT_S
            settle = SETTLE_REPEATS
            while settle > 0:
                if all(self._ready.get(n) == "running" for n in self.WAIT_FOR):
                    settle -= 1
                if self.stop.is_set() or time.perf_counter() > wait_end:
                    self.outcome = "not_started"
                    raise SystemExit(3)
                self._publish_obs(obs, time.time_ns())
                time.sleep(REPEAT_S)
            self.state = "running"
            t0 = obs.t_s
            max_t = float(cfg.get("max_time_s") or sc.eco.max_travel_time_s)
            clock = EpisodeClock(t0, max_t, sc.road.length_m, None)
            every = max(1, round(1.0 / self.dt_s))
            wall0 = time.perf_counter()
            k = 0
            torque = float(model.torque_for_accel_nm(0.0, obs.v_mps, sc.road.grade_rad_at(obs.s_m)))
            held_since: float | None = None
            last_source = "none"
            silent = 0  # steps without a fresh actuation
            while not clock.over(obs) and not self.stop.is_set():
                self.t_sim = obs.t_s
                pub_ns = time.monotonic_ns()  # orders this step's actuation (the message carries the wall clock)
                released = time.perf_counter()
                self._publish_obs(obs, time.time_ns())
                k += 1
                if self.lockstep:  # the step's actuation (or the timeout), and no faster than the time scale
                    act = self._wait_actuation(obs.t_s, pub_ns, self.step_timeout_s)
                    fresh = act is not None and act[0].stamp_s >= obs.t_s - 1e-9 and act[1] > pub_ns
                    pause = released + self.step_wall_s - time.perf_counter()
                    if pause > 0:
                        time.sleep(pause)
                else:
                    pause = wall0 + k * self.step_wall_s - time.perf_counter()
                    if pause > 0:
                        time.sleep(pause)
                    elif pause < -self.step_wall_s:  # more than a step behind: the clock slips, no burst
                        self.overruns.append((obs.t_s, -1e3 * pause))
                        wall0 -= pause
                    with self._act_lock:
                        act = self._actuation
                    fresh = act is not None and act[1] > pub_ns
                if fresh:
                    self.latency_ms.append((act[1] - pub_ns) / 1e6)
                    silent = 0
                else:
                    self.deadline_misses += 1
                    silent += 1
                if silent > PLANT_TIMEOUT_STEPS:  # the actuators' own timeout: nobody commands, brake
                    torque = torque_within_limits_nm(model, -PLANT_TIMEOUT_DECEL_MPS2, max(obs.v_mps, 0.0),
                                                     sc.road.grade_rad_at(min(obs.s_m, sc.road.length_m)))
                    last_source = "watchdog"
                    self.plant_timeout_steps += 1
                elif act is not None:
                    cmd = act[0]
                    last_source = cmd.source
                    if cmd.wheel_torque_nm is not None:
                        torque = cmd.wheel_torque_nm
                    else:
                        torque = torque_within_limits_nm(model, cmd.accel_mps2, obs.v_mps,
                                                         sc.road.grade_rad_at(min(obs.s_m, sc.road.length_m)))
                ref = self.inbox.get("reference")
                v_ref = ref.horizon_v_mps[1] if ref is not None and len(ref.horizon_v_mps) > 1 else math.nan
                nxt = obs.next_signal()
                t = obs.t_s
                t_env = time.perf_counter()
                raw, info = env.step(torque)
                self.env_ms.append(1e3 * (time.perf_counter() - t_env))
                spat_log.append((raw.t_s, raw.spat))
                recorder.step(raw, info, t_s=t, v_ref_mps=float(v_ref), next_signal=nxt, source=last_source,
                              mpc_status=None, planner_version=int(ref.policy_version) if ref is not None
                              and ref.policy_version.isdigit() else 0)
                obs = raw
                if len(recorder.trace) % every == 0:
                    others.add(obs.t_s, surrounding_vehicles(env))
                if last_source == "watchdog" and raw.v_mps <= 0.0:
                    held_since = raw.t_s if held_since is None else held_since
                    if raw.t_s - held_since >= STANDSTILL_END_S - 1e-9:
                        self.outcome = "safe_stop"
                        break
                else:
                    held_since = None
            if self.outcome == "running":
                self.outcome = "completed" if clock.completed else ("stopped" if self.stop.is_set() else "time_limit")
            self.t_sim = obs.t_s
            self.state = "stopping"
            wall_s = time.perf_counter() - wall0
            reds = tuple(env.red_windows(i, t0, obs.t_s + 1.0) for i in range(len(sc.signals)))
            summary = recorder.summary(t0_s=t0, completed=clock.completed, wall_time_s=wall_s, red_windows=reds,
                                       env_collisions=env.collision_reports(), realtime=True,
                                       deadline_misses=self.deadline_misses)
            result = EpisodeResult(summary=summary, trace=recorder.trace, initial_plan=None, red_windows=reds,
                                   truth=recorder.truth, evaluation=recorder.evaluation, spat=tuple(spat_log),
                                   surrounding=others)
            path = Path(cfg["work_dir"]) / "episode.pkl"
            tmp = path.with_suffix(".tmp")
            tmp.write_bytes(pickle.dumps(result))
            os.replace(tmp, path)
        finally:
            env.close()

    def stats(self) -> dict:
        return {"outcome": self.outcome, "deadline_misses": self.deadline_misses,
                "spat_to_actuation_ms": timing_ms(self.latency_ms), "env_step_ms": timing_ms(self.env_ms),
                "clock_slips": len(self.overruns), "plant_timeout_steps": self.plant_timeout_steps,
                "radar_gap_clamped": self.radar_gap_clamped, "unpublishable": self.unpublishable,
                "worst_slips": sorted(self.overruns, key=lambda x: -x[1])[:5],
                "published": {t: p.sent for t, p in self.pubs.items()},
                "dropped_by_fault": {t: p.dropped for t, p in self.pubs.items()},
                "dropped_seqs": {t: p.dropped_seqs for t, p in self.pubs.items() if p.dropped_seqs},
                "bus": self.bus_stats(("actuation", "reference"))}


# -- planner ----------------------------------------------------------------------------------------
class PlannerNode(Node):
    name = "planner"

    def __init__(self, config: dict) -> None:
        super().__init__(config)
        self.inbox = Inbox(self, {"state": EgoState, "radar": RadarTrack, "spat": Spat})
        self.pub = Publisher(self, "reference")
        self.references = 0
        self.compute_ms: list[float] = []
        self._plan_version = -1

    def run(self) -> None:
        from ecoacc.control.guard import ObservationGuard
        from ecoacc.envs.factory import make_env
        from ecoacc.sim.controllers import make_controller
        from ecoacc.sim.eco_task import EcoTaskSettings

        sc, cfg = self.scenario, self.config
        # lockstep: the planner re-plans in line, as `ecoacc run` does (the clock waits for it)
        # actuated signals are planned on their learned history and live SPaT, as in `ecoacc
        # run`: the history the environment gives (built-in: its controller model; SUMO: the
        # corridor's programs run without the ego, cached on disk; this process holds no other
        # SUMO instance)
        env = make_env(sc, cfg["traffic"], env_options_of(cfg["traffic"], cfg.get("env_options")))
        try:
            controller = make_controller(cfg["controller"], sc, EcoTaskSettings(
                realtime=not self.lockstep, signal_histories=getattr(env, "signal_histories", None),
                queue_view=getattr(env, "queue_view", None)))
        finally:
            env.close()
        self.controller = controller
        guard = ObservationGuard(sc)
        n_h = sc.acc.horizon_steps
        last = -1
        try:
            while not self.stop.is_set():
                st = self.inbox.wait_new_state(last, 0.1)
                if st is None:
                    continue
                last = st.seq
                self.t_sim = st.stamp_s
                obs = self.observe(self.inbox, st, guard)
                if not controller.started:
                    controller.start(obs)
                t_in = time.perf_counter()
                v_ref = controller.reference(obs, self.dt_s, n_h)
                self._send(st, v_ref)
                self.compute_ms.append(1e3 * (time.perf_counter() - t_in))
                self.state = "running"  # the initial plan made and a first reference out
        finally:
            controller.close()

    def _send(self, st: EgoState, v_ref: np.ndarray) -> None:
        version = self.controller.planner_version
        s_plan: tuple[float, ...] = ()
        v_plan: tuple[float, ...] = ()
        eco = getattr(self.controller, "eco", None)
        feasible = True
        if eco is not None and eco.result is not None:
            feasible = bool(eco.result.followable)  # a near miss is followed, as `ecoacc run` does
            if version != self._plan_version:  # a new plan: send it once, from here on
                tr = eco.result.trajectory
                keep = tr.s_m >= st.s_m - PLAN_POINTS_M
                s, v = np.asarray(tr.s_m)[keep], np.asarray(tr.v_mps)[keep]
                if len(s) > 1:
                    grid = np.arange(s[0], s[-1], PLAN_POINTS_M)
                    grid = np.append(grid, s[-1]) if grid[-1] < s[-1] else grid
                    s_plan = tuple(float(x) for x in grid)
                    v_plan = tuple(float(max(x, 0.0)) for x in np.interp(grid, s, v))
                self._plan_version = version
        self.pub.send(Reference(seq=self.pub.seq(), stamp_s=st.stamp_s, policy_version=str(version), s_m=s_plan,
                                v_ref_mps=v_plan, horizon_dt_s=self.dt_s,
                                horizon_v_mps=tuple(float(max(x, 0.0)) for x in v_ref), feasible=feasible))
        self.references += 1

    def stats(self) -> dict:
        c = getattr(self, "controller", None)
        ps = c.planner_stats() if c is not None else None
        return {"references": self.references, "dropped_by_fault": self.pub.dropped,
                "reference_compute_ms": timing_ms(self.compute_ms),
                "planner_solves": 0 if ps is None else len(ps.solve_times_s),
                "planner_solve_ms": timing_ms([1e3 * x for x in ps.solve_times_s]) if ps is not None else None,
                "infeasible_steps": 0 if ps is None else ps.infeasible_steps,
                "near_miss_steps": 0 if ps is None else ps.near_miss_steps,
                "relaxed_terminal_plans": 0 if ps is None else ps.relaxed_terminal_plans,
                "bus": self.bus_stats(("state", "radar", "spat"))}


# -- ACC --------------------------------------------------------------------------------------------
class AccNode(Node):
    name = "acc"

    def __init__(self, config: dict) -> None:
        super().__init__(config)
        self.inbox = Inbox(self, {"state": EgoState, "radar": RadarTrack, "spat": Spat, "reference": Reference})
        self.pub = Publisher(self, "command")
        self.watch(("planner",))
        self.open_can()
        self.bus_off_at = next((f.at_s for f in self.faults if f.kind == "bus-off"), None)
        self.can_drop = next((f.probability for f in self.faults if f.kind == "drop" and f.target == "can"), 0.0)
        self._rng = node_rng(config, "drop:can")
        self.release_wall: dict[float, float] = {}  # instant -> wall time its step began (the last try)
        self.response_ms: list[float] = []
        self.solve_ms: list[float] = []
        self.step_ms: list[tuple[float, float, float]] = []  # (instant, input wait, compute) [s, ms, ms]
        self.ref_sources = {"planner": 0, "planner_shifted": 0, "plan": 0, "cruise": 0}
        self.sources: dict[str, int] = {}
        self.can = {"sent": 0, "dropped_by_fault": 0, "bus_off": 0}
        self.bus_off_since_s: float | None = None
        self._plan: Reference | None = None
        self.reference_planned = False  # the last reference is a plan's (AccController.step)

    def _reference(self, st: EgoState, n: int, count: bool = True) -> np.ndarray:
        """The planner's latest horizon (of this instant, or of an earlier one shifted to this
        one); else the last plan from here; else the cruise reference. ``count``: in
        ``ref_sources`` (each instant once: not the repeats of the first before the clock starts)."""
        src = self._reference_source(st, n)
        if count:
            self.ref_sources[src[0]] += 1
        # a plan's reference (the planner's, or its last plan), as `ecoacc run` tells its ACC
        self.reference_planned = src[0] != "cruise" and self.config["controller"] != "acc-only"
        return src[1]

    def _reference_source(self, st: EgoState, n: int) -> tuple[str, np.ndarray]:
        from ecoacc.sim.controllers import cruise_reference

        ref = self.inbox.at("reference", st.stamp_s)
        if ref is not None and len(ref.s_m) > 1:
            self._plan = ref
        if ref is not None and len(ref.horizon_v_mps) == n + 1 and ref.feasible:
            lag = round((st.stamp_s - ref.stamp_s) / self.dt_s)
            if lag == 0:
                return "planner", np.asarray(ref.horizon_v_mps, dtype=float)
            if 0 < lag <= MAX_REFERENCE_LAG_STEPS:
                h = np.asarray(ref.horizon_v_mps, dtype=float)
                return "planner_shifted", np.concatenate([h[lag:], np.full(lag, h[-1])])
        plan = self._plan
        if plan is not None and (ref is None or ref.feasible) and st.s_m < plan.s_m[-1]:
            s_p, v_p = np.asarray(plan.s_m), np.asarray(plan.v_ref_mps)
            out = np.empty(n + 1)
            x = st.s_m
            out[0] = st.v_mps
            # a plan's speed over position is below the planner's speed floor only where it starts
            # from rest or waits there, which it cannot say without time: from the floor the car
            # moves off along the profile (the MPC's stop line holds a red)
            floor = self.scenario.eco.min_speed_mps
            for k in range(1, n + 1):
                v = max(float(np.interp(x, s_p, v_p)), floor)
                out[k] = v
                x += v * self.dt_s
            return "plan", out
        obs = Observation(t_s=st.stamp_s, s_m=st.s_m, v_mps=st.v_mps, a_mps2=st.a_mps2, radar=None, spat=(),
                          done=False)
        return "cruise", cruise_reference(self.scenario, obs, n)

    def run(self) -> None:
        from ecoacc.control.controller import AccController
        from ecoacc.control.guard import ObservationGuard

        sc = self.scenario
        acc = AccController(sc, realtime=not self.lockstep)  # lockstep: no solve deadline, as `ecoacc run`
        guard = ObservationGuard(sc)
        model = VehicleModel(sc.vehicle)
        n_h = sc.acc.horizon_steps
        last, last_stamp, warm = -1, -math.inf, 0
        self.guard = guard
        while not self.stop.is_set():
            st = self.inbox.wait_new_state(last, 0.1)
            if st is None:
                continue
            last = st.seq
            self.t_sim = st.stamp_s
            repeat = st.stamp_s <= last_stamp + 1e-9
            if repeat:  # the first instant again (before the clock starts): afresh
                acc.reset()
                guard.reset()
                warm += 1
                if warm >= WARMUP_STEPS:
                    self.state = "running"
            last_stamp = st.stamp_s
            self.release_wall[st.stamp_s] = time.perf_counter()
            obs = self.observe(self.inbox, st, guard)
            if self.lockstep and self.running("planner", self.step_timeout_s):  # this instant's reference
                self.inbox.wait_stamped(("reference",), st.stamp_s, LOCKSTEP_REFERENCE_WAIT * self.step_timeout_s)
            t_in = time.perf_counter()
            v_ref = self._reference(st, n_h, count=not repeat)
            res = acc.step(obs, v_ref, planned=self.reference_planned)
            self.step_ms.append((st.stamp_s, 1e3 * (t_in - self.release_wall[st.stamp_s]),
                                 1e3 * (time.perf_counter() - t_in)))
            if res.solve_time_s > 0 and self.state == "running":
                self.solve_ms.append(1e3 * res.solve_time_s)
            accel = float(model.accel_mps2(res.torque_nm, st.v_mps, st.grade_rad))
            cmd = Command(seq=self.pub.seq(), stamp_s=st.stamp_s, accel_mps2=float(np.clip(accel, *ACCEL_FRAME_LIMITS)),
                          source=res.source, wheel_torque_nm=float(np.clip(res.torque_nm, -TORQUE_FRAME_LIMIT_NM,
                                                                            TORQUE_FRAME_LIMIT_NM)),
                          stop_request=st.v_mps <= 0.0 and accel <= 0.0)
            self.pub.send(cmd)
            self._send_can(cmd, st)
            if self.state == "running":
                self.sources[res.source] = self.sources.get(res.source, 0) + 1
                self.response_ms.append((time.time_ns() - st.wall_ns) / 1e6)

    def _send_can(self, cmd: Command, st: EgoState) -> None:
        if self.bus_off_at is not None and st.stamp_s >= self.bus_off_at - 1e-9 and self.link.state != "bus_off":
            self.link.state = "bus_off"  # the controller's error counters passed 255: off the bus
            self.bus_off_since_s = st.stamp_s
        if self.can_drop > 0.0 and self._rng.random() < self.can_drop:
            self.can["dropped_by_fault"] += 1
            self.link.lose_command_frame()
            return
        res = self.link.send_command(cmd, state_seq=st.seq)
        if res.status == "ok":
            self.can["sent"] += 1
        elif res.status == "bus_off":
            self.can["bus_off"] += 1

    def stats(self) -> dict:
        # the period between the releases of consecutive instants, against the nominal step
        times = [self.release_wall[k] for k in sorted(self.release_wall)]
        rel = np.diff(np.asarray(times)) if len(times) > 1 else np.zeros(0)
        jitter = list(np.abs(rel - self.step_wall_s) * 1e3)
        g = getattr(self, "guard", None)
        return {"steps": len(self.release_wall), "period_jitter_ms": timing_ms(jitter),
                "response_ms": timing_ms(self.response_ms), "mpc_solve_ms": timing_ms(self.solve_ms),
                "compute_ms": timing_ms([c for _, _, c in self.step_ms]),
                "input_wait_ms": timing_ms([w for _, w, _ in self.step_ms]),
                "slowest_steps": sorted(self.step_ms, key=lambda x: -x[1] - x[2])[:5],
                "reference_sources": self.ref_sources, "control_sources": self.sources, "can": self.can,
                "bus_off_since_s": self.bus_off_since_s, "guard": dict(g.counts) if g is not None else {},
                "bus": self.bus_stats(("state", "radar", "spat", "reference"))}


NODE_TYPES: dict[str, type[Node]] = {"traffic": TrafficNode, "planner": PlannerNode, "acc": AccNode,
                                     "vehicle-interface": VehicleInterfaceNode}


def main(argv: list[str] | None = None) -> int:
    """``python -m ecoacc.sil.nodes NAME CONFIG.json``: run one node until it is done or told to stop."""
    argv = sys.argv[1:] if argv is None else argv
    limit_blas_threads()  # as `ecoacc run` (ecoacc.blas_threads): the SIL trip equals it to the digit
    if len(argv) != 2 or argv[0] not in NODE_TYPES:
        print("usage: python -m ecoacc.sil.nodes {" + ",".join(NODE_NAMES) + "} CONFIG.json", file=sys.stderr)
        return 2
    config = json.loads(Path(argv[1]).read_text("utf-8"))
    node = NODE_TYPES[argv[0]](config)
    signal.signal(signal.SIGTERM, lambda *_: node.stop.set())
    signal.signal(signal.SIGINT, lambda *_: node.stop.set())
    code = 0
    gc.freeze()  # what is alive now (modules, the scenario) is never scanned: shorter full collections
    try:
        node.run()
    except SystemExit as e:
        code = int(e.code or 0)
    except BaseException:
        node.state = "fault"
        import traceback

        traceback.print_exc()
        code = 1
    finally:
        try:
            node.write_stats()
        finally:
            node.close()
    return code


if __name__ == "__main__":
    sys.exit(main())
