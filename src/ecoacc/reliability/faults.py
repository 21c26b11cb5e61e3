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
  with ``radar_dropout_prob`` per step and last ``radar_dropout_s``; a blind radar reports no
  cut-out (``Observation.radar_cut_out``) either.
- **Invalid values**: with ``invalid_value_prob`` per step one sensor value (ego speed, ego
  position, radar gap or relative speed, the next signal's time to change or position) becomes
  NaN, +inf, -inf or negative.

Randomness: a stream of its own, ``SeedSequence([seed, FAULT_STREAM])``, so faults never change
the environment's own random draws and an episode stays fully determined by its seed.

The observation guard that repairs what the controllers receive is part of the control stack
(:mod:`ecoacc.control.guard`), not of this module: the faults are what it is tested against.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.config.schema import check_field_bounds, field, from_mapping, to_mapping
from ecoacc.control.mpc import AccMpc, MpcInputs, MpcResult
from ecoacc.envs.base import Environment, StepInfo, surrounding_vehicles
from ecoacc.errors import ConfigError
from ecoacc.models.observation import Observation, RadarTrack, SpatMessage
from ecoacc.models.signals import Phase

FAULT_STREAM = 0xFA17  # [-] key of the fault random stream in the SeedSequence
MAE_TO_SIGMA = math.sqrt(math.pi / 2.0)  # [-] sigma of a zero-mean normal with E|e| = 1
TIME_EPS_S = 1e-9  # [s] float slack on step times
INVALID_FIELDS = ("v_mps", "s_m", "radar.gap_m", "radar.rel_speed_mps", "spat.time_to_change_s", "spat.position_m")
INVALID_KINDS = ("nan", "inf", "-inf", "negative")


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

    def signal_histories(self) -> tuple | None:
        histories = getattr(self.env, "signal_histories", None)
        return histories() if callable(histories) else None

    def queue_view(self):
        view = getattr(self.env, "queue_view", None)
        return view() if callable(view) else None

    def diagnostics(self) -> dict:
        return self.env.diagnostics()

    def collision_reports(self) -> list[dict]:
        return self.env.collision_reports()

    def surrounding_vehicles(self):
        """The wrapped environment's (faults never touch the other vehicles' truth)."""
        return surrounding_vehicles(self.env)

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
        # a blind radar sees no target leave its lane either: the cut-out is lost with the track
        out = dataclasses.replace(obs, spat=spat, radar=radar,
                                  radar_cut_out=obs.radar_cut_out and not self._radar_blind(obs.t_s))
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
    def _radar_blind(self, t: float) -> bool:
        """A dropout covers time ``t``."""
        return t < self._dropout_until_s - TIME_EPS_S

    def _radar(self, obs: Observation) -> RadarTrack | None:
        f, t = self.faults, obs.t_s
        if f.radar_dropout_prob > 0.0 and self._rng.random() < f.radar_dropout_prob:
            self._dropout_until_s = max(self._dropout_until_s, t + max(f.radar_dropout_s, self.dt_s))
        if self._radar_blind(t):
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
