"""The frame of a SIL node: its bus, heartbeat, counters, publishers with the wire's faults, and
the inbox that assembles an observation from the messages of one instant.

The nodes themselves are in :mod:`ecoacc.sil.nodes` (traffic, planner, ACC) and
:mod:`ecoacc.sil.vehicle_interface`; the launcher in :mod:`ecoacc.sil.launcher`.
"""

from __future__ import annotations

import collections
import heapq
import json
import math
import os
import random
import threading
import time
import tomllib
from pathlib import Path

import numpy as np

from ecoacc.config.scenario import Scenario, scenario_from_mapping
from ecoacc.models.observation import Observation, SpatMessage
from ecoacc.sil.bus import SilBus
from ecoacc.sil.faults import Fault, parse_faults
from ecoacc.sil.messages import EgoState, Heartbeat, Message, RadarTrack, Spat

NODE_NAMES = ("traffic", "planner", "acc", "vehicle-interface")
HEARTBEAT_S = 0.1  # [s] of wall time between heartbeats
STATS_EVERY_BEATS = 10  # a node writes its counters this often (a killed node leaves the last ones)
INPUT_WAIT_FRACTION = 0.3  # a consumer waits this part of a step for the inputs of its state
LOCKSTEP_INPUT_WAIT_S = 0.02  # [s] of wall time, at least, on the lockstep clock (a fast time scale)
CLOCKS = ("realtime", "lockstep")
STEP_TIMEOUT_S = 2.0  # [s] of wall time a lockstep step waits for its actuation, by default
CAN_CHANNEL = "vcan0"
TORQUE_FRAME_LIMIT_NM = 20000.0  # WHEEL_TORQUE_REQ's range in ecoacc.dbc
ACCEL_FRAME_LIMITS = (-10.23, 10.24)  # ACCEL_REQ's range [m/s^2]


# -- what every node shares -------------------------------------------------------------------------
class Node:
    """The frame of a node: the bus, the heartbeat, the stop flag, the counters file."""

    name = ""

    def __init__(self, config: dict) -> None:
        self.config = config
        self.scenario: Scenario = scenario_from_mapping(tomllib.loads(config["scenario_toml"]))
        self.faults: tuple[Fault, ...] = parse_faults(config.get("faults", ()))
        self.dt_s = self.scenario.acc.dt_s
        self.time_scale = float(config["time_scale"])
        self.step_wall_s = self.dt_s / self.time_scale
        # realtime: the traffic node's clock runs at the time scale whatever the others do;
        # lockstep: it goes on when the step's actuation is in (or step_timeout_s passed)
        self.lockstep = config.get("clock", "realtime") == "lockstep"
        self.step_timeout_s = float(config.get("step_timeout_s") or STEP_TIMEOUT_S)
        self.input_wait_s = INPUT_WAIT_FRACTION * self.step_wall_s
        if self.lockstep:
            self.input_wait_s = max(self.input_wait_s, LOCKSTEP_INPUT_WAIT_S)
        self._beats: dict[str, tuple[float, str]] = {}  # watched peers: (wall time, state) of the last beat
        self.stop = threading.Event()
        self.state = "starting"
        self.t_sim = 0.0
        self._parent = int(config["launcher_pid"])
        self.bus = SilBus.connect_to(config["endpoint"])
        self._seq: dict[str, int] = {}
        self._seq_lock = threading.Lock()
        self._beat = threading.Thread(target=self._heartbeat, name=f"{self.name}-heartbeat", daemon=True)
        self._beat.start()

    def watch(self, peers: tuple[str, ...]) -> None:
        """Follow the heartbeats of ``peers`` (:meth:`running`)."""
        for n in peers:
            self.bus.subscribe(f"heartbeat/{n}", Heartbeat,
                               lambda hb: self._beats.__setitem__(hb.node, (time.perf_counter(), hb.state)))

    def running(self, peer: str, within_s: float) -> bool:
        """Whether a watched ``peer`` beat within the last ``within_s`` of wall time, running (a
        node that starts again, or is gone, is not waited for)."""
        t, state = self._beats.get(peer, (-math.inf, ""))
        return state == "running" and time.perf_counter() - t <= within_s

    def next_seq(self, topic: str) -> int:
        with self._seq_lock:
            n = self._seq.get(topic, 0)
            self._seq[topic] = n + 1
            return n

    def publish(self, topic: str, msg: Message) -> None:
        self.bus.publish(topic, msg)

    def _heartbeat(self) -> None:
        topic = f"heartbeat/{self.name}"
        beats = 0
        while not self.stop.is_set():
            beats += 1
            if beats % STATS_EVERY_BEATS == 0:  # a killed node leaves its counters of a moment ago
                try:
                    self.write_stats()
                except Exception:  # noqa: BLE001 - counters changing under the snapshot: next time
                    pass
            if os.getppid() != self._parent:  # the launcher is gone: never outlive it
                self.stop.set()
                break
            try:
                self.publish(topic, Heartbeat(seq=self.next_seq(topic), stamp_s=self.t_sim, node=self.name,
                                              state=self.state))
            except Exception:  # noqa: BLE001 - a closing session
                break
            self.stop.wait(HEARTBEAT_S)

    def run(self) -> None:  # pragma: no cover - each node has its own
        raise NotImplementedError

    def stats(self) -> dict:
        return {}

    def bus_stats(self, topics: tuple[str, ...]) -> dict:
        out = {}
        for t in topics:
            st = self.bus.stats(t)
            out[t] = {"received": st.received, "dropped": st.dropped, "stale": st.stale, "restarts": st.restarts,
                      "malformed": st.malformed,
                      "latency_ms_p99": None if st.latency is None else 1e3 * st.latency.p99_s}
        return out

    def write_stats(self) -> None:
        folder = Path(self.config["work_dir"]) / "nodes"
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{self.name}.{os.getpid()}.tmp"
        tmp.write_text(json.dumps(self.stats(), default=float), "utf-8")
        os.replace(tmp, folder / f"{self.name}.json")

    def open_can(self, *, timeout_s: float | None = None, log_path: Path | None = None) -> None:
        """``self.link`` on the run's CAN channel, and ``self.gateway`` carrying python-can's
        in-process virtual bus over Zenoh (None on a real CAN: it needs no gateway)."""
        from ecoacc.sil.can import DEFAULT_TIMEOUT_S, CanGateway, CanLink, CanLinkConfig

        cfg = CanLinkConfig(channel=self.config.get("can_channel") or CAN_CHANNEL,
                            interface=self.config.get("can_interface") or "virtual",
                            timeout_s=DEFAULT_TIMEOUT_S if timeout_s is None else timeout_s)
        self.link = CanLink(cfg, log_path=log_path)
        self.gateway = CanGateway(self.bus, cfg) if cfg.interface == "virtual" else None

    def observe(self, inbox: Inbox, state: EgoState, guard) -> Observation:
        """The guarded observation of ``state``'s instant: its radar and SPaT awaited a part of a
        step (:data:`INPUT_WAIT_FRACTION`; on the lockstep clock at least :data:`LOCKSTEP_INPUT_WAIT_S`),
        then what there is."""
        inbox.wait_stamped(("radar", "spat"), state.stamp_s, self.input_wait_s)
        return guard.filter(observation_of(self.scenario, state, inbox.at("radar", state.stamp_s),
                                           inbox.at("spat", state.stamp_s)))

    def close(self) -> None:
        if getattr(self, "gateway", None) is not None:
            self.gateway.close()
        if getattr(self, "link", None) is not None:
            self.link.close()
        self.stop.set()
        self._beat.join(timeout=1.0)
        self.bus.close()


def node_rng(config: dict, stream: str) -> random.Random:
    """A random stream of the run's seed, one per use (the faults' drops)."""
    return random.Random(f"{config['seed']}:{stream}")


class Publisher:
    """A node's outgoing topic: sequence numbers, and the faults of the wire (delay, drop).

    A dropped message still takes its sequence number (it was sent and lost: receivers count
    it); a delayed one goes out ``delay_s / time_scale`` of wall time later, in order. On the
    lockstep clock the delay is simulation time: a message goes out with the first later one
    stamped ``delay_s`` after it or more.
    """

    def __init__(self, node: Node, topic: str) -> None:
        self.node, self.topic = node, topic
        self.delay_wall_s = 0.0
        self.delay_sim_s = 0.0
        self.drop_p = 0.0
        for f in node.faults:
            if f.target == topic and f.kind == "delay":
                if node.lockstep:
                    self.delay_sim_s = f.delay_s
                else:
                    self.delay_wall_s = f.delay_s / node.time_scale
            if f.target == topic and f.kind == "drop":
                self.drop_p = f.probability
        self._rng = node_rng(node.config, f"drop:{topic}")
        self.sent = self.dropped = 0
        self.dropped_seqs: list[int] = []  # a receiver sees a loss only below the last seq it got
        self._queue: list[tuple[float, int, Message]] = []
        self._cv = threading.Condition()
        self._worker: threading.Thread | None = None
        if self.delay_wall_s > 0.0:
            self._worker = threading.Thread(target=self._drain, name=f"delay-{topic}", daemon=True)
            self._worker.start()

    def seq(self) -> int:
        return self.node.next_seq(self.topic)

    def send(self, msg: Message) -> None:
        if self.drop_p > 0.0 and self._rng.random() < self.drop_p:
            self.dropped += 1
            self.dropped_seqs.append(msg.seq)
            return
        self.sent += 1
        if self.delay_sim_s > 0.0:  # lockstep: released by the simulation time of later messages
            self._queue.append((msg.stamp_s + self.delay_sim_s, msg.seq, msg))
            while self._queue and self._queue[0][0] <= msg.stamp_s + 1e-9:
                self.node.publish(self.topic, self._queue.pop(0)[2])
            return
        if self._worker is None:
            self.node.publish(self.topic, msg)
            return
        with self._cv:
            heapq.heappush(self._queue, (time.perf_counter() + self.delay_wall_s, msg.seq, msg))
            self._cv.notify()

    def _drain(self) -> None:
        while not self.node.stop.is_set():
            with self._cv:
                if not self._queue:
                    self._cv.wait(0.05)
                    continue
                due, _, msg = self._queue[0]
                wait = due - time.perf_counter()
                if wait > 0:
                    self._cv.wait(wait)
                    continue
                heapq.heappop(self._queue)
            try:
                self.node.publish(self.topic, msg)
            except Exception:  # noqa: BLE001 - closing
                return


class Inbox:
    """The recent messages of each subscribed topic, and a wake-up when a new state arrives."""

    KEEP = 16  # messages kept per topic

    def __init__(self, node: Node, topics: dict[str, type[Message]]) -> None:
        self._cv = threading.Condition()
        self._recent: dict[str, collections.deque] = {t: collections.deque(maxlen=self.KEEP) for t in topics}
        for topic, cls in topics.items():
            node.bus.subscribe(topic, cls, lambda m, topic=topic: self._put(topic, m))

    def _put(self, topic: str, msg: Message) -> None:
        with self._cv:
            self._recent[topic].append(msg)
            self._cv.notify_all()

    def get(self, topic: str) -> Message | None:
        """The latest message of ``topic``."""
        with self._cv:
            q = self._recent[topic]
            return q[-1] if q else None

    def recent(self, topic: str) -> list[Message]:
        """The kept messages of ``topic``, oldest first (a copy)."""
        with self._cv:
            return list(self._recent[topic])

    def at(self, topic: str, stamp_s: float) -> Message | None:
        """The latest message of ``topic`` stamped at or before ``stamp_s`` (None: none)."""
        with self._cv:
            for m in reversed(self._recent[topic]):
                if m.stamp_s <= stamp_s + 1e-9:
                    return m
            return None

    def wait_new_state(self, after_seq: int, timeout_s: float) -> EgoState | None:
        """The latest state if its ``seq`` is above ``after_seq`` (None: none within ``timeout_s``).

        By ``seq``, not by stamp: before the clock starts the traffic node repeats the first
        instant, and the consumers answer each (their warm-up)."""
        deadline = time.perf_counter() + timeout_s
        with self._cv:
            while True:
                q = self._recent["state"]
                if q and q[-1].seq > after_seq:
                    return q[-1]
                left = deadline - time.perf_counter()
                if left <= 0:
                    return None
                self._cv.wait(left)

    def wait_stamped(self, topics: tuple[str, ...], stamp_s: float, timeout_s: float) -> None:
        """Wait until every topic has a message stamped ``stamp_s`` or later (or ``timeout_s`` passed)."""
        deadline = time.perf_counter() + timeout_s
        with self._cv:
            while True:
                if all(self._recent[t] and self._recent[t][-1].stamp_s >= stamp_s - 1e-9 for t in topics):
                    return
                left = deadline - time.perf_counter()
                if left <= 0:
                    return
                self._cv.wait(left)


def observation_of(scenario: Scenario, state: EgoState, radar: RadarTrack | None, spat: Spat | None) -> Observation:
    """The closed loop's observation from the wire: the radar only if of the state's instant
    (a missing one is a lost track, which the guard coasts), the latest SPaT whatever its age
    (the guard judges it), of the signals still ahead."""
    current = radar is not None and abs(radar.stamp_s - state.stamp_s) < 1e-9
    track = radar.to_observation() if current else None
    msgs: tuple[SpatMessage, ...] = ()
    if spat is not None:
        msgs = tuple(m for m in spat.to_observation() if m.position_m > state.s_m or spat.stamp_s == state.stamp_s)
    return Observation(t_s=state.stamp_s, s_m=state.s_m, v_mps=state.v_mps, a_mps2=state.a_mps2, radar=track,
                       spat=msgs, done=state.s_m >= scenario.road.length_m, radar_cut_out=current and radar.cut_out)


def timing_ms(values: list[float]) -> dict:
    if not values:
        return {"median": None, "p99": None, "max": None, "count": 0}
    a = np.asarray(values, dtype=float)
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "max": float(a.max()),
            "count": int(a.size)}


def env_options_of(traffic: str, mapping: dict | None):
    """The environment options of ``traffic`` from their mapping (None: the defaults)."""
    from ecoacc.config.schema import from_mapping
    from ecoacc.envs.factory import env_options_type

    return None if mapping is None else from_mapping(env_options_type(traffic), mapping, "env_options")


def torque_within_limits_nm(model, accel_mps2: float, v_mps: float, grade_rad: float) -> float:
    """The wheel torque of ``accel_mps2`` at ``v_mps`` on ``grade_rad``, within the vehicle's
    braking and tractive limits [N*m]."""
    t = float(model.torque_for_accel_nm(accel_mps2, v_mps, grade_rad))
    return float(np.clip(t, model.config.wheel_torque_min_nm, float(model.torque_max_nm(v_mps))))
