"""The Live Oak corridor in SUMO with an ego vehicle in it: what every SUMO run shares.

SUMO simulates the background traffic (Krauss car following, LC2013 lane changes, random
arrivals and turns, see :mod:`ecoacc.envs.sumo.build`) and the traffic lights (the scenario's
programs, fixed-time or actuated: :mod:`ecoacc.envs.sumo.network`). :class:`SumoCorridor`
starts SUMO, warms the corridor up, inserts the ego, reads the signals and the ego's sensors,
checks collisions and records the red periods. Who drives the ego is its subclasses' job:

- :class:`~ecoacc.envs.sumo.env.SumoCorridorEnv`: our plant, commanded with a wheel torque
  (the :class:`~ecoacc.envs.base.Environment` of the closed loop);
- :class:`~ecoacc.baselines.glosa.GlosaCorridor`: SUMO's own driver with its GLOSA device (an
  external baseline).

Sensors: radar from ``vehicle.getLeader`` on the ego's lane (bumper-to-bumper gap: SUMO's
distance plus the ego's ``minGap``, :meth:`SumoCorridor._ego_min_gap_m`; leader speed from
``vehicle.getSpeed``), nothing beyond ``radar_range_m``, cut-outs (:mod:`~ecoacc.envs.sumo.radar`);
SPaT from the traffic lights: the state of the ego's through link, the time to its next change
from ``trafficlight.getNextSwitch`` plus the durations of the following program phases in which
that link keeps its phase (actuated phases count with ``minDur``: the earliest change); with
actuated programs also the latest change (J2735 ``maxEndTime``): the current phase at its
``maxDur`` (``getSpentDuration``) and the following ones at theirs.

Time: SUMO first runs ``warmup_s`` without the ego to fill the corridor; environment time 0 is
SUMO time ``warmup_s`` (the programs' offsets are shifted accordingly). Crossings are
interpolated as in the built-in environment, with the true phase of the SUMO signal at the
crossing time (a SUMO state read at time T holds over [T, T + dt)).

Collisions: SUMO checks them (``--collision.action warn``, ``--collision.mingap-factor 0``,
``--collision.check-junctions``) and nothing is teleported (``--time-to-teleport -1``).
``StepInfo.collision`` is true when SUMO reports a collision involving the ego in the step or
the true gap is ``<= 0``; every SUMO collision is counted in :attr:`SumoCorridor.collisions`,
except SUMO's junction reports between the ego and a vehicle whose body does not overlap it (a
SUMO 1.28 artefact: the follower entering a junction the ego is leaving), which are counted in
``junction_false_alarms`` instead (:func:`~ecoacc.envs.sumo.geometry.bodies_overlap`).

Process: :mod:`ecoacc.envs.sumo.backend`. libsumo holds one simulation per process: a
corridor holds it from :meth:`~SumoCorridor.reset` until :meth:`~SumoCorridor.release` or
:meth:`~SumoCorridor.close`. Every start runs in ``try/finally`` so no SUMO process outlives
its corridor; a step slower than ``max_step_wall_s`` raises.
"""

from __future__ import annotations

import dataclasses
import math
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.config.schema import check_field_bounds, field
from ecoacc.envs.base import SignalCrossing, StepInfo, SurroundingVehicles, crossing_offset_s
from ecoacc.envs.controls import check_signal_controls
from ecoacc.envs.plant import PlantOptions
from ecoacc.envs.sensors import DEFAULT_RADAR_RANGE_M, Radar, SpatReceiver
from ecoacc.envs.sumo import build as sumo_build
from ecoacc.envs.sumo import network as sn
from ecoacc.envs.sumo import radar as sumo_radar
from ecoacc.envs.sumo.backend import BACKENDS, SumoProcess, resolve_backend
from ecoacc.envs.sumo.geometry import bodies_overlap
from ecoacc.envs.sumo.insertion import clear_start
from ecoacc.errors import ConfigError, SimulatorError
from ecoacc.models.observation import Observation
from ecoacc.models.signals import Phase, SignalTimeline

EGO_ID = "ego"
EGO_TYPE = "ego_t"
EGO_ROUTE = "ego_route"
LEADER_LOOKAHEAD_M = 500.0  # [m] the true gap is looked up this far ahead
CLOCK_TOL_S = 1e-6  # [s]
SUMO_TIME_RES_S = 1e-3  # [s] SUMO's clock resolution
N_STREAMS = 3  # independent random streams: SUMO seed, sensors, red extensions (the first two
# are the same for any number of streams: SeedSequence children are keyed by their index)
SUMO_SEED_MAX = 2**31 - 1

_PHASE_OF_CHAR = {"G": Phase.GREEN, "g": Phase.GREEN, "y": Phase.YELLOW, "Y": Phase.YELLOW}


class _InsertionFailed(SimulatorError):
    """The standing ego could not be inserted (reset retries once with a wider clearing)."""


def link_phase(ch: str) -> Phase:
    """The phase shown to one link, from its character in SUMO's state string."""
    return _PHASE_OF_CHAR.get(ch, Phase.RED)


@dataclass(frozen=True, kw_only=True)
class SumoOptions(PlantOptions):
    """Options of a SUMO corridor run (validated on construction); the plant's are
    :class:`~ecoacc.envs.plant.PlantOptions`'."""

    signals: str = field("fixed", doc="signal programs: 'fixed' (the scenario's) or 'actuated'")
    backend: str = field("auto", doc="'libsumo' (in process), 'traci' (subprocess) or 'auto'")
    warmup_s: float = field(240.0, doc="SUMO time without the ego before t = 0 [s]", ge=0.0,
                            le=7200.0)
    demand_scale: float = field(1.0, doc="factor on every traffic volume [-]", ge=0.0, le=3.0)
    radar_range_m: float = field(DEFAULT_RADAR_RANGE_M, doc="radar range [m]", gt=0.0, le=400.0)
    radar_gap_noise_std_m: float = field(0.0, doc="radar gap noise std [m]", ge=0.0, le=10.0)
    radar_speed_noise_std_mps: float = field(0.0, doc="radar speed noise std [m/s]", ge=0.0,
                                             le=5.0)
    spat_range_m: float | None = field(None, doc="V2I range (default: the scenario's v2i.range_m) [m]", gt=0.0)
    net_file: Path | None = field(None, doc="corridor network (default: the shipped one, or one built for "
                                  "the scenario and cached: ecoacc.envs.sumo.build)")
    route_file: Path | None = field(None, doc="traffic demand (default: the network's)")
    max_step_wall_s: float = field(30.0, doc="a SUMO step slower than this raises [s]", gt=0.0)

    def __post_init__(self) -> None:
        if self.signals not in sn.SIGNAL_MODES:
            raise ConfigError("options.signals", self.signals,
                              "one of " + ", ".join(map(repr, sn.SIGNAL_MODES)))
        if self.backend not in BACKENDS:
            raise ConfigError("options.backend", self.backend,
                              "one of " + ", ".join(map(repr, BACKENDS)))
        check_field_bounds(self, "options.")


@dataclass
class SumoEpisode:
    """Mutable state of one SUMO episode (for :class:`SumoCorridor` and its subclasses)."""

    sim: SumoProcess
    t0_sumo_s: float
    n_steps: int
    s_m: float
    v_mps: float
    a_mps2: float
    torque_nm: float
    phases: list[Phase]  # ego-link phase of every signal at the current time
    ttc_s: list[float]  # earliest change of each signal's ego-link phase [s from now]
    red_log: list[list[list[float]]]  # per signal: observed [start, end] red intervals
    sensor_rng: np.random.Generator
    ttc_max_s: list[float] = dataclasses.field(default_factory=list)  # latest change (actuated programs) [s from now]
    lane_index: int = 0  # index into net.route_lanes of the ego's lane
    radar_target: str | None = None  # SUMO id of the vehicle the radar tracked at the last step
    done: bool = False


class SumoCorridor:
    """The scenario's corridor in SUMO with an ego in it (see the module docstring).

    Subclasses say who drives the ego: they give its SUMO vehicle type
    (:meth:`_ego_vtype`), extra SUMO options (:meth:`_ego_command_args`), its mode after
    insertion (:meth:`_prepare_ego`) and the radar offset (:meth:`_ego_min_gap_m`), and step the
    episode with :meth:`_sumo_step`, :meth:`_after_sumo_step` and :meth:`_observe`.

    Parameters
    ----------
    scenario : Scenario
        Its signal positions must match the network's stop lines (within 0.5 m).
    options : SumoOptions, optional
        Signal mode, backend, warm-up, demand, sensors.
    """

    def __init__(self, scenario: Scenario, *, options: SumoOptions | None = None) -> None:
        self.scenario = scenario
        self.dt_s = scenario.acc.dt_s
        self.options = options if options is not None else SumoOptions()
        check_signal_controls(scenario, "sumo")
        if {sg.control for sg in scenario.signals} - {"fixed"}:  # actuated signals: SUMO's actuated programs
            self.options = dataclasses.replace(self.options, signals="actuated")
        opt = self.options
        net_file, self.route_file = sumo_build.corridor_files(scenario, opt.net_file, opt.route_file)
        self.net = sn.load_corridor(net_file)
        sn.check_scenario_fits(self.net, scenario)
        self._radar = Radar(opt.radar_range_m, opt.radar_gap_noise_std_m,
                            opt.radar_speed_noise_std_mps)
        self._spat = SpatReceiver(opt.spat_range_m if opt.spat_range_m is not None else scenario.v2i.range_m)
        self._stops = np.array([sg.position_m for sg in scenario.signals])
        self._timelines = tuple(SignalTimeline(sg) for sg in scenario.signals)
        self._lane_starts = np.array([ls.s_start_m for ls in self.net.route_lanes])
        self._lane_index = {ls.lane_id: i for i, ls in enumerate(self.net.route_lanes)}
        self._tmp = Path(tempfile.mkdtemp(prefix="ecoacc-sumo-"))
        # per traffic light: (state, min duration, max duration) of each program phase [s]
        self._programs: dict[str, list[tuple[str, float, float]]] = {}
        self._ep: SumoEpisode | None = None
        self._closed = False
        self.collisions = 0  # SUMO collisions of the current episode (all vehicles)
        self.junction_false_alarms = 0  # SUMO junction reports dismissed (_overlaps_on_route)
        self.start_cleared_every_lane = False  # the last reset needed the start cleared on every lane
        self.start_cleared_followers = False  # ... and the followers that could not stop behind the ego
        self.ego_collisions: list[dict] = []  # SUMO collisions involving the ego (see _log_hit)
        self.backend = resolve_backend(opt.backend)

    # -- what the subclasses say ------------------------------------------------------------------
    def _ego_vtype(self, api) -> list[tuple[Any, float]]:
        """``(vehicletype setter, value)`` pairs of the ego's SUMO vehicle type."""
        raise NotImplementedError

    def _ego_command_args(self) -> list[str]:
        """Extra SUMO command-line options for this ego (e.g. a device)."""
        return []

    def _prepare_ego(self, sim: SumoProcess) -> None:
        """Set the ego's modes right after it was added (before the insertion step)."""

    def _ego_min_gap_m(self) -> float:
        """The ego's SUMO ``minGap``: ``getLeader`` measures the gap from it."""
        return 0.0

    # -- episode ------------------------------------------------------------------------------
    def reset(self, seed: int) -> Observation:
        """Start SUMO afresh with ``--seed`` from ``seed``, warm up, insert the standing ego."""
        if self._closed:
            raise SimulatorError(f"{type(self).__name__} is closed; create a new environment")
        self.release()
        sumo_ss, sensor_ss, signal_ss = np.random.SeedSequence(seed).spawn(N_STREAMS)
        sumo_seed = int(np.random.default_rng(sumo_ss).integers(0, SUMO_SEED_MAX))
        t0 = self.options.warmup_s
        if self.options.signals == "fixed":  # an adaptive signal's red extensions, drawn per episode
            rng = np.random.default_rng(signal_ss)
            self._timelines = tuple(SignalTimeline.sample(sg, rng, self._horizon_s()) for sg in self.scenario.signals)
        # a lane changer into the cleared slot, or a follower above the limit that cannot stop
        # behind the standing ego, can block the insertion: the same (deterministic) start is
        # redone with the slot cleared on every lane, then with those followers removed too
        for every_lane, followers in ((False, False), (True, False), (True, True)):
            sim = SumoProcess(self.backend, id(self), self.sumo_command(sumo_seed, t0))
            try:
                self._ep = self._start_episode(sim, t0, np.random.default_rng(sensor_ss),
                                               every_lane=every_lane, followers=followers)
                break
            except _InsertionFailed:
                sim.close()
                self._ep = None
                if followers:
                    raise SimulatorError("SUMO could not insert the ego at the route start (even with the "
                                         "start and the followers unable to stop cleared)") from None
            except BaseException:
                sim.close()
                self._ep = None
                raise
        self.start_cleared_every_lane = every_lane
        self.start_cleared_followers = followers
        obs, _ = self._observe(())
        return obs

    def red_windows(self, signal_index: int, t0_s: float, t1_s: float) -> np.ndarray:
        """True red intervals of a signal overlapping ``[t0_s, t1_s]`` as an (n, 2) array.

        Fixed-time: the program (identical to SUMO's, which the tests check). Actuated: the red
        intervals SUMO showed so far in this episode (the current red ends at its forecast end);
        later reds are not known yet and are not returned.
        """
        if self._ep is None:
            raise SimulatorError("red_windows needs an episode: call reset(seed) first")
        if not 0 <= signal_index < len(self._timelines):
            raise ConfigError("signal_index", signal_index,
                              f"an index in [0, {len(self._timelines)})")
        if self.options.signals == "fixed":
            return self._timelines[signal_index].red_windows(t0_s, t1_s)
        ep = self._ep
        rows = [list(r) for r in ep.red_log[signal_index]]
        if rows and math.isnan(rows[-1][1]):
            rows[-1][1] = self._t(ep) + ep.ttc_s[signal_index]
        w = np.asarray(rows, dtype=float).reshape(-1, 2)
        return w[(w[:, 1] > t0_s) & (w[:, 0] < t1_s)]

    def diagnostics(self) -> dict:
        """SUMO's own counts of the current episode (for the reliability evaluation)."""
        return {
            "collisions_all_vehicles": int(self.collisions),
            "ego_collision_reports": len(self.ego_collisions),
            "junction_false_alarms": int(self.junction_false_alarms),
            "start_cleared_every_lane": bool(self.start_cleared_every_lane),
            "start_cleared_followers": bool(self.start_cleared_followers),
        }

    def surrounding_vehicles(self) -> SurroundingVehicles | None:
        """The other vehicles on the ego's lane sequence (``net.route_lanes``) now: SUMO ids,
        front bumpers on the route coordinate, speeds (``None`` without a running episode).
        Reads SUMO's state only."""
        ep = self._ep
        if ep is None or self._closed:
            return None
        others = [(vid, front) for vid, front in self._route_vehicles(ep) if vid != EGO_ID]
        v = [float(ep.sim.call(ep.sim.api.vehicle.getSpeed, vid)) for vid, _ in others]
        return SurroundingVehicles(tuple(vid for vid, _ in others), np.asarray([f for _, f in others]), np.asarray(v))

    def _route_vehicles(self, ep: SumoEpisode):
        """``(SUMO id, front bumper on the route)`` of every vehicle on ``net.route_lanes``, the ego too."""
        api, sim = ep.sim.api, ep.sim
        for lane in self.net.route_lanes:
            for vid in sim.call(api.lane.getLastStepVehicleIDs, lane.lane_id):
                yield vid, lane.s_start_m + float(sim.call(api.vehicle.getLanePosition, vid))

    def _queue_lengths_m(self, ep: SumoEpisode) -> np.ndarray:
        """The queue standing at each stop line on the ego's lane sequence, the ego included
        (``v2i.queue_length``: J2735 ``queueLength``, what a roadside unit detects) [m]."""
        from ecoacc.models.queue import standing_queue_lengths_m

        api, sim = ep.sim.api, ep.sim
        front, length, speed = [], [], []
        for vid, s in self._route_vehicles(ep):
            front.append(s)
            length.append(float(sim.call(api.vehicle.getLength, vid)))
            speed.append(float(sim.call(api.vehicle.getSpeed, vid)))
        return standing_queue_lengths_m(self._stops, front, length, speed)

    def collision_reports(self) -> list[dict]:
        """SUMO's collision reports involving the ego in this episode (see ``_log_hit``)."""
        return list(self.ego_collisions)

    def release(self) -> None:
        """End the current episode and stop SUMO (a later :meth:`reset` starts a new one)."""
        self._end_episode()

    def close(self) -> None:
        """Stop SUMO and delete the temporary files; later reset/step raise (idempotent)."""
        try:
            self._end_episode()
        finally:
            self._closed = True
            shutil.rmtree(self._tmp, ignore_errors=True)

    def __del__(self) -> None:  # last resort: never leave a simulation running
        try:
            self.close()
        except Exception:  # noqa: BLE001
            pass

    # -- SUMO setup ---------------------------------------------------------------------------
    def _horizon_s(self) -> float:
        """How far (env time) the programs play drawn red extensions: twice the trip's time limit."""
        return 2.0 * self.scenario.eco.max_travel_time_s

    def sumo_command(self, sumo_seed: int, t0_sumo_s: float) -> list[str]:
        """SUMO's command line for a run of this corridor with ``--seed sumo_seed`` whose
        environment time 0 is SUMO time ``t0_sumo_s`` (the programs written for it)."""
        opt = self.options
        tls_file = self._tmp / f"signals_{opt.signals}.add.xml"
        # a switch SUMO schedules at time T is applied in the step that *starts* at T, so its
        # state read at T is one step old: the programs run one step ahead, and the state read
        # at T is the one of [T, T + dt) (SUMO traffic sees each change dt early)
        sn.write_signal_programs(self.scenario, self.net, opt.signals, t0_sumo_s - self.dt_s,
                                 tls_file, timelines=self._timelines, horizon_s=self._horizon_s())
        return [
            "-n", str(self.net.path), "-r", str(self.route_file), "-a", str(tls_file),
            "--step-length", f"{self.dt_s}", "--seed", str(sumo_seed),
            "--scale", f"{opt.demand_scale}",
            "--collision.action", "warn", "--collision.mingap-factor", "0",
            "--collision.check-junctions", "true", "--time-to-teleport", "-1",
            "--no-step-log", "true", "--no-warnings", "true", "--duration-log.disable", "true",
            "--default.action-step-length", f"{self.dt_s}", "--xml-validation", "never",
            *self._ego_command_args(),
        ]

    def _start_episode(self, sim: SumoProcess, t0: float, sensor_rng, *,
                       every_lane: bool = False, followers: bool = False) -> SumoEpisode:
        api, dt = sim.api, self.dt_s
        net = self.net
        self.load_programs(sim)
        if t0 - dt > 0.0:
            sim.call(api.simulationStep, t0 - dt)
        while sim.call(api.simulation.getTime) < t0 - dt - CLOCK_TOL_S:
            sim.call(api.simulationStep)
        clear_start(sim, self.net, self.scenario, every_lane=every_lane, followers=followers)
        sim.call(api.vehicletype.copy, "DEFAULT_VEHTYPE", EGO_TYPE)
        for fn, val in self._ego_vtype(api):
            sim.call(fn, EGO_TYPE, val)
        sim.call(api.route.add, EGO_ROUTE, list(net.route_edges))
        sim.call(api.vehicle.add, EGO_ID, EGO_ROUTE, EGO_TYPE, "now", "0",
                 f"{net.ego_start_pos_m}", "0")
        sim.call(api.vehicle.setLaneChangeMode, EGO_ID, 0)
        self._prepare_ego(sim)
        sim.call(api.simulationStep)
        if EGO_ID not in sim.call(api.vehicle.getIDList):
            raise _InsertionFailed("SUMO could not insert the ego at the route start")
        n = len(self.scenario.signals)
        self.collisions = 0
        self.junction_false_alarms = 0
        self.ego_collisions = []
        ep = SumoEpisode(sim=sim, t0_sumo_s=float(sim.call(api.simulation.getTime)), n_steps=0,
                         s_m=0.0, v_mps=0.0, a_mps2=0.0, torque_nm=0.0, phases=[Phase.GREEN] * n,
                         ttc_s=[math.inf] * n, ttc_max_s=[math.inf] * n, red_log=[[] for _ in range(n)],
                         sensor_rng=sensor_rng)
        self._read_signals(ep)
        return ep

    def load_programs(self, sim: SumoProcess) -> None:
        """Switch every traffic light to the scenario's program and keep its phases'
        ``(state, min duration, max duration)`` [s] (for :meth:`tls_timing`)."""
        api, actuated = sim.api, self.options.signals == "actuated"
        for links in self.net.tls:
            sim.call(api.trafficlight.setProgram, links.tls_id, sn.PROGRAM_ID)
            logic = next(lg for lg in sim.call(api.trafficlight.getAllProgramLogics, links.tls_id)
                         if lg.programID == sn.PROGRAM_ID)
            self._programs[links.tls_id] = [(ph.state, float(ph.minDur if actuated else ph.duration),
                                             float(ph.maxDur if actuated else ph.duration)) for ph in logic.phases]

    # -- per step -------------------------------------------------------------------------------
    def _t(self, ep: SumoEpisode) -> float:
        return ep.n_steps * self.dt_s

    def _sumo_step(self, ep: SumoEpisode) -> None:
        """One ``simulationStep`` of ``dt_s`` (raises if it took longer than ``max_step_wall_s``)."""
        wall = time.monotonic()
        ep.sim.call(ep.sim.api.simulationStep)
        if time.monotonic() - wall > self.options.max_step_wall_s:
            raise SimulatorError(
                f"a SUMO step took more than max_step_wall_s = {self.options.max_step_wall_s} s"
            )
        ep.n_steps += 1

    def _after_sumo_step(self, ep: SumoEpisode) -> bool:
        """Collisions and signals after a step (the ego's state is already updated); returns
        whether SUMO reported an ego collision."""
        collided = self._ego_collided(ep)
        self._read_signals(ep)
        return collided

    def _finish_step(self, ep: SumoEpisode, crossings: tuple[SignalCrossing, ...],
                     collided: bool, *, start: tuple[float, float, float]) -> tuple[Observation, StepInfo]:
        """The observation and ground truth after a step that began at ``start`` = (t, s, v)."""
        obs, info = self._observe(crossings)
        t0, s0, v0 = start
        info = dataclasses.replace(info, collision=info.collision or collided, t_start_s=t0, s_start_m=s0,
                                   v_start_mps=v0)
        return obs, info

    def _lane_and_pos(self, s_m: float) -> tuple[int, float]:
        i = int(np.searchsorted(self._lane_starts, s_m, side="right")) - 1
        i = min(max(i, 0), len(self._lane_starts) - 1)
        return i, s_m - self._lane_starts[i]

    def _route_position(self, lane_id: str, lane_pos_m: float) -> tuple[int, float] | None:
        """``(route lane index, s)`` of a lane position, or None off the ego's route lanes."""
        idx = self._lane_index.get(lane_id)
        if idx is None:
            return None
        return idx, self.net.route_lanes[idx].s_start_m + lane_pos_m

    def _ego_collided(self, ep: SumoEpisode) -> bool:
        """A SUMO collision involving the ego in this step (see ``junction_false_alarms``)."""
        api, sim = ep.sim.api, ep.sim
        hit = False
        for c in sim.call(api.simulation.getCollisions):
            if EGO_ID not in (c.collider, c.victim):
                self.collisions += 1
                continue
            other = c.victim if c.collider == EGO_ID else c.collider
            if c.type == "junction" and not self._overlaps_on_route(ep, other):
                self.junction_false_alarms += 1
                continue
            self.collisions += 1
            self._log_hit(ep, c, other)
            hit = True
        return hit

    def _log_hit(self, ep: SumoEpisode, c, other: str) -> None:
        """Record an ego collision for the blame count: who hit whom, where.

        ``ego_role`` is SUMO's: ``"collider"`` (the ego's front hit ``other``, e.g. it
        rear-ended its leader) or ``"victim"`` (``other`` hit the ego, e.g. a follower rear-ended
        it); ``type`` is SUMO's collision type (``collision`` on a lane, ``junction``, ...);
        ``same_lane`` whether ``other`` was on the ego's lane sequence.
        """
        api, sim = ep.sim.api, ep.sim
        try:
            other_lane = sim.call(api.vehicle.getLaneID, other)
        except SimulatorError:
            other_lane = ""
        self.ego_collisions.append({
            "t_s": self._t(ep), "s_m": ep.s_m, "v_mps": ep.v_mps,
            "ego_role": "collider" if c.collider == EGO_ID else "victim", "other": other,
            "type": c.type, "other_lane": other_lane,
            "same_lane": other_lane in self._lane_index,
            "ego_phase": [int(p) for p in ep.phases],
        })

    def _overlaps_on_route(self, ep: SumoEpisode, vid: str) -> bool:
        """Whether ``vid``'s body overlaps the ego's (a SUMO junction report is checked).

        SUMO 1.28's junction check reports the vehicle that follows the ego into a junction
        as colliding with it although the two are metres apart, on the same internal lane or
        on the parallel one (campaign seed 2019, run 72: a follower 8 m behind, one lane
        over); such reports are counted in ``junction_false_alarms``. On the ego's lane
        sequence the check is along the route; on any other lane (crossing, merging or
        parallel traffic) it is on the two bodies' rectangles in the plane
        (:func:`~ecoacc.envs.sumo.geometry.bodies_overlap`).
        """
        api, sim = ep.sim.api, ep.sim
        try:
            lane = sim.call(api.vehicle.getLaneID, vid)
            pos = sim.call(api.vehicle.getLanePosition, vid)
            length = sim.call(api.vehicle.getLength, vid)
        except SimulatorError:
            return True  # gone already: trust SUMO
        idx = next((i for i, ls in enumerate(self.net.route_lanes) if ls.lane_id == lane), None)
        if idx is None:
            try:
                bodies = [(*sim.call(api.vehicle.getPosition, v), float(sim.call(api.vehicle.getAngle, v)),
                           float(sim.call(api.vehicle.getLength, v)), float(sim.call(api.vehicle.getWidth, v)))
                          for v in (EGO_ID, vid)]
            except SimulatorError:
                return True
            return bodies_overlap(*bodies)
        front = self.net.route_lanes[idx].s_start_m + pos
        ego_rear = ep.s_m - self.scenario.vehicle.length_m
        return front > ego_rear and front - length < ep.s_m

    def _read_signals(self, ep: SumoEpisode) -> None:
        now = self._t(ep)
        t_sumo = float(ep.sim.call(ep.sim.api.simulation.getTime))
        for i, links in enumerate(self.net.tls):
            ph, remaining, latest = self.tls_timing(ep.sim, links, t_sumo)
            log = ep.red_log[i]
            if ph == Phase.RED and (not log or not math.isnan(log[-1][1])):
                log.append([now, math.nan])
            elif ph != Phase.RED and log and math.isnan(log[-1][1]):
                log[-1][1] = now
            ep.phases[i], ep.ttc_s[i], ep.ttc_max_s[i] = ph, remaining, latest

    def tls_timing(self, sim: SumoProcess, links, t_sumo: float) -> tuple[Phase, float, float]:
        """The ego link's phase at a traffic light, the earliest and latest time to its change [s]."""
        api, tls = sim.api, links.tls_id
        state = sim.call(api.trafficlight.getRedYellowGreenState, tls)
        ph = link_phase(state[links.ego_link])
        k, next_switch = sim.call(api.trafficlight.getPhase, tls), float(sim.call(api.trafficlight.getNextSwitch, tls))
        # the program runs dt ahead; SUMO's clock has a 1 ms resolution
        remaining = round((next_switch - t_sumo + self.dt_s) / SUMO_TIME_RES_S) * SUMO_TIME_RES_S
        prog, latest = self._programs[tls], remaining  # fixed programs: min = max
        if self.options.signals == "actuated":
            # the current phase at its maxDur (begun `spent` ago on next_switch's clock), >= the earliest
            spent = float(sim.call(api.trafficlight.getSpentDuration, tls))
            latest = max(remaining, round((prog[k][2] - spent + self.dt_s) / SUMO_TIME_RES_S) * SUMO_TIME_RES_S)
        for j in range(1, len(prog)):
            st, d_min, d_max = prog[(k + j) % len(prog)]
            if link_phase(st[links.ego_link]) != ph:
                break
            remaining += d_min
            latest += d_max
        return ph, remaining, latest

    def _crossings(self, ep: SumoEpisode, phases_before, t0, s0, v0, ds, v1) -> tuple[SignalCrossing, ...]:
        """Stop lines passed in ``(s0, s0 + ds]``; times at constant acceleration."""
        if ds <= 0.0:
            return ()
        dt = self.dt_s
        lo, hi = np.searchsorted(self._stops, [s0, s0 + ds], side="right")
        out = []
        for i in range(int(lo), int(hi)):
            tau, v_c = crossing_offset_s(self._stops[i] - s0, v0, v1, dt)
            phase = ep.phases[i] if tau >= dt - CLOCK_TOL_S else phases_before[i]
            out.append(SignalCrossing(signal_index=i, t_s=t0 + tau, phase=phase, v_mps=v_c))
        return tuple(out)

    def _observe(self, crossings) -> tuple[Observation, StepInfo]:
        ep = self._ep
        sim = ep.sim
        t = self._t(ep)
        try:
            lead_id, gap, lead_v = sumo_radar.leader(sim, EGO_ID, LEADER_LOOKAHEAD_M, self._ego_min_gap_m()) or (
                None, None, None)
            cut_out = ep.radar_target not in (None, lead_id) and sumo_radar.left_lanes(
                sim, ep.radar_target, self._lane_index)
        except BaseException:
            self._end_episode()
            raise
        radar = self._radar.measure(gap, (lead_v - ep.v_mps) if lead_v is not None else 0.0,
                                    ep.sensor_rng)
        ep.radar_target = lead_id if radar is not None else None
        obs = Observation(
            t_s=t, s_m=ep.s_m, v_mps=ep.v_mps, a_mps2=ep.a_mps2, radar=radar,
            spat=self._spat.receive(self._stops, ep.phases, ep.ttc_s, ep.s_m, t,
                                    ep.ttc_max_s if self.options.signals == "actuated" else None,
                                    queue_length_m=self._queue_lengths_m(ep) if self.scenario.v2i.queue_length
                                    else None),
            done=ep.done,
            radar_cut_out=cut_out,
        )
        info = StepInfo(t_s=t, s_m=ep.s_m, v_mps=ep.v_mps, applied_torque_nm=ep.torque_nm,
                        true_gap_m=gap, lead_v_mps=lead_v, crossings=crossings,
                        collision=gap is not None and gap <= 0.0)
        return obs, info

    def _require_running(self) -> SumoEpisode:
        if self._closed:
            raise SimulatorError(f"{type(self).__name__} is closed; create a new environment")
        if self._ep is None:
            raise SimulatorError("step() before reset(seed) (or after release())")
        if self._ep.done:
            raise SimulatorError("the episode is done (the ego reached the road end); call reset")
        return self._ep

    def _end_episode(self) -> None:
        ep, self._ep = self._ep, None
        if ep is not None:
            ep.sim.close()
