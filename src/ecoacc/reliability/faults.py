"""Fault models (as wrappers) and the observation guard in front of the ACC.

Faults never touch the simulator or the controller code; they wrap them:

- :class:`FaultyEnv` wraps any :class:`~ecoacc.envs.base.Environment` and corrupts the
  *observations* it returns (ground truth, ``StepInfo``, is passed through untouched, and a
  ground-truth log is kept in :attr:`FaultyEnv.truth` for the metrics);
- :class:`FaultyMpc` is an :class:`~ecoacc.control.mpc.AccMpc` that reports injected solver
  failures on some steps (give it to ``AccController(scenario, mpc=...)``).

Fault models (:class:`FaultSpec`; in the order they act on a message)
--------------------------------------------------------------------
- **Actuated timing deviation** (at the source): the broadcast time to change of a green or a
  red differs from the truth by an error ``e ~ N(0, sigma)`` drawn once per phase instance,
  ``sigma = spat_timing_mae_s * sqrt(pi / 2)`` (so ``E|e| = spat_timing_mae_s``; e.g. 1.1 s for
  the prediction of actuated signals), clipped at 0 (the countdown stops at 0 while the phase
  lasts). Yellow (a fixed clearance interval) is broadcast exactly.
- **Latency** ``spat_latency_s``: the message received at ``t`` describes ``t - latency`` (its
  ``timestamp_s``); it is rebuilt exactly from the per-step messages (the phase at
  ``t - latency`` and its time to change then).
- **Loss** ``spat_loss_prob``: each signal's message is dropped independently per step.
- **Outage**: no SPaT at all during ``[spat_outage_start_s, + spat_outage_s)``.
- **Radar**: Gaussian noise on gap and relative speed; dropouts (``radar = None``) that start
  with ``radar_dropout_prob`` per step and last ``radar_dropout_s``.
- **Invalid values**: with ``invalid_value_prob`` per step one sensor value (ego speed, ego
  position, radar gap or relative speed, the next signal's time to change or position) becomes
  NaN, +inf, -inf or negative.

Randomness: a stream of its own, ``SeedSequence([seed, FAULT_STREAM])``, so faults never change
the environment's own random draws and an episode stays fully determined by its seed.

The observation guard (SPaT freshness, plausibility)
----------------------------------------------------
:class:`ObservationGuard` repairs what a controller receives, with its own memory only (the map
of stop lines comes from the scenario):

- a sensor value that is not finite (or negative where it cannot be) is replaced by the last
  valid one, dead-reckoned, for at most ``sensor_hold_s``; after that it is passed on and the
  ACC's invalid-input fallback (a firm deterministic stop) takes over;
- a radar track that disappears is coasted (lead at its last speed) for ``radar_hold_s``;
- each signal's last valid SPaT message is kept and aged (the signal logic corrects the time to
  change by the message age). **SPaT older than ``spat_max_age_s`` (1 s) means the signal ahead
  is treated as red**, with an unknown end (longer than the MPC horizon), **once it is within
  stopping reach**: while the ego can stop before the line at ``acc.yellow_decel_mps2`` (the
  same deceleration the yellow rule counts on). Closer than that the ego is committed and the
  last (aged) message is passed on. A signal of the map ahead with no message at all is stale.
- a red whose broadcast countdown has run out while the phase is still red (possible with
  actuated timing) is a red with an unknown end, too.

Adapters: :class:`GuardedAccController` (the guard in front of the ACC only; the eco planner
keeps the raw SPaT) needs a closed loop that accepts a prebuilt controller;
:class:`GuardedEnv` (the guard as an environment wrapper) works with any loop, but then the
eco planner's SPaT tracker sees the guard's synthetic reds too.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.config.schema import check_field_bounds, field, from_mapping, to_mapping
from ecoacc.control.controller import AccController, ControlResult
from ecoacc.control.mpc import AccMpc, MpcInputs, MpcResult
from ecoacc.envs.base import Environment, StepInfo
from ecoacc.errors import ConfigError
from ecoacc.models.observation import Observation, RadarTrack, SpatMessage
from ecoacc.models.signals import Phase

FAULT_STREAM = 0xFA17  # [-] key of the fault random stream in the SeedSequence
MAE_TO_SIGMA = math.sqrt(math.pi / 2.0)  # [-] sigma of a zero-mean normal with E|e| = 1
TIME_EPS_S = 1e-9  # [s] float slack on step times
INVALID_FIELDS = ("v_mps", "s_m", "radar.gap_m", "radar.rel_speed_mps", "spat.time_to_change_s", "spat.position_m")
INVALID_KINDS = ("nan", "inf", "-inf", "negative")
SPAT_MAX_AGE_S = 1.0  # [s] SPaT older than this is stale (the signal is treated as red)
SENSOR_HOLD_S = 1.0  # [s] an invalid value is replaced by the last valid one this long
RADAR_HOLD_S = 1.0  # [s] a lost radar track is coasted this long
UNKNOWN_RED_EXTRA_S = 1.0  # [s] a red of unknown end lasts the MPC horizon plus this


@dataclass(frozen=True, kw_only=True)
class FaultSpec:
    """The faults of one episode (all off by default; validated on construction)."""

    spat_latency_s: float = field(0.0, doc="age of every SPaT message on arrival [s]", ge=0.0, le=10.0)
    spat_loss_prob: float = field(0.0, doc="probability that a signal's message is lost, per step [-]", ge=0.0, le=1.0)
    spat_outage_s: float = field(0.0, doc="length of a total SPaT outage [s]", ge=0.0, le=3600.0)
    spat_outage_start_s: float = field(0.0, doc="simulation time the outage starts [s]", ge=0.0)
    spat_timing_mae_s: float = field(
        0.0, doc="mean absolute error of the broadcast green/red time to change (actuated timing) [s]", ge=0.0, le=60.0
    )
    radar_gap_noise_std_m: float = field(0.0, doc="std of added radar gap noise [m]", ge=0.0, le=10.0)
    radar_speed_noise_std_mps: float = field(0.0, doc="std of added radar relative-speed noise [m/s]", ge=0.0, le=5.0)
    radar_dropout_prob: float = field(0.0, doc="probability per step that a radar dropout starts [-]", ge=0.0, le=1.0)
    radar_dropout_s: float = field(0.2, doc="length of a radar dropout [s]", ge=0.0, le=60.0)
    invalid_value_prob: float = field(
        0.0, doc="probability per step that one sensor value is NaN, inf or negative [-]", ge=0.0, le=1.0
    )
    mpc_failure_prob: float = field(0.0, doc="probability that an MPC solve is reported failed [-]", ge=0.0, le=1.0)
    mpc_burst_s: float = field(0.0, doc="length of a burst of consecutive MPC failures [s]", ge=0.0, le=3600.0)
    mpc_burst_start_s: float = field(0.0, doc="simulation time the MPC failure burst starts [s]", ge=0.0)

    def __post_init__(self) -> None:
        check_field_bounds(self)

    @property
    def observation_faults(self) -> bool:
        """True when any fault acts on the observations (a :class:`FaultyEnv` is needed)."""
        return any(
            getattr(self, f.name) > 0.0
            for f in dataclasses.fields(self)
            if not f.name.startswith(("mpc_", "radar_dropout_s", "spat_outage_start"))
        )

    @property
    def mpc_faults(self) -> bool:
        return self.mpc_failure_prob > 0.0 or self.mpc_burst_s > 0.0

    def to_dict(self) -> dict:
        return to_mapping(self)

    @classmethod
    def from_dict(cls, data: dict) -> FaultSpec:
        """Validate a mapping (e.g. from a replay file); :class:`ConfigError` for bad input."""
        return from_mapping(cls, data, "faults")


# -- the faulty environment ------------------------------------------------------------------------
@dataclass(frozen=True)
class TruthRow:
    """Ground truth after one step (for the metrics, never shown to a controller)."""

    t_s: float
    s_m: float
    v_mps: float
    a_mps2: float
    gap_m: float  # NaN: no vehicle ahead
    lead_v_mps: float  # NaN: no vehicle ahead


class FaultyEnv:
    """An :class:`~ecoacc.envs.base.Environment` whose observations carry the faults of ``faults``.

    ``truth`` holds one :class:`TruthRow` per observation (reset included) from the true
    observation and :class:`~ecoacc.envs.base.StepInfo`; ``injected`` counts the faults injected.
    """

    def __init__(self, env: Environment, faults: FaultSpec) -> None:
        if not isinstance(faults, FaultSpec):
            raise ConfigError("faults", faults, "a FaultSpec")
        self.env = env
        self.faults = faults
        self.scenario = env.scenario
        self.dt_s = env.dt_s
        self.truth: list[TruthRow] = []
        self.injected: dict[str, int] = {}
        self._rng = np.random.default_rng(0)
        self._history: list[tuple[float, dict[int, SpatMessage]]] = []
        self._timing_errors: dict[tuple, float] = {}
        self._dropout_until_s = -math.inf

    # -- protocol ------------------------------------------------------------------------------------
    def reset(self, seed: int) -> Observation:
        self._rng = np.random.default_rng(np.random.SeedSequence([int(seed), FAULT_STREAM]))
        self.truth = []
        self.injected = {}
        self._history = []
        self._timing_errors = {}
        self._dropout_until_s = -math.inf
        obs = self.env.reset(seed)
        self._log_truth(obs, None)
        return self._corrupt(obs)

    def step(self, torque_nm: float) -> tuple[Observation, StepInfo]:
        obs, info = self.env.step(torque_nm)
        self._log_truth(obs, info)
        return self._corrupt(obs), info

    def red_windows(self, signal_index: int, t0_s: float, t1_s: float):
        return self.env.red_windows(signal_index, t0_s, t1_s)

    def close(self) -> None:
        self.env.close()

    # -- helpers -------------------------------------------------------------------------------------
    def _count(self, what: str) -> None:
        self.injected[what] = self.injected.get(what, 0) + 1

    def _log_truth(self, obs: Observation, info: StepInfo | None) -> None:
        if info is None:  # reset: the wrapped environment's own observation (exact radar assumed)
            gap = obs.radar.gap_m if obs.radar is not None else math.nan
            lead = obs.radar.lead_speed_mps(obs.v_mps) if obs.radar is not None else math.nan
        else:
            gap = info.true_gap_m if info.true_gap_m is not None else math.nan
            lead = info.lead_v_mps if info.lead_v_mps is not None else math.nan
        self.truth.append(TruthRow(obs.t_s, obs.s_m, obs.v_mps, obs.a_mps2, gap, lead))

    def _corrupt(self, obs: Observation) -> Observation:
        f = self.faults
        spat = self._spat(obs)
        radar = self._radar(obs)
        out = dataclasses.replace(obs, spat=spat, radar=radar)
        if f.invalid_value_prob > 0.0 and self._rng.random() < f.invalid_value_prob:
            out = self._invalid(out)
        return out

    # SPaT ------------------------------------------------------------------------------------------
    def _broadcast(self, msg: SpatMessage) -> SpatMessage:
        """Actuated-timing deviation of the green / red countdown (drawn once per phase)."""
        mae = self.faults.spat_timing_mae_s
        if mae <= 0.0 or msg.phase == Phase.YELLOW or not math.isfinite(msg.time_to_change_s):
            return msg
        key = (msg.signal_index, int(msg.phase), round(msg.timestamp_s + msg.time_to_change_s, 3))
        err = self._timing_errors.get(key)
        if err is None:
            err = float(self._rng.normal(0.0, mae * MAE_TO_SIGMA))
            self._timing_errors[key] = err
            self._count("spat_timing_phases")
        return dataclasses.replace(msg, time_to_change_s=max(msg.time_to_change_s + err, 0.0))

    def _spat(self, obs: Observation) -> tuple[SpatMessage, ...]:
        f, t = self.faults, obs.t_s
        now = {m.signal_index: self._broadcast(m) for m in obs.spat}
        self._history.append((t, now))
        keep_s = f.spat_latency_s + 2.0 * self.dt_s
        while len(self._history) > 2 and self._history[1][0] < t - keep_s:
            self._history.pop(0)
        msgs = self._delayed(t) if f.spat_latency_s > 0.0 else list(now.values())
        msgs = [m for m in msgs if m.position_m > obs.s_m]
        if f.spat_outage_s > 0.0 and f.spat_outage_start_s <= t < f.spat_outage_start_s + f.spat_outage_s:
            if msgs:
                self._count("spat_outage_steps")
            return ()
        if f.spat_loss_prob > 0.0:
            kept = []
            for m in msgs:
                if self._rng.random() < f.spat_loss_prob:
                    self._count("spat_lost")
                else:
                    kept.append(m)
            msgs = kept
        return tuple(msgs)

    def _delayed(self, t_s: float) -> list[SpatMessage]:
        """The messages describing ``t_s - latency``, rebuilt from the per-step messages."""
        t_l = t_s - self.faults.spat_latency_s
        hist = self._history
        k = None
        for i in range(len(hist) - 1, -1, -1):
            if hist[i][0] <= t_l + TIME_EPS_S:
                k = i
                break
        if k is None:
            return []  # nothing broadcast long enough ago
        t_k, msgs_k = hist[k]
        nxt = hist[k + 1] if k + 1 < len(hist) else None
        out = []
        for idx, m in msgs_k.items():
            elapsed = t_l - t_k
            if m.time_to_change_s - elapsed > 0.0 or nxt is None or idx not in nxt[1]:
                out.append(
                    dataclasses.replace(m, time_to_change_s=max(m.time_to_change_s - elapsed, 0.0), timestamp_s=t_l)
                )
            else:  # the phase changed between t_k and t_l: the next step's phase, its time back-dated
                m1 = nxt[1][idx]
                out.append(
                    dataclasses.replace(m1, time_to_change_s=m1.time_to_change_s + (nxt[0] - t_l), timestamp_s=t_l)
                )
        return sorted(out, key=lambda m: m.position_m)

    # radar -----------------------------------------------------------------------------------------
    def _radar(self, obs: Observation) -> RadarTrack | None:
        f, t = self.faults, obs.t_s
        if f.radar_dropout_prob > 0.0 and self._rng.random() < f.radar_dropout_prob:
            self._dropout_until_s = max(self._dropout_until_s, t + max(f.radar_dropout_s, self.dt_s))
        if t < self._dropout_until_s - TIME_EPS_S:
            if obs.radar is not None:
                self._count("radar_dropout_steps")
            return None
        r = obs.radar
        if r is None or (f.radar_gap_noise_std_m <= 0.0 and f.radar_speed_noise_std_mps <= 0.0):
            return r
        return RadarTrack(
            gap_m=r.gap_m + float(self._rng.normal(0.0, f.radar_gap_noise_std_m)),
            rel_speed_mps=r.rel_speed_mps + float(self._rng.normal(0.0, f.radar_speed_noise_std_mps)),
        )

    # invalid values --------------------------------------------------------------------------------
    def _invalid(self, obs: Observation) -> Observation:
        rng = self._rng
        name = INVALID_FIELDS[int(rng.integers(len(INVALID_FIELDS)))]
        kind = INVALID_KINDS[int(rng.integers(len(INVALID_KINDS)))]

        def bad(x: float) -> float:
            return {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}.get(kind, -abs(x) - 1.0)

        if name in ("v_mps", "s_m"):
            self._count(f"invalid_{name}")
            return dataclasses.replace(obs, **{name: bad(getattr(obs, name))})
        if name.startswith("radar."):
            if obs.radar is None:
                return obs
            attr = name.split(".")[1]
            self._count(f"invalid_{name}")
            return dataclasses.replace(
                obs, radar=dataclasses.replace(obs.radar, **{attr: bad(getattr(obs.radar, attr))})
            )
        if not obs.spat:
            return obs
        attr = name.split(".")[1]
        self._count(f"invalid_{name}")
        first = dataclasses.replace(obs.spat[0], **{attr: bad(getattr(obs.spat[0], attr))})
        return dataclasses.replace(obs, spat=(first, *obs.spat[1:]))


# -- injected solver failures -------------------------------------------------------------------------
class FaultyMpc(AccMpc):
    """An :class:`AccMpc` that reports ``status="solver_failed"`` on injected steps.

    Solve attempt ``k`` (counted from the construction; one per ACC step that reaches the MPC)
    fails with probability ``faults.mpc_failure_prob``, and every attempt whose nominal time
    ``t0_s + k dt`` lies in ``[mpc_burst_start_s, + mpc_burst_s)`` fails (a burst). ``reset`` (called
    by the controller after every failure) does not reset the schedule.
    """

    def __init__(self, scenario: Scenario, faults: FaultSpec, *, seed: int, t0_s: float = 0.0, **kwargs) -> None:
        super().__init__(scenario, **kwargs)
        self.faults = faults
        self.dt_s = scenario.acc.dt_s
        self.t0_s = float(t0_s)
        self._rng_fail = np.random.default_rng(np.random.SeedSequence([int(seed), FAULT_STREAM, 1]))
        self.calls = 0
        self.injected = 0

    def solve(self, inp: MpcInputs) -> MpcResult:
        k = self.calls
        self.calls += 1
        f = self.faults
        t = self.t0_s + k * self.dt_s
        fail = f.mpc_failure_prob > 0.0 and self._rng_fail.random() < f.mpc_failure_prob
        fail |= (
            f.mpc_burst_s > 0.0
            and f.mpc_burst_start_s - TIME_EPS_S <= t < f.mpc_burst_start_s + f.mpc_burst_s - TIME_EPS_S
        )
        if fail:
            self.injected += 1
            return MpcResult(success=False, status="solver_failed", message="injected solver failure", solve_time_s=0.0)
        return super().solve(inp)


# -- the observation guard ----------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class GuardOptions:
    """Settings of :class:`ObservationGuard`."""

    spat_max_age_s: float = field(SPAT_MAX_AGE_S, doc="SPaT older than this is stale [s]", gt=0.0, le=60.0)
    sensor_hold_s: float = field(SENSOR_HOLD_S, doc="hold the last valid sensor value this long [s]", ge=0.0, le=60.0)
    radar_hold_s: float = field(RADAR_HOLD_S, doc="coast a lost radar track this long [s]", ge=0.0, le=60.0)

    def __post_init__(self) -> None:
        check_field_bounds(self)


def _ok(x: float, *, nonneg: bool = False) -> bool:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return False
    return math.isfinite(x) and (x >= 0.0 or not nonneg)


class ObservationGuard:
    """Plausibility and freshness filter of the observations given to the ACC (module docstring)."""

    def __init__(self, scenario: Scenario, options: GuardOptions | None = None) -> None:
        self.scenario = scenario
        self.options = options or GuardOptions()
        self.dt_s = scenario.acc.dt_s
        self.positions_m = [sig.position_m for sig in scenario.signals]
        self.unknown_red_s = scenario.acc.horizon_steps * scenario.acc.dt_s + UNKNOWN_RED_EXTRA_S
        self.reach_decel_mps2 = scenario.acc.yellow_decel_mps2
        self.stop_margin_m = scenario.acc.stop_margin_m
        self.reset()

    def reset(self) -> None:
        self._t: float | None = None
        self._v: tuple[float, float] | None = None  # (t of last valid, value)
        self._s: tuple[float, float] | None = None
        self._lead: tuple[float, float, float] | None = None  # (t, lead position, lead speed)
        self._spat: dict[int, SpatMessage] = {}
        self.counts: dict[str, int] = {}

    def _count(self, what: str) -> None:
        self.counts[what] = self.counts.get(what, 0) + 1

    def filter(self, obs: Observation) -> Observation:
        """The observation the ACC should act on."""
        o = self.options
        t = float(obs.t_s) if _ok(obs.t_s) else ((self._t + self.dt_s) if self._t is not None else 0.0)
        self._t = t
        v = obs.v_mps
        if _ok(v, nonneg=True):
            self._v = (t, float(v))
        elif self._v is not None and t - self._v[0] <= o.sensor_hold_s + TIME_EPS_S:
            v = self._v[1]
            self._count("held_v_mps")
        s = obs.s_m
        if _ok(s, nonneg=True):
            self._s = (t, float(s))
        elif self._s is not None and _ok(v, nonneg=True) and t - self._s[0] <= o.sensor_hold_s + TIME_EPS_S:
            s = self._s[1] + float(v) * (t - self._s[0])
            self._count("held_s_m")
        radar = self._radar(obs.radar, t, s, v)
        spat = self._spat_out(obs.spat, t, s, v)
        return dataclasses.replace(obs, t_s=t, v_mps=v, s_m=s, radar=radar, spat=spat)

    def _radar(self, r: RadarTrack | None, t: float, s: float, v: float) -> RadarTrack | None:
        valid_ego = _ok(s) and _ok(v, nonneg=True)
        if r is not None and _ok(r.gap_m, nonneg=True) and _ok(r.rel_speed_mps):
            if valid_ego:
                self._lead = (t, float(s) + r.gap_m, max(float(v) + r.rel_speed_mps, 0.0))
            return r
        if r is not None:
            self._count("invalid_radar")
        if self._lead is None or not valid_ego or t - self._lead[0] > self.options.radar_hold_s + TIME_EPS_S:
            return None if r is None else r  # nothing to coast: pass on (invalid -> ACC fallback)
        t0, x0, vl = self._lead
        self._count("coasted_radar")
        return RadarTrack(gap_m=max(x0 + vl * (t - t0) - float(s), 0.0), rel_speed_mps=vl - float(v))

    def _spat_out(self, msgs: tuple[SpatMessage, ...], t: float, s: float, v: float) -> tuple[SpatMessage, ...]:
        n = len(self.positions_m)
        for m in msgs:
            if (
                isinstance(m.signal_index, int)
                and 0 <= m.signal_index < n
                and _ok(m.position_m, nonneg=True)
                and _ok(m.time_to_change_s, nonneg=True)
                and _ok(m.timestamp_s)
                and m.timestamp_s <= t + TIME_EPS_S
            ):
                old = self._spat.get(m.signal_index)
                if old is None or m.timestamp_s >= old.timestamp_s:
                    self._spat[m.signal_index] = m
            else:
                self._count("invalid_spat")
        if not (_ok(s) and _ok(v, nonneg=True)):
            return tuple(msgs)  # no position to reason with: the ACC's invalid-input fallback acts
        ahead = [i for i, p in enumerate(self.positions_m) if p > s]
        out: list[SpatMessage] = []
        for rank, i in enumerate(ahead):
            m = self._spat.get(i)
            age = t - m.timestamp_s if m is not None else math.inf
            fresh = age <= self.options.spat_max_age_s + TIME_EPS_S
            if rank > 0:
                if fresh:
                    out.append(m)
                continue
            expired_red = m is not None and fresh and m.phase == Phase.RED and m.time_to_change_s - age <= 0.0
            if fresh and not expired_red:
                out.append(m)
                continue
            d = self.positions_m[i] - float(s) - self.stop_margin_m
            reach = d > 0.0 and float(v) ** 2 <= 2.0 * self.reach_decel_mps2 * d
            if expired_red or reach:
                self._count("expired_red" if expired_red else "stale_spat_red")
                out.append(
                    SpatMessage(
                        signal_index=i,
                        position_m=self.positions_m[i],
                        phase=Phase.RED,
                        time_to_change_s=self.unknown_red_s,
                        timestamp_s=t,
                        synthetic=True,
                    )
                )
            elif m is not None:
                self._count("stale_spat_committed")
                out.append(m)
        return tuple(out)


class GuardedAccController(AccController):
    """An :class:`AccController` with an :class:`ObservationGuard` in front of it."""

    def __init__(
        self,
        scenario: Scenario,
        *,
        mpc: AccMpc | None = None,
        realtime: bool = True,
        guard: ObservationGuard | None = None,
    ) -> None:
        self.guard = guard if guard is not None else ObservationGuard(scenario)
        super().__init__(scenario, mpc=mpc, realtime=realtime)

    def reset(self) -> None:
        super().reset()
        self.guard.reset()

    def step(self, obs: Observation, v_ref_mps: np.ndarray) -> ControlResult:
        try:
            obs = self.guard.filter(obs)
        except Exception:  # noqa: BLE001 - the guard must never stop the loop; the ACC checks the raw obs
            pass
        return super().step(obs, v_ref_mps)


class GuardedEnv:
    """An environment whose observations pass through an :class:`ObservationGuard` (see module doc)."""

    def __init__(self, env: Environment, guard: ObservationGuard | None = None) -> None:
        self.env = env
        self.scenario = env.scenario
        self.dt_s = env.dt_s
        self.guard = guard if guard is not None else ObservationGuard(env.scenario)

    def reset(self, seed: int) -> Observation:
        self.guard.reset()
        return self.guard.filter(self.env.reset(seed))

    def step(self, torque_nm: float) -> tuple[Observation, StepInfo]:
        obs, info = self.env.step(torque_nm)
        return self.guard.filter(obs), info

    def red_windows(self, signal_index: int, t0_s: float, t1_s: float):
        return self.env.red_windows(signal_index, t0_s, t1_s)

    def close(self) -> None:
        self.env.close()
