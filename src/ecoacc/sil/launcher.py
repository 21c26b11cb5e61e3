"""The SIL launcher: start the four nodes, watch them, inject the faults, stop them all.

:func:`run_sil` is ``ecoacc sil``: it opens the Zenoh hub every node connects to, records every
topic into an MCAP file, starts ``traffic``, ``planner``, ``acc`` and ``vehicle-interface`` as
child processes (:mod:`ecoacc.sil.nodes`), kills or restarts them at the simulation times the
faults name, and when the trip is over stops every node (SIGTERM, then SIGKILL after
:data:`STOP_GRACE_S`). No node outlives it: each child is started with the kernel's
parent-death signal (SIGKILL when the launcher dies, on Linux) and leaves by itself when its
parent changes; :func:`run_sil` kills whatever is left in its ``finally``.

The result (:class:`SilResult`) holds the episode (the same :class:`~ecoacc.sim.loop.EpisodeResult`
as ``ecoacc run``, from the traffic node's ground truth) and the SIL figures: the jitter of the
ACC's 200 ms task, deadline misses, the latency from a SPaT broadcast to the command that
answers it at the plant, messages dropped per topic, what each node did and how each fault
degraded the trip.
"""

from __future__ import annotations

import ctypes
import dataclasses
import json
import math
import os
import pickle
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ecoacc.choices import CONTROLLERS
from ecoacc.config.scenario import Scenario, scenario_to_toml
from ecoacc.errors import ConfigError
from ecoacc.sil.faults import Fault, parse_faults
from ecoacc.sil.node import CLOCKS, NODE_NAMES, STEP_TIMEOUT_S, env_options_of

SIL_TRAFFIC = ("builtin", "sumo", "none")
STOP_GRACE_S = 5.0  # [s] of wall time a node gets to stop after SIGTERM
START_ALLOWANCE_S = 150.0  # [s] of wall time for the nodes' start and the initial plan
WALL_MARGIN = 1.5  # the trip may take this many times its paced duration before it is cut
POLL_S = 0.005  # [s] the launcher's watch period
RECORDED_TOPICS = ("state", "radar", "spat", "reference", "command", "actuation")
PR_SET_PDEATHSIG = 1
# the eco-driving task yields the CPU to the 200 ms control chain (as a lower-priority task would)
NODE_NICE = {"planner": 5}


@dataclass(frozen=True, kw_only=True)
class SilOptions:
    """How to run one SIL trip."""

    controller: str = "eco-acc"
    traffic: str = "builtin"
    seed: int = 0
    time_scale: float = 1.0  # simulated seconds per wall-clock second (lockstep: at most)
    # realtime: the simulation clock runs at the time scale whatever the nodes do (a late command
    # is a deadline miss); lockstep: each step waits for its actuation, up to step_timeout_s of
    # wall time, so that a trip is the same on a loaded machine (SUMO's and CARLA's synchronous mode)
    clock: str = "realtime"
    step_timeout_s: float = STEP_TIMEOUT_S
    faults: tuple[str, ...] = ()
    max_time_s: float | None = None  # default: the scenario's eco.max_travel_time_s
    record: bool = True  # the MCAP recording (with out_dir)
    # the environment's options as a mapping (ecoacc.envs.factory.env_options_type(traffic)'s fields)
    env_options: dict | None = None
    can_interface: str = "virtual"  # or "socketcan" on a Linux machine with can_channel up
    can_channel: str = "vcan0"

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS or self.controller == "eco-offline":
            raise ConfigError("--controller", self.controller, "eco-acc or acc-only")
        if self.traffic not in SIL_TRAFFIC:
            raise ConfigError("--traffic", self.traffic, "one of " + ", ".join(SIL_TRAFFIC))
        if not (0.0 < self.time_scale <= 100.0 and math.isfinite(self.time_scale)):
            raise ConfigError("--time-scale", self.time_scale, "a number in (0, 100]")
        if self.clock not in CLOCKS:
            raise ConfigError("--clock", self.clock, "one of " + ", ".join(CLOCKS))
        if not (0.05 <= self.step_timeout_s <= 600.0 and math.isfinite(self.step_timeout_s)):
            raise ConfigError("--step-timeout", self.step_timeout_s, "seconds of wall time in [0.05, 600]")
        parse_faults(self.faults)
        from ecoacc.sil.can import CanLinkConfig

        CanLinkConfig(channel=self.can_channel, interface=self.can_interface)  # checks both
        if self.env_options is not None:
            env_options_of(self.traffic, self.env_options)



@dataclass
class NodeRecord:
    """One node's life as the launcher saw it."""

    name: str
    starts: int = 0
    exit_codes: list[int] = field(default_factory=list)
    killed_at_s: list[float] = field(default_factory=list)  # by a fault, simulation time
    unexpected_exit_at_s: float | None = None
    pids: list[int] = field(default_factory=list)  # one per start

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class SilResult:
    """The episode and the SIL figures of one trip (``summary.json`` is ``to_dict``)."""

    episode: Any  # ecoacc.sim.loop.EpisodeResult, or None when the traffic node failed
    sil: dict
    ok: bool  # the trip ran to its end with every node as the faults left it
    message: str = ""

    def to_dict(self) -> dict:
        out = self.episode.summary.to_dict() if self.episode is not None else {}
        out["sil"] = self.sil
        return out


def _child_setup(nice: int) -> Any:
    def setup() -> None:  # pragma: no cover - runs in the child between fork and exec
        _pdeathsig()
        if nice:
            os.nice(nice)

    return setup


def _pdeathsig() -> None:  # pragma: no cover - runs in the child between fork and exec
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except OSError:
        pass  # not Linux: the node's own parent check still ends it


class _Nodes:
    """The child processes, by name."""

    def __init__(self, config_path: Path, work: Path) -> None:
        self.config_path, self.work = config_path, work
        self.procs: dict[str, subprocess.Popen] = {}
        self.records: dict[str, NodeRecord] = {}
        self._logs: list[Any] = []

    def start(self, name: str) -> None:
        rec = self.records.setdefault(name, NodeRecord(name))
        rec.starts += 1
        log = open(self.work / f"{name}.{rec.starts}.log", "wb")  # noqa: SIM115 - closed in stop_all
        self._logs.append(log)
        env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONUNBUFFERED="1")
        self.procs[name] = subprocess.Popen(
            [sys.executable, "-m", "ecoacc.sil.nodes", name, str(self.config_path)], stdout=log,
            stderr=subprocess.STDOUT, env=env,
            preexec_fn=_child_setup(NODE_NICE.get(name, 0)) if sys.platform == "linux" else None)
        rec.pids.append(self.procs[name].pid)

    def kill(self, name: str) -> None:
        p = self.procs[name]
        if p.poll() is None:
            p.kill()
        self.records[name].exit_codes.append(p.wait())

    def stop_all(self) -> None:
        live = [p for p in self.procs.values() if p.poll() is None]
        for p in live:
            p.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + STOP_GRACE_S
        for p in live:
            try:
                p.wait(timeout=max(deadline - time.monotonic(), 0.01))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for name, p in self.procs.items():
            rec = self.records[name]
            if len(rec.exit_codes) < rec.starts:
                rec.exit_codes.append(p.returncode)
        for log in self._logs:
            log.close()


def run_sil(scenario: Scenario, options: SilOptions, *, out_dir: Path | None = None,
            progress=None) -> SilResult:
    """Run one SIL trip (module docstring). ``out_dir`` receives ``recording.mcap`` and
    ``can.log`` (the caller writes the rest); ``progress(s_m, length_m)`` is called as the ego
    moves."""
    from ecoacc.sil.bus import SilBus
    from ecoacc.sil.messages import MESSAGE_TYPES, EgoState, Heartbeat
    from ecoacc.sil.recording import McapRecorder

    faults = parse_faults(options.faults)
    work = Path(tempfile.mkdtemp(prefix="ecoacc-sil-"))
    hub = SilBus.listen_local()
    recorder = None
    nodes: _Nodes | None = None
    t_now = [math.nan]
    t_start = [math.nan]
    s_now = [0.0]

    def on_state(m: EgoState) -> None:
        if math.isnan(t_start[0]):
            t_start[0] = m.stamp_s
        t_now[0], s_now[0] = m.stamp_s, m.s_m

    try:
        if out_dir is not None and options.record:
            metadata = {"scenario": scenario.name, "controller": options.controller, "traffic": options.traffic,
                        "seed": str(options.seed), "time_scale": repr(options.time_scale), "clock": options.clock,
                        "faults": ",".join(options.faults)}
            recorder = McapRecorder(Path(out_dir) / "recording.mcap", metadata=metadata)
            for n in NODE_NAMES:
                recorder.record(hub, f"heartbeat/{n}", Heartbeat)
            if options.can_interface == "virtual":  # the gateway's frames (a real CAN: see can.log)
                recorder.record_can(hub, options.can_channel)
        # one subscription per topic (the hub counts each topic's losses on it): recording, and the
        # simulation clock for the timed faults
        by_topic = {t.TOPIC: t for t in MESSAGE_TYPES}
        for topic in RECORDED_TOPICS:
            def seen(m, topic=topic) -> None:
                if recorder is not None:
                    recorder.write(topic, m)
                if topic == "state":
                    on_state(m)

            hub.subscribe(topic, by_topic.get(topic) or by_topic["command"], seen)
        config = {"scenario_toml": scenario_to_toml(scenario), "controller": options.controller,
                  "traffic": options.traffic, "seed": int(options.seed), "time_scale": float(options.time_scale),
                  "clock": options.clock, "step_timeout_s": float(options.step_timeout_s),
                  "faults": list(options.faults), "endpoint": hub.endpoint, "work_dir": str(work),
                  "out_dir": str(out_dir) if out_dir is not None else "", "launcher_pid": os.getpid(),
                  "max_time_s": options.max_time_s, "env_options": options.env_options,
                  "can_interface": options.can_interface, "can_channel": options.can_channel}
        cfg_path = work / "config.json"
        cfg_path.write_text(json.dumps(config), "utf-8")
        nodes = _Nodes(cfg_path, work)
        for n in NODE_NAMES:
            nodes.start(n)
        pending = sorted((f for f in faults if f.kind in ("kill", "restart")), key=lambda f: f.at_s)
        applied: list[dict] = []
        max_t = options.max_time_s or scenario.eco.max_travel_time_s
        wall_limit = START_ALLOWANCE_S + WALL_MARGIN * max_t / options.time_scale
        if options.clock == "lockstep":  # a step may take its timeout (the ACC's and the planner's restarts)
            wall_limit += max_t / scenario.acc.dt_s * options.step_timeout_s
        t_wall0 = time.monotonic()
        failure = ""
        expected_dead: set[str] = set()
        last_progress = -math.inf
        while True:
            traffic = nodes.procs["traffic"]
            if traffic.poll() is not None:
                break
            if time.monotonic() - t_wall0 > wall_limit:
                failure = f"the trip did not end within {wall_limit:.0f} s of wall time"
                break
            elapsed = t_now[0] - t_start[0]
            while pending and not math.isnan(elapsed) and elapsed >= pending[0].at_s - 1e-9:
                f = pending.pop(0)
                nodes.kill(f.target)
                nodes.records[f.target].killed_at_s.append(t_now[0])
                applied.append({**f.to_dict(), "injected_at_s": t_now[0]})
                if f.kind == "restart":
                    nodes.start(f.target)
                else:
                    expected_dead.add(f.target)
            for name, p in nodes.procs.items():
                rec = nodes.records[name]
                if name != "traffic" and name not in expected_dead and p.poll() is not None \
                        and rec.unexpected_exit_at_s is None:
                    rec.unexpected_exit_at_s = t_now[0]
                    failure = failure or f"node {name} exited unexpectedly (status {p.returncode}); see its log"
            if progress is not None and time.monotonic() - last_progress >= 1.0:
                progress(s_now[0], scenario.road.length_m)
                last_progress = time.monotonic()
            time.sleep(POLL_S)
        nodes.stop_all()
        logs = {p.name: p.read_text("utf-8", "replace")[-4000:] for p in sorted(work.glob("*.log"))}
        node_stats = {}
        for p in (work / "nodes").glob("*.json"):
            node_stats[p.stem] = json.loads(p.read_text("utf-8"))
        episode = None
        ep_path = work / "episode.pkl"
        if ep_path.exists():
            episode = pickle.loads(ep_path.read_bytes())
        rc = nodes.records["traffic"].exit_codes[-1] if nodes.records["traffic"].exit_codes else None
        if episode is None:
            failure = failure or f"the traffic node ended without a result (status {rc})"
        sil = _sil_figures(options, scenario.acc.dt_s, faults, applied, nodes, node_stats, hub, recorder is not None)
        if episode is not None:
            episode = _with_node_timings(episode, node_stats)
        if failure:
            sil["failure"] = failure
            sil["logs"] = logs
        return SilResult(episode=episode, sil=sil, ok=not failure, message=failure)
    finally:
        if nodes is not None:
            for p in nodes.procs.values():
                if p.poll() is None:
                    p.kill()
                    p.wait()
        if recorder is not None:
            recorder.close()
        hub.close()
        shutil.rmtree(work, ignore_errors=True)


def _with_node_timings(episode, node_stats: dict):
    """The episode's summary with the MPC and planner solve times the nodes measured."""
    from ecoacc.sim.summary import TimingStats

    s = episode.summary
    acc, planner = node_stats.get("acc", {}), node_stats.get("planner", {})
    changes = {}
    if acc.get("mpc_solve_ms"):
        m = acc["mpc_solve_ms"]
        changes["mpc_solve_ms"] = TimingStats(median=m["median"], p99=m["p99"], max=m["max"])
    if planner.get("planner_solve_ms"):
        m = planner["planner_solve_ms"]
        changes["planner_solve_ms"] = TimingStats(median=m["median"], p99=m["p99"], max=m["max"])
        changes["planner_solves"] = int(planner.get("planner_solves", 0))
        changes["planner_infeasible_steps"] = int(planner.get("infeasible_steps", 0))
        changes["planner_near_miss_steps"] = int(planner.get("near_miss_steps", 0))
        changes["planner_relaxed_terminal_plans"] = int(planner.get("relaxed_terminal_plans", 0))
    return dataclasses.replace(episode, summary=dataclasses.replace(s, **changes))


def _sil_figures(options: SilOptions, dt_s: float, faults: tuple[Fault, ...], applied: list[dict], nodes: _Nodes,
                 node_stats: dict, hub, recorded: bool) -> dict:
    traffic = node_stats.get("traffic", {})
    acc = node_stats.get("acc", {})
    vi = node_stats.get("vehicle-interface", {})
    dropped: dict[str, int] = {}
    last_seq: dict[str, int | None] = {}
    for topic in RECORDED_TOPICS:  # the launcher's own subscriber sees every publication
        st = hub.stats(topic)
        dropped[topic], last_seq[topic] = st.dropped, st.last_seq
    applied_specs = {a["spec"] for a in applied}
    for f in faults:
        if f.kind not in ("kill", "restart"):
            at = acc.get("bus_off_since_s") if f.kind == "bus-off" else None  # delay, drop: the whole trip
            applied.append({**f.to_dict(), "injected_at_s": at})
        elif f.spec not in applied_specs:
            applied.append({**f.to_dict(), "injected_at_s": None, "note": "the trip ended before it"})
    return {
        "time_scale": options.time_scale,
        "clock": options.clock,
        "step_timeout_s": options.step_timeout_s if options.clock == "lockstep" else None,
        "step_wall_ms": 1e3 * dt_s / options.time_scale,
        "outcome": traffic.get("outcome"),
        "deadline_misses": traffic.get("deadline_misses"),
        "spat_to_command_ms": traffic.get("spat_to_actuation_ms"),
        "acc_period_jitter_ms": acc.get("period_jitter_ms"),
        "acc_response_ms": acc.get("response_ms"),
        "dropped_messages": dropped,
        "last_seq_received": last_seq,  # a loss after the last message received is not seen
        "faults": applied,
        "degradation": {
            "reference_sources": acc.get("reference_sources"),
            "guard": acc.get("guard"),
            "can": acc.get("can"),
            "safe_stop_at_s": vi.get("safe_stop_at_s"),
            "standstill_at_s": vi.get("standstill_at_s"),
            "safe_stop_max_decel_mps2": vi.get("safe_stop_max_decel_mps2"),
            "safe_stop_decisions": vi.get("safe_stop_decisions"),
            "safe_stop_emergency_steps": vi.get("emergency_steps"),
            "frames": vi.get("frames"),
        },
        "nodes": {name: {**rec.to_dict(), "stats": node_stats.get(name)} for name, rec in nodes.records.items()},
        "recording": "recording.mcap" if recorded else None,
    }
