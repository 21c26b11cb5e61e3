"""The SUMO corridor environment: our ego plant driven through SUMO microsimulated traffic.

SUMO simulates the background traffic (Krauss car following, LC2013 lane changes, random
arrivals and turns, see ``tools/make_sumo_network.py``) and the traffic lights (the scenario's
programs, fixed-time or actuated: :mod:`ecoacc.envs.sumo_net`). The ego is *our* plant, as in
:class:`~ecoacc.envs.builtin.BuiltinCorridorEnv`: :class:`~ecoacc.models.vehicle.VehicleModel`
(paper eq. 1-2) with the same torque clamps, first-order actuator lag and model mismatch.

Ego coupling (every step of ``dt_s = scenario.acc.dt_s``)
  1. our plant integrates the torque command: ``s1 = s0 + ds``, ``v1``;
  2. the ego, a SUMO vehicle with speed mode 0 and lane-change mode 0 (SUMO never overrides
     it), gets ``setSpeed(ds / dt)``: with SUMO's Euler update (``x += v dt``) it advances by
     exactly ``ds`` in the step, so SUMO's traffic reacts to the ego's true motion during the
     step (followers brake for it, lane changers cut in in front of it);
  3. after ``simulationStep`` the ego's SUMO position is checked against ``s1``; a drift above
     ``SYNC_TOL_M`` (floating point) is corrected with ``vehicle.moveTo``.
  The observation reports our plant's ``s1``, ``v1``; SUMO's ego speed is the step's mean speed.

Sensors: radar from ``vehicle.getLeader`` on the ego's lane (bumper-to-bumper gap: the ego's
SUMO ``minGap`` is 0; leader speed from ``vehicle.getSpeed``), nothing beyond ``radar_range_m``;
SPaT from the traffic lights: the state of the ego's through link, the time to its next change
from ``trafficlight.getNextSwitch`` plus the durations of the following program phases in which
that link keeps its phase (actuated phases count with ``minDur``: the earliest change).

Time: SUMO first runs ``warmup_s`` without the ego to fill the corridor; environment time 0 is
SUMO time ``warmup_s`` (the programs' offsets are shifted accordingly). Crossings are
interpolated as in the built-in environment, with the true phase of the SUMO signal at the
crossing time (a SUMO state read at time T holds over [T, T + dt)).

Collisions: SUMO checks them (``--collision.action warn``, ``--collision.mingap-factor 0``,
``--collision.check-junctions``) and nothing is teleported (``--time-to-teleport -1``).
``StepInfo.collision`` is true when SUMO reports a collision involving the ego in the step or
the true gap is ``<= 0``; every SUMO collision is counted in :attr:`SumoCorridorEnv.collisions`,
except SUMO's junction reports between the ego and a vehicle on the ego's own lane sequence
that does not overlap it (a SUMO 1.28 artefact: the follower entering a junction the ego is
leaving), which are counted in ``junction_false_alarms`` instead.

GLOSA ego (``SumoOptions(ego="glosa")``, the GLOSA baseline of
:mod:`ecoacc.experiments.glosa`): SUMO drives the ego itself, Krauss car following with the
scenario's speed limit, acceleration limits, ``acc.d_min_m`` as minGap and ``acc.time_gap_s``
as tau, driver imperfection 0, and SUMO's GLOSA device (``--device.glosa.explicit ego``: the
ego only); :meth:`SumoCorridorEnv.advance` steps SUMO and reads the ego back (``step`` raises).
Same network, demand, seed, warm-up, signals, sensors and metrics as the plant mode.

Backends: libsumo (SUMO in this process, fast) or traci (a ``sumo`` subprocess, needs the
``eclipse-sumo`` wheel or ``SUMO_HOME``); ``backend="auto"`` takes libsumo and falls back to
traci when libsumo cannot be imported. **libsumo runs ONE simulation per process**: an
environment holds it from :meth:`reset` until :meth:`release` or :meth:`close`; resetting a
second libsumo environment meanwhile raises :class:`~ecoacc.errors.SimulatorError` (use
``backend="traci"`` for concurrent environments).

Errors: SUMO's recoverable ``TraCIException`` becomes :class:`SimulatorError` (the episode
ends; ``reset`` starts a new one); a ``FatalTraCIError`` (SUMO died) becomes
:class:`SumoFatalError` and the simulation is closed. Every start runs in ``try/finally`` so no
SUMO process outlives its environment; a step slower than ``max_step_wall_s`` raises.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import shutil
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.config.schema import _check_bounds, field
from ecoacc.envs import sumo_net as sn
from ecoacc.envs.base import SignalCrossing, StepInfo, crossing_offset_s
from ecoacc.envs.sensors import DEFAULT_RADAR_RANGE_M, Radar, SpatReceiver
from ecoacc.errors import ConfigError, SimulatorError
from ecoacc.models.observation import Observation
from ecoacc.models.signals import Phase, SignalTimeline
from ecoacc.models.vehicle import VehicleModel

BACKENDS = ("auto", "libsumo", "traci")
EGO_MODES = ("plant", "glosa")
EGO_ID = "ego"
EGO_TYPE = "ego_t"
EGO_ROUTE = "ego_route"
EGO_MAX_SPEED_MPS = 70.0  # [m/s] SUMO vType cap for the ego (never binding)
EGO_DECEL_MPS2 = 9.0  # [m/s^2] SUMO vType decelerations of the ego (speed mode 0: unused)
CLEAR_BEHIND_M = 80.0  # [m] vehicles this far behind the ego's start are removed at reset
CLEAR_AHEAD_M = 15.0  # [m] ... and this far ahead (room to insert a standing ego)
LEADER_LOOKAHEAD_M = 500.0  # [m] the true gap is looked up this far ahead
SYNC_TOL_M = 1e-6  # [m] SUMO ego position vs our plant: larger drifts are corrected
CLOCK_TOL_S = 1e-6  # [s]
SUMO_TIME_RES_S = 1e-3  # [s] SUMO's clock resolution
N_STREAMS = 2  # independent random streams: SUMO seed, sensors
SUMO_SEED_MAX = 2**31 - 1
GLOSA_EMERGENCY_DECEL_MPS2 = 9.0  # [m/s^2] SUMO emergency deceleration of the GLOSA ego
GLOSA_SIGMA = 0.0  # [-] Krauss driver imperfection of the GLOSA ego (an automated car)
INSTALL_HINT = "pip install 'ecoacc[sumo]' (libsumo==1.28.*)"

_PHASE_OF_CHAR = {"G": Phase.GREEN, "g": Phase.GREEN, "y": Phase.YELLOW, "Y": Phase.YELLOW}
_LIBSUMO_LOCK = threading.Lock()
_libsumo_owner: list[int] = []  # id() of the environment holding the process's libsumo


class _InsertionFailed(SimulatorError):
    """The standing ego could not be inserted (reset retries once with a wider clearing)."""


class SumoFatalError(SimulatorError):
    """SUMO itself failed (process died, fatal error); the simulation was closed."""


def _body_corners(x: float, y: float, angle_deg: float, length: float, width: float) -> np.ndarray:
    """Corners of a vehicle body from SUMO's front-bumper centre and heading (degrees
    clockwise from north)."""
    a = math.radians(angle_deg)
    fwd = np.array([math.sin(a), math.cos(a)])
    left = np.array([-fwd[1], fwd[0]])
    front = np.array([x, y])
    rear = front - length * fwd
    h = 0.5 * width * left
    return np.array([front + h, front - h, rear - h, rear + h])


def bodies_overlap(a: tuple[float, float, float, float, float],
                   b: tuple[float, float, float, float, float], tol_m: float = 1e-3) -> bool:
    """Whether two vehicle bodies ``(x, y, angle_deg, length, width)`` (SUMO's front-bumper
    centre and heading) overlap by more than ``tol_m`` [m] (separating-axis test)."""
    ca, cb = _body_corners(*a), _body_corners(*b)
    for corners in (ca, cb):
        for k in range(2):
            edge = corners[k + 1] - corners[k]
            axis = np.array([-edge[1], edge[0]]) / max(float(np.hypot(*edge)), 1e-12)
            pa, pb = ca @ axis, cb @ axis
            if min(pa.max(), pb.max()) - max(pa.min(), pb.min()) <= tol_m:
                return False  # a separating axis
    return True


def _phase(ch: str) -> Phase:
    return _PHASE_OF_CHAR.get(ch, Phase.RED)


@dataclass(frozen=True, kw_only=True)
class SumoOptions:
    """Options of :class:`SumoCorridorEnv` (validated on construction)."""

    signals: str = field("fixed", doc="signal programs: 'fixed' (the scenario's) or 'actuated'")
    backend: str = field("auto", doc="'libsumo' (in process), 'traci' (subprocess) or 'auto'")
    warmup_s: float = field(240.0, doc="SUMO time without the ego before t = 0 [s]", ge=0.0,
                            le=7200.0)
    demand_scale: float = field(1.0, doc="factor on every traffic volume [-]", ge=0.0, le=3.0)
    mass_factor: float = field(1.0, doc="plant mass / scenario mass [-]", gt=0.2, le=5.0)
    drag_factor: float = field(1.0, doc="plant drag / scenario drag [-]", gt=0.0, le=5.0)
    actuator_tau_s: float = field(0.0, doc="first-order actuator lag (0: none) [s]", ge=0.0,
                                  le=5.0)
    radar_range_m: float = field(DEFAULT_RADAR_RANGE_M, doc="radar range [m]", gt=0.0, le=400.0)
    radar_gap_noise_std_m: float = field(0.0, doc="radar gap noise std [m]", ge=0.0, le=10.0)
    radar_speed_noise_std_mps: float = field(0.0, doc="radar speed noise std [m/s]", ge=0.0,
                                             le=5.0)
    spat_range_m: float | None = field(None, doc="V2I range (default: all ahead) [m]", gt=0.0)
    net_file: Path | None = field(None, doc="corridor network (default: the shipped one)")
    route_file: Path | None = field(None, doc="traffic demand (default: the shipped one)")
    max_step_wall_s: float = field(30.0, doc="a SUMO step slower than this raises [s]", gt=0.0)
    ego: str = field("plant", doc="'plant': our VehicleModel driven by step(torque); 'glosa': "
                     "SUMO drives the ego (Krauss + its GLOSA device), advance() steps it")
    glosa_range_m: float = field(300.0, doc="ego='glosa': V2I range of the GLOSA device [m]",
                                 gt=0.0, le=5000.0)
    glosa_min_speed_mps: float = field(5.0, doc="ego='glosa': lowest advised speed when "
                                       "coasting to a red (SUMO's default) [m/s]", ge=0.0,
                                       le=40.0)
    glosa_max_speedfactor: float = field(1.0, doc="ego='glosa': highest speed factor advised "
                                         "to catch a green (1: never above the limit) [-]",
                                         ge=1.0, le=2.0)

    def __post_init__(self) -> None:
        if self.signals not in sn.SIGNAL_MODES:
            raise ConfigError("options.signals", self.signals,
                              "one of " + ", ".join(map(repr, sn.SIGNAL_MODES)))
        if self.ego not in EGO_MODES:
            raise ConfigError("options.ego", self.ego,
                              "one of " + ", ".join(map(repr, EGO_MODES)))
        if self.backend not in BACKENDS:
            raise ConfigError("options.backend", self.backend,
                              "one of " + ", ".join(map(repr, BACKENDS)))
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and any(k in f.metadata for k in ("ge", "gt", "le")):
                _check_bounds(f"options.{f.name}", value, f.metadata)


# -- backends: the only place that imports or starts SUMO ---------------------------------------
class _Sumo:
    """A running SUMO simulation (libsumo module or traci connection) and its cleanup."""

    _labels = itertools.count()

    def __init__(self, backend: str, owner: int, cmd: list[str]) -> None:
        self.backend = backend
        self._owner = owner
        self.api: Any = None
        self._fatal: tuple[type, ...] = ()
        self.recoverable: tuple[type, ...] = ()
        if backend == "libsumo":
            self._start_libsumo(cmd)
        else:
            self._start_traci(cmd)

    @staticmethod
    def resolve(backend: str) -> str:
        if backend != "auto":
            return backend
        try:
            import libsumo  # noqa: F401
        except ImportError:
            return "traci"
        return "libsumo"

    def _start_libsumo(self, cmd: list[str]) -> None:
        try:
            import libsumo
        except ImportError as exc:
            raise SimulatorError(f"libsumo is not installed ({exc}); {INSTALL_HINT}") from None
        with _LIBSUMO_LOCK:
            if _libsumo_owner and _libsumo_owner[0] != self._owner:
                raise SimulatorError(
                    "libsumo runs one simulation per process and another SumoCorridorEnv holds "
                    "it; close() or release() that environment first, or use "
                    "SumoOptions(backend='traci') for concurrent environments"
                )
            _libsumo_owner[:] = [self._owner]
        self._fatal = (libsumo.FatalTraCIError,)
        self.recoverable = (libsumo.TraCIException,)
        try:
            libsumo.start(["sumo", *cmd])
        except Exception as exc:
            self._release_libsumo(libsumo)
            raise SimulatorError(f"SUMO (libsumo) failed to start: {exc}") from None
        self.api = libsumo

    def _start_traci(self, cmd: list[str]) -> None:
        try:
            import traci
        except ImportError as exc:
            raise SimulatorError(f"traci is not installed ({exc}); {INSTALL_HINT}") from None
        binary = _sumo_binary()
        label = f"ecoacc-{next(self._labels)}"
        self._fatal = (traci.FatalTraCIError,)
        self.recoverable = (traci.TraCIException,)
        try:
            traci.start([binary, *cmd], label=label, numRetries=20, stdout=None)
            self.api = traci.getConnection(label)
        except Exception as exc:
            raise SimulatorError(f"SUMO (traci, {binary}) failed to start: {exc}") from None

    def call(self, fn, *args):
        """Run a SUMO call, mapping its errors (recoverable vs fatal)."""
        try:
            return fn(*args)
        except self._fatal as exc:
            self.close()
            raise SumoFatalError(f"SUMO died: {exc}") from None
        except self.recoverable as exc:
            name = getattr(fn, "__name__", fn)
            raise SimulatorError(f"SUMO refused {name}{args}: {exc}") from None

    def close(self) -> None:
        api, self.api = self.api, None
        if api is None:
            return
        try:
            api.close()
        except Exception:  # noqa: BLE001 - closing a dead simulation must not mask the cause
            pass
        finally:
            if self.backend == "libsumo":
                self._release_libsumo(api)

    def _release_libsumo(self, _module: ModuleType) -> None:
        with _LIBSUMO_LOCK:
            if _libsumo_owner and _libsumo_owner[0] == self._owner:
                _libsumo_owner.clear()


def _sumo_binary() -> str:
    try:
        import sumo

        cand = Path(sumo.SUMO_HOME) / "bin" / "sumo"
        if cand.exists():
            return str(cand)
    except ImportError:
        pass
    exe = shutil.which("sumo")
    if exe is None:
        raise SimulatorError(
            "the traci backend needs the 'sumo' binary: pip install 'eclipse-sumo==1.28.*' or put "
            "SUMO on PATH; or use backend='libsumo'"
        )
    return exe


# -- the environment --------------------------------------------------------------------------
@dataclass
class _Episode:
    sim: _Sumo
    t0_sumo_s: float
    n_steps: int
    s_m: float
    v_mps: float
    a_mps2: float
    torque_nm: float
    phases: list[Phase]  # ego-link phase of every signal at the current time
    ttc_s: list[float]
    red_log: list[list[list[float]]]  # per signal: observed [start, end] red intervals
    sensor_rng: np.random.Generator
    lane_index: int = 0  # index into net.route_lanes of the ego's lane
    done: bool = False


class SumoCorridorEnv:
    """The scenario's corridor in SUMO, with our ego plant (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        Its signal positions must match the network's stop lines (within 0.5 m).
    options : SumoOptions, optional
        Signal mode, backend, warm-up, demand, plant mismatch, sensors.
    """

    def __init__(self, scenario: Scenario, *, options: SumoOptions | None = None) -> None:
        self.scenario = scenario
        self.dt_s = scenario.acc.dt_s
        self.options = options if options is not None else SumoOptions()
        opt = self.options
        self.net = sn.load_corridor(opt.net_file)
        sn.check_scenario_fits(self.net, scenario)
        veh = scenario.vehicle
        try:
            plant_cfg = dataclasses.replace(veh, mass_kg=veh.mass_kg * opt.mass_factor,
                                            drag_coef=veh.drag_coef * opt.drag_factor)
        except ConfigError as exc:
            raise ConfigError("options.mass_factor", opt.mass_factor,
                              f"a factor giving a valid plant ({exc})") from None
        self.plant = VehicleModel(plant_cfg)
        self._lag_gain = (1.0 if opt.actuator_tau_s == 0.0
                          else 1.0 - math.exp(-self.dt_s / opt.actuator_tau_s))
        self._radar = Radar(opt.radar_range_m, opt.radar_gap_noise_std_m,
                            opt.radar_speed_noise_std_mps)
        self._spat = SpatReceiver(opt.spat_range_m)
        self._stops = np.array([sg.position_m for sg in scenario.signals])
        self._timelines = tuple(SignalTimeline(sg) for sg in scenario.signals)
        self._lane_starts = np.array([ls.s_start_m for ls in self.net.route_lanes])
        self._lane_index = {ls.lane_id: i for i, ls in enumerate(self.net.route_lanes)}
        # radar gap = SUMO leader distance + the ego's minGap (getLeader measures from it)
        self._ego_min_gap_m = scenario.acc.d_min_m if self.options.ego == "glosa" else 0.0
        self._tmp = Path(tempfile.mkdtemp(prefix="ecoacc-sumo-"))
        self._programs: dict[str, list[tuple[str, float]]] = {}
        self._ep: _Episode | None = None
        self._closed = False
        self.collisions = 0  # SUMO collisions of the current episode (all vehicles)
        self.junction_false_alarms = 0  # SUMO junction reports dismissed (_overlaps_on_route)
        self.start_cleared_every_lane = False  # the last reset needed the start cleared on every lane
        self.ego_collisions: list[dict] = []  # SUMO collisions involving the ego (see _log_hit)
        self.backend = _Sumo.resolve(opt.backend)

    # -- protocol ---------------------------------------------------------------------------
    def reset(self, seed: int) -> Observation:
        """Start SUMO afresh with ``--seed`` from ``seed``, warm up, insert the standing ego."""
        if self._closed:
            raise SimulatorError("SumoCorridorEnv is closed; create a new environment")
        self.release()
        sumo_ss, sensor_ss = np.random.SeedSequence(seed).spawn(N_STREAMS)
        sumo_seed = int(np.random.default_rng(sumo_ss).integers(0, SUMO_SEED_MAX))
        t0 = self.options.warmup_s
        # a vehicle changing into the cleared slot from the next lane can block the insertion:
        # then the same (deterministic) start is redone with the slot cleared on every lane
        for every_lane in (False, True):
            sim = _Sumo(self.backend, id(self), self._command(sumo_seed, t0))
            try:
                self._ep = self._start_episode(sim, t0, np.random.default_rng(sensor_ss),
                                               every_lane=every_lane)
                break
            except _InsertionFailed:
                sim.close()
                self._ep = None
                if every_lane:
                    raise SimulatorError("SUMO could not insert the ego at the route start "
                                         "(even with the start cleared on every lane)") from None
            except BaseException:
                sim.close()
                self._ep = None
                raise
        self.start_cleared_every_lane = every_lane
        obs, _ = self._observe(())
        return obs

    def step(self, torque_nm: float) -> tuple[Observation, StepInfo]:
        """Apply the wheel torque ``torque_nm`` [N*m] for ``dt_s`` (plant, then SUMO)."""
        ep = self._require_running()
        if self.options.ego != "plant":
            raise SimulatorError("SumoOptions(ego='glosa'): SUMO drives the ego; call advance()")
        if not math.isfinite(torque_nm):
            raise ConfigError("torque_nm", torque_nm, "a finite wheel torque [N*m]")
        dt, road, api = self.dt_s, self.scenario.road, ep.sim.api
        t0, s0, v0 = self._t(ep), ep.s_m, ep.v_mps
        lo, hi = float(self.plant.torque_min_nm(v0)), float(self.plant.torque_max_nm(v0))
        cmd = min(max(float(torque_nm), lo), hi)
        ep.torque_nm = min(max(ep.torque_nm + self._lag_gain * (cmd - ep.torque_nm), lo), hi)
        ds, v1, a = self.plant.step(v0, ep.torque_nm, dt, road.grade_rad_at(s0))
        ds, v1 = float(ds), float(v1)
        phases_before = list(ep.phases)
        try:
            ep.sim.call(api.vehicle.setSpeed, EGO_ID, ds / dt)
            wall = time.monotonic()
            ep.sim.call(api.simulationStep)
            if time.monotonic() - wall > self.options.max_step_wall_s:
                raise SimulatorError(
                    f"a SUMO step took more than max_step_wall_s = {self.options.max_step_wall_s} s"
                )
            ep.n_steps += 1
            ep.s_m, ep.v_mps, ep.a_mps2 = s0 + ds, v1, float(a)
            ep.done = ep.s_m >= road.length_m
            self._sync_ego(ep)
            collided = self._ego_collided(ep)
            self._read_signals(ep)
        except BaseException:
            self._end_episode()
            raise
        crossings = self._crossings(ep, phases_before, t0, s0, v0, ds, v1)
        obs, info = self._observe(crossings)
        if collided and not info.collision:
            info = dataclasses.replace(info, collision=True)
        return obs, info

    def advance(self) -> tuple[Observation, StepInfo]:
        """``ego='glosa'``: one SUMO step of ``dt_s`` in which SUMO drives the ego.

        The ego's state is read back from SUMO (Euler: it moved at its new speed ``v1`` over the
        step); ``StepInfo.applied_torque_nm`` is the wheel torque our plant would need for the
        same motion, ``R_w (m a + F_res(v1))`` (paper eq. 1 inverted), with SUMO's acceleration
        ``a = (v1 - v0) / dt``.
        """
        ep = self._require_running()
        if self.options.ego != "glosa":
            raise SimulatorError("advance() needs SumoOptions(ego='glosa'); use step(torque_nm)")
        dt, road, api, sim = self.dt_s, self.scenario.road, ep.sim.api, ep.sim
        t0, s0 = self._t(ep), ep.s_m
        phases_before = list(ep.phases)
        try:
            wall = time.monotonic()
            sim.call(api.simulationStep)
            if time.monotonic() - wall > self.options.max_step_wall_s:
                raise SimulatorError(
                    f"a SUMO step took more than max_step_wall_s = {self.options.max_step_wall_s} s"
                )
            ep.n_steps += 1
            if EGO_ID not in sim.call(api.vehicle.getIDList):
                raise SimulatorError(f"SUMO removed the GLOSA ego at s = {s0:.2f} m")
            lane = sim.call(api.vehicle.getLaneID, EGO_ID)
            idx = self._lane_index.get(lane)
            if idx is None:
                raise SimulatorError(f"the GLOSA ego left the route lanes (on lane {lane!r})")
            s1 = self.net.route_lanes[idx].s_start_m + float(
                sim.call(api.vehicle.getLanePosition, EGO_ID))
            v1 = float(sim.call(api.vehicle.getSpeed, EGO_ID))
            a = (v1 - ep.v_mps) / dt
            ep.torque_nm = float(self.plant.torque_for_accel_nm(a, v1, road.grade_rad_at(s0)))
            ep.s_m, ep.v_mps, ep.a_mps2, ep.lane_index = s1, v1, a, idx
            ep.done = ep.s_m >= road.length_m
            collided = self._ego_collided(ep)
            self._read_signals(ep)
        except BaseException:
            self._end_episode()
            raise
        # SUMO's Euler update: constant speed v1 over the step
        crossings = self._crossings(ep, phases_before, t0, s0, v1, s1 - s0, v1)
        obs, info = self._observe(crossings)
        if collided and not info.collision:
            info = dataclasses.replace(info, collision=True)
        return obs, info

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
    def _command(self, sumo_seed: int, t0_sumo_s: float) -> list[str]:
        opt = self.options
        tls_file = self._tmp / f"signals_{opt.signals}.add.xml"
        # a switch SUMO schedules at time T is applied in the step that *starts* at T, so its
        # state read at T is one step old: the programs run one step ahead, and the state read
        # at T is the one of [T, T + dt) (SUMO traffic sees each change dt early)
        sn.write_signal_programs(self.scenario, self.net, opt.signals, t0_sumo_s - self.dt_s,
                                 tls_file)
        route = opt.route_file or sn.data_dir() / sn.ROUTE_FILE
        return [
            "-n", str(self.net.path), "-r", str(route), "-a", str(tls_file),
            "--step-length", f"{self.dt_s}", "--seed", str(sumo_seed),
            "--scale", f"{opt.demand_scale}",
            "--collision.action", "warn", "--collision.mingap-factor", "0",
            "--collision.check-junctions", "true", "--time-to-teleport", "-1",
            "--no-step-log", "true", "--no-warnings", "true", "--duration-log.disable", "true",
            "--default.action-step-length", f"{self.dt_s}", "--xml-validation", "never",
            *self._glosa_command(),
        ]

    def _glosa_command(self) -> list[str]:
        """The GLOSA device for the ego only (``explicit``: no other vehicle is equipped, and
        the equipment draws use SUMO's own device RNG, so the traffic is the same)."""
        opt = self.options
        if opt.ego != "glosa":
            return []
        return [
            "--device.glosa.explicit", EGO_ID, "--device.glosa.range", f"{opt.glosa_range_m}",
            "--device.glosa.min-speed", f"{opt.glosa_min_speed_mps}",
            "--device.glosa.max-speedfactor", f"{opt.glosa_max_speedfactor}",
        ]

    def _start_episode(self, sim: _Sumo, t0: float, sensor_rng, *, every_lane: bool = False) -> _Episode:
        api, dt = sim.api, self.dt_s
        net = self.net
        for links in net.tls:
            sim.call(api.trafficlight.setProgram, links.tls_id, sn.PROGRAM_ID)
            logic = next(lg for lg in sim.call(api.trafficlight.getAllProgramLogics, links.tls_id)
                         if lg.programID == sn.PROGRAM_ID)
            self._programs[links.tls_id] = [
                (ph.state, float(ph.minDur if self.options.signals == "actuated" else ph.duration))
                for ph in logic.phases
            ]
        if t0 - dt > 0.0:
            sim.call(api.simulationStep, t0 - dt)
        while sim.call(api.simulation.getTime) < t0 - dt - CLOCK_TOL_S:
            sim.call(api.simulationStep)
        self._clear_start(sim, every_lane=every_lane)
        sim.call(api.vehicletype.copy, "DEFAULT_VEHTYPE", EGO_TYPE)
        for fn, val in self._ego_type(api):
            sim.call(fn, EGO_TYPE, val)
        sim.call(api.route.add, EGO_ROUTE, list(net.route_edges))
        sim.call(api.vehicle.add, EGO_ID, EGO_ROUTE, EGO_TYPE, "now", "0",
                 f"{net.ego_start_pos_m}", "0")
        sim.call(api.vehicle.setLaneChangeMode, EGO_ID, 0)
        if self.options.ego == "plant":
            sim.call(api.vehicle.setSpeedMode, EGO_ID, 0)
            sim.call(api.vehicle.setSpeed, EGO_ID, 0.0)
        else:
            sim.call(api.vehicle.setSpeedFactor, EGO_ID, 1.0)
        sim.call(api.simulationStep)
        if EGO_ID not in sim.call(api.vehicle.getIDList):
            raise _InsertionFailed("SUMO could not insert the ego at the route start")
        n = len(self.scenario.signals)
        self.collisions = 0
        self.junction_false_alarms = 0
        self.ego_collisions = []
        ep = _Episode(sim=sim, t0_sumo_s=float(sim.call(api.simulation.getTime)), n_steps=0,
                      s_m=0.0, v_mps=0.0, a_mps2=0.0, torque_nm=0.0, phases=[Phase.GREEN] * n,
                      ttc_s=[math.inf] * n, red_log=[[] for _ in range(n)],
                      sensor_rng=sensor_rng)
        self._read_signals(ep)
        return ep

    def _ego_type(self, api) -> list[tuple[Any, float]]:
        """The ego's vType: a passive shell for our plant, or SUMO's driver in GLOSA mode
        (Krauss with the scenario's speed limit, acceleration limits, d_min and time gap)."""
        veh, acc = self.scenario.vehicle, self.scenario.acc
        if self.options.ego == "plant":
            return [(api.vehicletype.setLength, veh.length_m),
                    (api.vehicletype.setMinGap, 0.0),
                    (api.vehicletype.setMaxSpeed, EGO_MAX_SPEED_MPS),
                    (api.vehicletype.setDecel, EGO_DECEL_MPS2),
                    (api.vehicletype.setEmergencyDecel, EGO_DECEL_MPS2)]
        return [(api.vehicletype.setLength, veh.length_m),
                (api.vehicletype.setMinGap, acc.d_min_m),
                (api.vehicletype.setMaxSpeed, self.scenario.road.speed_limit_mps),
                (api.vehicletype.setAccel, veh.accel_max_mps2),
                (api.vehicletype.setDecel, -veh.accel_min_mps2),
                (api.vehicletype.setEmergencyDecel, GLOSA_EMERGENCY_DECEL_MPS2),
                (api.vehicletype.setImperfection, GLOSA_SIGMA),
                (api.vehicletype.setTau, acc.time_gap_s)]

    def _clear_start(self, sim: _Sumo, *, every_lane: bool = False) -> None:
        """Remove the vehicles where the standing ego is inserted (deterministic): on the ego's
        lane, or with ``every_lane`` on every lane of the first edge (no lane changer can then
        move into the slot during the insertion step)."""
        api = sim.api
        start = self.net.ego_start_pos_m
        first_lane = self.net.route_lanes[0].lane_id
        lanes = [first_lane]
        if every_lane:
            edge = sim.call(api.lane.getEdgeID, first_lane)
            lanes = [f"{edge}_{k}" for k in range(int(sim.call(api.edge.getLaneNumber, edge)))]
        ahead = CLEAR_AHEAD_M + self.scenario.vehicle.length_m
        for lane in lanes:
            for vid in sim.call(api.lane.getLastStepVehicleIDs, lane):
                pos = sim.call(api.vehicle.getLanePosition, vid)
                if start - CLEAR_BEHIND_M <= pos <= start + ahead:
                    sim.call(api.vehicle.remove, vid)

    # -- per step -------------------------------------------------------------------------------
    def _t(self, ep: _Episode) -> float:
        return ep.n_steps * self.dt_s

    def _lane_and_pos(self, s_m: float) -> tuple[int, float]:
        i = int(np.searchsorted(self._lane_starts, s_m, side="right")) - 1
        i = min(max(i, 0), len(self._lane_starts) - 1)
        return i, s_m - self._lane_starts[i]

    def _sync_ego(self, ep: _Episode) -> None:
        api, sim = ep.sim.api, ep.sim
        lane_id = sim.call(api.vehicle.getLaneID, EGO_ID)
        pos = sim.call(api.vehicle.getLanePosition, EGO_ID)
        i, want_pos = self._lane_and_pos(ep.s_m)
        want_lane = self.net.route_lanes[i]
        if lane_id == want_lane.lane_id and abs(pos - want_pos) <= SYNC_TOL_M:
            ep.lane_index = i
            return
        if ep.s_m > want_lane.s_start_m + want_lane.length_m:  # past the network end
            raise SimulatorError(f"the ego left the SUMO network at s = {ep.s_m:.2f} m")
        sim.call(api.vehicle.moveTo, EGO_ID, want_lane.lane_id, want_pos)
        ep.lane_index = i

    def _ego_collided(self, ep: _Episode) -> bool:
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

    def _log_hit(self, ep: _Episode, c, other: str) -> None:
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

    def _overlaps_on_route(self, ep: _Episode, vid: str) -> bool:
        """Whether ``vid``'s body overlaps the ego's (a SUMO junction report is checked).

        SUMO 1.28's junction check reports the vehicle that follows the ego into a junction
        as colliding with it although the two are metres apart, on the same internal lane or
        on the parallel one (campaign seed 2019, run 72: a follower 8 m behind, one lane
        over); such reports are counted in ``junction_false_alarms``. On the ego's lane
        sequence the check is along the route; on any other lane (crossing, merging or
        parallel traffic) it is on the two bodies' rectangles in the plane
        (:func:`bodies_overlap`).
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

    def _read_signals(self, ep: _Episode) -> None:
        api, sim = ep.sim.api, ep.sim
        now = self._t(ep)
        t_sumo = float(sim.call(api.simulation.getTime))
        for i, links in enumerate(self.net.tls):
            state = sim.call(api.trafficlight.getRedYellowGreenState, links.tls_id)
            ph = _phase(state[links.ego_link])
            k = sim.call(api.trafficlight.getPhase, links.tls_id)
            next_switch = float(sim.call(api.trafficlight.getNextSwitch, links.tls_id))
            # the program runs dt ahead; SUMO's clock has a 1 ms resolution
            remaining = next_switch - t_sumo + self.dt_s
            remaining = round(remaining / SUMO_TIME_RES_S) * SUMO_TIME_RES_S
            prog = self._programs[links.tls_id]
            for j in range(1, len(prog)):
                st, dur = prog[(k + j) % len(prog)]
                if _phase(st[links.ego_link]) != ph:
                    break
                remaining += dur
            log = ep.red_log[i]
            if ph == Phase.RED and (not log or not math.isnan(log[-1][1])):
                log.append([now, math.nan])
            elif ph != Phase.RED and log and math.isnan(log[-1][1]):
                log[-1][1] = now
            ep.phases[i] = ph
            ep.ttc_s[i] = remaining

    def _crossings(self, ep, phases_before, t0, s0, v0, ds, v1) -> tuple[SignalCrossing, ...]:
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
        api, sim = ep.sim.api, ep.sim
        t = self._t(ep)
        gap = lead_v = None
        try:
            lead = sim.call(api.vehicle.getLeader, EGO_ID, LEADER_LOOKAHEAD_M)
            if lead and lead[0]:
                gap = float(lead[1]) + self._ego_min_gap_m
                lead_v = float(sim.call(api.vehicle.getSpeed, lead[0]))
        except BaseException:
            self._end_episode()
            raise
        radar = self._radar.measure(gap, (lead_v - ep.v_mps) if lead_v is not None else 0.0,
                                    ep.sensor_rng)
        obs = Observation(
            t_s=t, s_m=ep.s_m, v_mps=ep.v_mps, a_mps2=ep.a_mps2, radar=radar,
            spat=self._spat.receive(self._stops, ep.phases, ep.ttc_s, ep.s_m, t),
            done=ep.done,
        )
        info = StepInfo(t_s=t, s_m=ep.s_m, v_mps=ep.v_mps, applied_torque_nm=ep.torque_nm,
                        true_gap_m=gap, lead_v_mps=lead_v, crossings=crossings,
                        collision=gap is not None and gap <= 0.0)
        return obs, info

    def _require_running(self) -> _Episode:
        if self._closed:
            raise SimulatorError("SumoCorridorEnv is closed; create a new environment")
        if self._ep is None:
            raise SimulatorError("step() before reset(seed) (or after release())")
        if self._ep.done:
            raise SimulatorError("the episode is done (the ego reached the road end); call reset")
        return self._ep

    def _end_episode(self) -> None:
        ep, self._ep = self._ep, None
        if ep is not None:
            ep.sim.close()


# -- signal logs for the historical data (no ego) ---------------------------------------------
HISTORY_STEP_S = 0.5  # [s] default SUMO step of the history runs (no ego to couple)
_EVENT_OF_CHAR = {Phase.GREEN: 1, Phase.YELLOW: 8}  # ATSPM begin green / begin yellow
EVENT_BEGIN_RED_CLEARANCE = 10
EVENT_END_RED_CLEARANCE = 11
EVENT_DETECTOR_OFF = 81
EVENT_DETECTOR_ON = 82


def record_signal_events(
    scenario: Scenario,
    duration_s: float,
    seed: int,
    *,
    signals: str = "actuated",
    step_s: float = HISTORY_STEP_S,
    demand_scale: float = 1.0,
    progress=None,
) -> tuple[list[tuple[float, int, int]], ...]:
    """Run SUMO without the ego and record each intersection's controller events.

    Returns, per signal, ``(t_s, event_code, parameter)`` rows in time order with ATSPM codes
    (see :mod:`ecoacc.history.atspm`): phase events 1/8/10/11 for NEMA phase 2 (eastbound main
    road, the ego's direction) and 4 (side street), and detector events 82 (on) / 81 (off) of
    the stop-bar loops of the two eastbound lanes (channels 1 = right lane, 2 = left lane) at
    their interpolated entry/exit times. ``t_s`` is SUMO time; a change is stamped at the start
    of the step in which SUMO applies it.
    """
    if duration_s <= 0.0:
        raise ConfigError("duration_s", duration_s, "a duration > 0 [s]")
    if signals not in sn.SIGNAL_MODES:
        raise ConfigError("signals", signals, "one of " + ", ".join(map(repr, sn.SIGNAL_MODES)))
    net = sn.load_corridor()
    sn.check_scenario_fits(net, scenario)
    tmp = Path(tempfile.mkdtemp(prefix="ecoacc-history-"))
    try:
        tls_file, det_file = tmp / "signals.add.xml", tmp / "detectors.add.xml"
        sn.write_signal_programs(scenario, net, signals, 0.0, tls_file)
        det_ids = sn.write_stop_bar_detectors(net, det_file)
        cmd = [
            "-n", str(net.path), "-r", str(sn.data_dir() / sn.ROUTE_FILE),
            "-a", f"{tls_file},{det_file}", "--step-length", f"{step_s}", "--seed", str(seed),
            "--scale", f"{demand_scale}", "--time-to-teleport", "-1",
            "--collision.action", "warn", "--no-step-log", "true", "--no-warnings", "true",
            "--duration-log.disable", "true", "--xml-validation", "never",
        ]
        owner = object()
        sim = _Sumo(_Sumo.resolve("auto"), id(owner), cmd)
        try:
            return _record(sim, net, det_ids, duration_s, step_s, progress)
        finally:
            sim.close()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _record(sim: _Sumo, net: sn.CorridorNet, det_ids, duration_s, step_s, progress):
    api = sim.api
    n = len(net.tls)
    logs: list[list[tuple[float, int, int]]] = [[] for _ in range(n)]
    side_link = [links.side[0] for links in net.tls]
    prev: list[dict[int, Phase]] = [{} for _ in range(n)]
    on: dict[str, set[str]] = {d: set() for d in det_ids}  # vehicles on the loop
    left: dict[str, set[str]] = {d: set() for d in det_ids}  # ... and those that just left
    n_steps = int(round(duration_s / step_s))
    for k in range(n_steps):
        sim.call(api.simulationStep)
        t_read = float(sim.call(api.simulation.getTime))
        t_switch = round(t_read - step_s, 3)
        for i, links in enumerate(net.tls):
            state = sim.call(api.trafficlight.getRedYellowGreenState, links.tls_id)
            for nema, other, idx in ((sn.NEMA_MAIN_PHASE, sn.NEMA_SIDE_PHASE, links.ego_link),
                                     (sn.NEMA_SIDE_PHASE, sn.NEMA_MAIN_PHASE, side_link[i])):
                ph = _phase(state[idx])
                old = prev[i].get(nema)
                if old == ph:
                    continue
                prev[i][nema] = ph
                if old is None:
                    continue  # the first state is not a change
                if ph == Phase.GREEN:
                    logs[i].append((t_switch, EVENT_END_RED_CLEARANCE, other))
                if ph in _EVENT_OF_CHAR:
                    logs[i].append((t_switch, _EVENT_OF_CHAR[ph], nema))
                elif old == Phase.YELLOW:
                    logs[i].append((t_switch, EVENT_BEGIN_RED_CLEARANCE, nema))
        for det in det_ids:
            junction = int(det[1:].split("_")[0])
            channel = int(det.split("_")[1]) + 1
            seen = set()
            for vid, _len, t_in, t_out, _type in sim.call(api.inductionloop.getVehicleData, det):
                seen.add(vid)
                if vid in left[det]:
                    continue
                if vid not in on[det] and t_in >= 0.0:
                    on[det].add(vid)
                    logs[junction - 1].append((round(t_in, 3), EVENT_DETECTOR_ON, channel))
                if t_out >= 0.0 and vid in on[det]:
                    on[det].discard(vid)
                    left[det].add(vid)
                    logs[junction - 1].append((round(t_out, 3), EVENT_DETECTOR_OFF, channel))
            left[det] &= seen  # a vehicle is reported for a step after it left at most
        if progress is not None and k % 1000 == 0:
            progress(k * step_s, duration_s)
    return tuple(sorted(rows, key=lambda r: (r[0], r[1] != EVENT_DETECTOR_OFF)) for rows in logs)
