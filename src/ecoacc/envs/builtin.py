"""The built-in corridor environment: one lane, the scenario's signals, enhanced-IDM traffic.

Ego plant: :class:`~ecoacc.envs.plant.EgoPlant` (paper eq. 1-2 with model mismatch, torque
clamps and actuator lag), the same as in SUMO. Positions are the ego's *front bumper*.

Signals: each signal's timeline is realised once per episode with
:meth:`SignalTimeline.sample` (adaptive signals draw a red extension per cycle; fixed-time ones
are deterministic). Traffic (:mod:`ecoacc.envs.traffic`) obeys the same true timelines.

Conventions (documented behaviour)
----------------------------------
- Collisions: when the true gap to the vehicle ahead is ``<= 0`` at the end of a step,
  ``StepInfo.collision`` is true and the observation still shows that vehicle; the colliding
  vehicle is then removed from the road before the next step (the ego is never moved).
  Detection is swept, not sampled: the vehicle that was ahead of the ego at the start of a
  step is checked at its end, so an ego that moved farther than gap + vehicle length in one
  step (a car cutting in just ahead at 30 m/s) has hit it, and the gap shown is negative.
- Stepping before :meth:`reset`, after ``obs.done`` or after :meth:`close` raises
  :class:`~ecoacc.errors.SimulatorError`.
- ``traffic="none"``: no other vehicles at all, scripted events included.
- Randomness: ``numpy.random.SeedSequence(seed)`` is split into independent streams for the
  signals, the traffic, the sensors and the scripted/random cut-ins, so an episode is fully
  determined by (scenario, options, seed), and the signal realisation does not depend on the
  traffic mode.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ecoacc.choices import BUILTIN_TRAFFIC_MODES
from ecoacc.config.scenario import Scenario, TrafficEvent
from ecoacc.config.schema import check_field_bounds, field
from ecoacc.envs.base import SignalCrossing, StepInfo, SurroundingVehicles, crossing_offset_s
from ecoacc.envs.plant import EgoPlant, PlantOptions
from ecoacc.envs.sensors import DEFAULT_RADAR_RANGE_M, Radar, SpatReceiver
from ecoacc.envs.traffic import CorridorTraffic
from ecoacc.errors import ConfigError, SimulatorError
from ecoacc.models.actuated import ActuatedTimeline
from ecoacc.models.observation import Observation
from ecoacc.models.signals import Phase, SignalTimeline
from ecoacc.units import M_PER_KM

MIN_SIGNAL_HORIZON_S = 1200.0  # [s] signal timelines are realised at least this far ahead
SIGNAL_HORIZON_FACTOR = 3.0  # [-] ... and at least this many times eco.max_travel_time_s
CUT_IN_GAP_MIN_M = 8.0  # [m] random cut-ins appear this far ahead of the ego at least
CUT_IN_GAP_MAX_M = 25.0  # [m] ... and at most
CUT_IN_MIN_EGO_SPEED_MPS = 3.0  # [m/s] no random cut-ins into a standing queue
CUT_IN_SPEED_SPREAD = 0.1  # [-] random cut-in speed = ego speed x U(1 - spread, 1 + spread)
N_STREAMS = 4  # independent random streams: signals, traffic, sensors, cut-ins
CLOCK_EPS_S = 1e-9  # [s] a phase is recomputed this close to its change time (float safety)


@dataclass(frozen=True, kw_only=True)
class EnvOptions(PlantOptions):
    """Options of :class:`BuiltinCorridorEnv` (validated on construction); the plant's are
    :class:`~ecoacc.envs.plant.PlantOptions`'."""

    initial_s_m: float = field(0.0, doc="ego front-bumper position at reset [m]", ge=0.0)
    initial_v_mps: float = field(0.0, doc="ego speed at reset [m/s]", ge=0.0, le=70.0)
    initial_t_s: float = field(0.0, doc="simulation time at reset [s]")
    density_veh_per_km: float | None = field(
        None, doc="initial traffic density (default: scenario.traffic) [veh/km]", ge=0.0, le=150.0
    )
    events: tuple[TrafficEvent, ...] = field(
        (), doc="scripted events, in addition to scenario.traffic.events"
    )
    radar_range_m: float = field(DEFAULT_RADAR_RANGE_M, doc="radar range [m]", gt=0.0, le=1000.0)
    radar_gap_noise_std_m: float = field(0.0, doc="std of the radar gap noise [m]", ge=0.0, le=10.0)
    radar_speed_noise_std_mps: float = field(
        0.0, doc="std of the radar relative-speed noise [m/s]", ge=0.0, le=5.0
    )
    spat_range_m: float | None = field(
        None, doc="V2I range (default: the scenario's v2i.range_m) [m]", gt=0.0
    )
    signal_horizon_s: float | None = field(
        None,
        doc="signals realised this long after initial_t_s (default max(1200, 3 t_f)) [s]",
        gt=0.0,
    )

    def __post_init__(self) -> None:
        check_field_bounds(self, "options.")
        for i, ev in enumerate(self.events):
            if not isinstance(ev, TrafficEvent):
                raise ConfigError(f"options.events[{i}]", ev, "a TrafficEvent")


class _SignalClock:
    """Phase and time to change of every signal, recomputed only when a phase changes."""

    def __init__(self, timelines: tuple[SignalTimeline | ActuatedTimeline, ...]) -> None:
        self.timelines = timelines
        self._actuated = [i for i, tl in enumerate(timelines) if isinstance(tl, ActuatedTimeline)]
        n = len(timelines)
        self.phases: list[Phase] = [Phase.GREEN] * n
        self.phase_ints = np.zeros(n, dtype=int)
        self._change_t = np.full(n, -np.inf)
        self._t = math.nan

    def at(self, t_s: float) -> _SignalClock:
        """Bring the state to time ``t_s`` (returns self)."""
        if t_s != self._t:
            for i in np.flatnonzero(t_s >= self._change_t - CLOCK_EPS_S):
                tl = self.timelines[i]
                self.phases[i] = tl.phase_at(t_s)
                self.phase_ints[i] = int(self.phases[i])
                self._change_t[i] = t_s + tl.time_to_change_s(t_s)
            self._t = t_s
        return self

    def time_to_change_s(self) -> np.ndarray:
        return self._change_t - self._t

    def spat_timing(self) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """``(min, max, likely)`` times to change that the signals broadcast now; ``max`` and
        ``likely`` None when every signal is exact (fixed-time, or adaptive with its drawn
        extensions known to the controller)."""
        ttc = self.time_to_change_s()
        if not self._actuated:
            return ttc, None, None
        lo, hi, likely = ttc.copy(), ttc.copy(), ttc.copy()
        for i in self._actuated:
            lo[i], hi[i], likely[i] = self.timelines[i].spat_timing(self._t)
        return lo, hi, likely


@dataclass
class _Episode:
    """Mutable state of one episode (private to the environment)."""

    t0_s: float
    n_steps: int
    s_m: float
    v_mps: float
    a_mps2: float
    torque_nm: float
    timelines: tuple[SignalTimeline | ActuatedTimeline, ...]
    clock: _SignalClock
    traffic: CorridorTraffic | None
    sensor_rng: np.random.Generator
    cut_in_rng: np.random.Generator
    pending_events: list[TrafficEvent]
    dt_s: float
    remove_id: int | None = None  # the vehicle that collided with the ego, removed next step
    radar_target: int | None = None  # id of the vehicle the radar tracked at the last step
    done: bool = False

    @property
    def t_s(self) -> float:
        return self.t0_s + self.n_steps * self.dt_s


class BuiltinCorridorEnv:
    """Single-lane corridor with the scenario's signals and built-in traffic.

    Parameters
    ----------
    scenario : Scenario
        Road, signals, vehicle, ACC period (``acc.dt_s`` is the step) and traffic settings.
    traffic : {"builtin", "none"}
        Enhanced-IDM traffic ahead of the ego, or an empty road.
    options : EnvOptions, optional
        Plant mismatch, actuator lag, initial state, density, events, sensor settings.
    """

    def __init__(
        self, scenario: Scenario, *, traffic: str = "builtin", options: EnvOptions | None = None
    ) -> None:
        if traffic not in BUILTIN_TRAFFIC_MODES:
            raise ConfigError("traffic", traffic, "one of " + ", ".join(map(repr, BUILTIN_TRAFFIC_MODES)))
        self.scenario = scenario
        self.dt_s = scenario.acc.dt_s
        self.traffic_mode = traffic
        self.options = options if options is not None else EnvOptions()
        opt = self.options
        if opt.initial_s_m >= scenario.road.length_m:
            raise ConfigError(
                "options.initial_s_m",
                opt.initial_s_m,
                f"a position < road.length_m ({scenario.road.length_m})",
            )
        self.plant = EgoPlant(scenario.vehicle, opt, self.dt_s)
        self._radar = Radar(
            opt.radar_range_m, opt.radar_gap_noise_std_m, opt.radar_speed_noise_std_mps
        )
        self._spat = SpatReceiver(opt.spat_range_m if opt.spat_range_m is not None else scenario.v2i.range_m)
        self._stops = np.array([sig.position_m for sig in scenario.signals])
        self._events = (*scenario.traffic.events, *opt.events) if traffic == "builtin" else ()
        self._ep: _Episode | None = None
        self._closed = False

    # -- protocol ---------------------------------------------------------------------------
    def reset(self, seed: int) -> Observation:
        """Start an episode: ego at ``initial_s_m`` / ``initial_v_mps`` / ``initial_t_s``."""
        if self._closed:
            raise SimulatorError("BuiltinCorridorEnv is closed; create a new environment")
        sc, opt = self.scenario, self.options
        sig_ss, traffic_ss, sensor_ss, cut_ss = np.random.SeedSequence(seed).spawn(N_STREAMS)
        horizon = opt.signal_horizon_s or max(
            MIN_SIGNAL_HORIZON_S, SIGNAL_HORIZON_FACTOR * sc.eco.max_travel_time_s
        )
        sig_rng = np.random.default_rng(sig_ss)
        t0 = opt.initial_t_s
        timelines = tuple(
            ActuatedTimeline.sample(cfg, sig_rng, t0, t0 + horizon) if cfg.control != "fixed"
            else SignalTimeline.sample(cfg, sig_rng, t0 + horizon)
            for cfg in sc.signals)
        clock = _SignalClock(timelines)
        traffic = None
        if self.traffic_mode == "builtin":
            traffic = CorridorTraffic(
                sc.traffic, self._stops, sc.road.length_m, np.random.default_rng(traffic_ss)
            )
            density = (
                sc.traffic.density_veh_per_km
                if opt.density_veh_per_km is None
                else opt.density_veh_per_km
            )
            traffic.populate(opt.initial_s_m, sc.road.length_m, density, clock.at(t0).phase_ints)
        v0 = opt.initial_v_mps
        grade = sc.road.grade_rad_at(opt.initial_s_m)
        torque0 = self.plant.initial_torque_nm(v0, grade)
        self._ep = _Episode(
            t0_s=t0,
            n_steps=0,
            s_m=opt.initial_s_m,
            v_mps=v0,
            a_mps2=0.0,
            torque_nm=torque0,
            timelines=timelines,
            clock=clock,
            traffic=traffic,
            sensor_rng=np.random.default_rng(sensor_ss),
            cut_in_rng=np.random.default_rng(cut_ss),
            pending_events=list(self._events),
            dt_s=self.dt_s,
        )
        self._apply_due_events()
        obs, _ = self._observe(())
        return obs

    def step(self, torque_nm: float) -> tuple[Observation, StepInfo]:
        """Apply the wheel-torque command ``torque_nm`` [N*m] for ``dt_s``."""
        ep = self._require_running()
        if not math.isfinite(torque_nm):
            raise ConfigError("torque_nm", torque_nm, "a finite wheel torque [N*m]")
        if ep.remove_id is not None and ep.traffic is not None:
            ep.traffic.remove_ids([ep.remove_id])
            ep.remove_id = None
        dt, road = self.dt_s, self.scenario.road
        t0, s0, v0 = ep.t_s, ep.s_m, ep.v_mps
        lead0 = ep.traffic.lead_of(s0) if ep.traffic is not None else None
        ep.torque_nm, ds, v1, a = self.plant.step(torque_nm, ep.torque_nm, v0, road.grade_rad_at(s0))
        ep.s_m, ep.v_mps, ep.a_mps2 = s0 + ds, v1, a
        crossings = self._crossings(t0, s0, v0, ds, v1)
        if ep.traffic is not None:
            ep.traffic.step(t0, dt, ep.clock.at(t0).phase_ints, ep.s_m, ep.v_mps)
        ep.n_steps += 1  # time is t0 + n dt: no accumulated rounding
        self._random_cut_in(ds)
        self._apply_due_events()
        ep.done = ep.s_m >= road.length_m
        obs, info = self._observe(crossings, swept_lead_id=lead0[0] if lead0 is not None else None)
        return obs, dataclasses.replace(info, t_start_s=t0, s_start_m=s0, v_start_mps=v0)

    def _receive_spat(self, clock: _SignalClock, ep: _Episode):
        lo, hi, likely = clock.spat_timing()
        return self._spat.receive(self._stops, clock.phases, lo, ep.s_m, ep.t_s,
                                  max_time_to_change_s=hi, likely_time_to_change_s=likely,
                                  queue_length_m=self._queue_lengths_m(ep) if self.scenario.v2i.queue_length else None)

    def _queue_lengths_m(self, ep: _Episode) -> np.ndarray:
        """The queue standing at each stop line, the ego included (``v2i.queue_length``: what a
        roadside unit's detection broadcasts as J2735 ``queueLength``) [m]."""
        from ecoacc.models.queue import standing_queue_lengths_m

        ego_len = self.scenario.vehicle.length_m
        if ep.traffic is None:
            return standing_queue_lengths_m(self._stops, [ep.s_m], [ego_len], [ep.v_mps])
        snap = ep.traffic.snapshot()
        return standing_queue_lengths_m(self._stops, np.append(snap.x_m, ep.s_m),
                                        np.append(snap.length_m, ego_len), np.append(snap.v_mps, ep.v_mps))

    def signal_histories(self) -> tuple | None:
        """The learned history of each actuated signal's controller (``None`` for a fixed or
        adaptive one; ``None`` in all when no signal is actuated), for the planner's live
        forecasts (``ecoacc.models.actuated.learn_actuated_history``: the same controller model
        with actuations of its own seed, never the episode's)."""
        from ecoacc.models.actuated import signal_histories

        return signal_histories(self.scenario.signals)

    def queue_view(self):
        """What the radar shows the planner of the queue at the next stop line
        (``ecoacc.models.queue.QueueView``): its range, and how a standing queue of this
        traffic model clears (:func:`~ecoacc.envs.traffic.discharge_of`, measured once per process
        and model, when the radar first shows a standing queue: a trip without one, such as every
        trip with ``traffic="none"``, never simulates it)."""
        from functools import partial

        from ecoacc.envs.traffic import discharge_of
        from ecoacc.models.queue import QueueView

        return QueueView(self.options.radar_range_m, partial(discharge_of, self.scenario.traffic, self.dt_s))

    def red_windows(self, signal_index: int, t0_s: float, t1_s: float) -> np.ndarray:
        """True red intervals of signal ``signal_index`` overlapping ``[t0_s, t1_s]``, (n, 2)."""
        if self._ep is None:
            raise SimulatorError("red_windows needs an episode: call reset(seed) first")
        if not 0 <= signal_index < len(self._ep.timelines):
            raise ConfigError(
                "signal_index", signal_index, f"an index in [0, {len(self._ep.timelines)})"
            )
        return self._ep.timelines[signal_index].red_windows(t0_s, t1_s)

    def diagnostics(self) -> dict:
        """No simulator counts beyond the ground truth of :class:`StepInfo`."""
        return {}

    def collision_reports(self) -> list[dict]:
        """Collisions are the true gap's (``StepInfo.collision``): nothing more to report."""
        return []

    def surrounding_vehicles(self) -> SurroundingVehicles | None:
        """The traffic on the road (``[0, road.length_m]``) now: ids, front bumpers, speeds
        (``None`` before :meth:`reset`; no vehicles with ``traffic="none"``)."""
        ep = self._ep
        if ep is None:
            return None
        if ep.traffic is None:
            return SurroundingVehicles((), np.zeros(0), np.zeros(0))
        snap = ep.traffic.snapshot()
        on = (snap.x_m >= 0.0) & (snap.x_m - snap.length_m <= self.scenario.road.length_m)
        return SurroundingVehicles(tuple(int(i) for i in snap.vehicle_id[on]), snap.x_m[on], snap.v_mps[on])

    def close(self) -> None:
        """Drop the episode; further reset/step raise :class:`SimulatorError` (idempotent)."""
        self._closed = True
        self._ep = None

    # -- helpers ----------------------------------------------------------------------------
    def _require_running(self) -> _Episode:
        if self._closed:
            raise SimulatorError("BuiltinCorridorEnv is closed; create a new environment")
        if self._ep is None:
            raise SimulatorError("step() before reset(seed)")
        if self._ep.done:
            raise SimulatorError(
                "the episode is done (the ego reached the road end); call reset(seed)"
            )
        return self._ep

    def _crossings(
        self, t0: float, s0: float, v0: float, ds: float, v1: float
    ) -> tuple[SignalCrossing, ...]:
        """Stop lines the front bumper passed in ``(s0, s0 + ds]``, times at constant accel."""
        if ds <= 0.0:
            return ()
        ep, dt = self._ep, self.dt_s
        lo, hi = np.searchsorted(self._stops, [s0, s0 + ds], side="right")
        out = []
        for i in range(int(lo), int(hi)):
            tau, v_c = crossing_offset_s(self._stops[i] - s0, v0, v1, dt)
            t_c = t0 + tau
            out.append(
                SignalCrossing(signal_index=i, t_s=t_c, phase=ep.timelines[i].phase_at(t_c), v_mps=v_c)
            )
        return tuple(out)

    def _insert_ahead(self, gap_m: float, v_mps: float, desired_v_mps: float | None) -> None:
        ep = self._ep
        x = ep.s_m + gap_m + self.scenario.traffic.vehicle_length_m
        vid = ep.traffic.add_vehicle(x, v_mps, desired_v_mps)
        ep.traffic.remove_overlapping(vid)

    def _apply_due_events(self) -> None:
        ep = self._ep
        if ep.traffic is None or not ep.pending_events:
            return
        due = [
            e
            for e in ep.pending_events
            if (e.t_s is not None and ep.t_s >= e.t_s - 1e-9)
            or (e.ego_s_m is not None and ep.s_m >= e.ego_s_m)
        ]
        for ev in due:
            ep.pending_events.remove(ev)
            if ev.kind == "cut_in":
                self._insert_ahead(
                    ev.gap_m, ep.v_mps if ev.speed_mps is None else ev.speed_mps, None
                )
            elif ev.kind == "slow_vehicle":
                self._insert_ahead(ev.gap_m, ev.speed_mps, ev.speed_mps)
            else:  # hard_brake: the vehicle ahead now; nothing happens on an empty road
                lead = ep.traffic.lead_of(ep.s_m)
                if lead is not None:
                    ep.traffic.force_brake(lead[0], ev.decel_mps2, ep.t_s + ev.duration_s)

    def _random_cut_in(self, ds: float) -> None:
        """Random cut-ins at ``cut_in_rate_per_km`` of ego travel (only where they fit)."""
        ep, rate = self._ep, self.scenario.traffic.cut_in_rate_per_km
        if ep.traffic is None or rate <= 0.0 or ep.v_mps < CUT_IN_MIN_EGO_SPEED_MPS:
            return
        if ep.cut_in_rng.random() >= rate * ds / M_PER_KM:
            return
        gap = ep.cut_in_rng.uniform(CUT_IN_GAP_MIN_M, CUT_IN_GAP_MAX_M)
        lead = ep.traffic.lead_of(ep.s_m)
        tc = self.scenario.traffic
        if lead is not None and lead[1] - ep.s_m < gap + tc.vehicle_length_m + tc.min_gap_m:
            return  # no room between the ego and its leader
        speed = ep.v_mps * ep.cut_in_rng.uniform(
            1.0 - CUT_IN_SPEED_SPREAD, 1.0 + CUT_IN_SPEED_SPREAD
        )
        self._insert_ahead(gap, speed, None)

    def _observe(self, crossings: tuple[SignalCrossing, ...],
                 swept_lead_id: int | None = None) -> tuple[Observation, StepInfo]:
        """The observation and ground truth at the end of a step; ``swept_lead_id``: the vehicle
        ahead at the step's start, a collision if the ego's front is now past its rear."""
        ep = self._ep
        clock = ep.clock.at(ep.t_s)
        gap = lead_v = None
        lead = ep.traffic.lead_of(ep.s_m) if ep.traffic is not None else None
        if swept_lead_id is not None and (lead is None or lead[0] != swept_lead_id):
            passed = ep.traffic.vehicle(swept_lead_id)
            if passed is not None and passed[1] <= ep.s_m:
                lead = passed  # tunnelled through it within the step: that is the contact
        collision = False
        if lead is not None:
            gap, lead_v = lead[1] - ep.s_m, lead[2]
            if gap <= 0.0:
                collision = True
                ep.remove_id = lead[0]
        radar = self._radar.measure(
            gap, (lead_v - ep.v_mps) if lead_v is not None else 0.0, ep.sensor_rng
        )
        # the tracked vehicle turned off at a junction: the radar sees it leave the lane
        lead_id = lead[0] if lead is not None else None
        cut_out = (ep.radar_target is not None and lead_id != ep.radar_target and ep.traffic is not None
                   and ep.radar_target in ep.traffic.turned_ids)
        ep.radar_target = lead_id if radar is not None else None
        obs = Observation(
            t_s=ep.t_s,
            s_m=ep.s_m,
            v_mps=ep.v_mps,
            a_mps2=ep.a_mps2,
            radar=radar,
            spat=self._receive_spat(clock, ep),
            done=ep.s_m >= self.scenario.road.length_m,
            radar_cut_out=cut_out,
        )
        info = StepInfo(
            t_s=ep.t_s,
            s_m=ep.s_m,
            v_mps=ep.v_mps,
            applied_torque_nm=ep.torque_nm,
            true_gap_m=gap,
            lead_v_mps=lead_v,
            crossings=crossings,
            collision=collision,
        )
        return obs, info
