"""The observation guard: the first stage of the control stack, in front of planner and ACC.

Every observation of every controller passes through :class:`ObservationGuard` before the eco
planner or the ACC sees it (:func:`ecoacc.sim.loop.run_episode`), so what a fault campaign
tests is what users run. It repairs what the controllers receive, with its own memory only (the
map of stop lines comes from the scenario):

- a sensor value that is not finite (or negative where it cannot be) is replaced by the last
  valid one, dead-reckoned, for at most ``sensor_hold_s``; after that it is passed on and the
  ACC's invalid-input fallback (a firm deterministic stop) takes over;
- a radar track that disappears is coasted for ``radar_hold_s``: at its last speed, or, if the
  lead was braking, braking on at its estimated deceleration (a smoothed finite difference of
  its speed, ``LEAD_ACCEL_SMOOTHING``) until it stops: a lead lost while it brakes is not
  assumed to drive on. A track lost within ``PHANTOM_TIME_GAP_S`` (or ``PHANTOM_MIN_GAP_M``)
  of the ego is then kept
  for ``radar_phantom_s`` more as a *phantom*: the lead brakes at ``acc.lead_decel_max_mps2``
  (the invariant sets' assumption) to a stop, so that an ego whose radar went blind behind a
  close car slows down instead of accelerating into it (a campaign run accelerated at 2 m/s^2
  into a braking car 10 m ahead); after that the track is dropped. Not so for a lead lost while
  it was moving across an intersection (its rear from ``JUNCTION_BEFORE_M`` before a stop line
  to ``JUNCTION_AFTER_M`` past it, at ``JUNCTION_MIN_SPEED_MPS`` or more): cars leave the lane
  there when they turn, so it is only coasted. A phantom standing in the junction would make
  the ego brake behind the line it had decided to cross (a SUMO campaign run, actuated
  signals: a lead turning off at 6.7 m/s, the ego braking at up to 7 m/s^2 and crossing at
  7.6 m/s just after the red onset). A track the radar *saw* leave the lane
  (``Observation.radar_cut_out``: a lane change, a turn, an exit) is released at once, neither
  coasted nor kept as a phantom: a SUMO run without any fault braked at 5 m/s^2 from 20.7 m/s
  for a phantom of a lead 54 m ahead that had changed lanes 35 m past a stop line;
- each signal's last valid SPaT message is kept and aged (the signal logic corrects the time to
  change by the message age). **SPaT older than ``spat_max_age_s`` (1 s) means the signal ahead
  is treated as red**, with an unknown end (longer than the MPC horizon), **once it is within
  stopping reach**: while the ego can stop before the line at ``acc.yellow_decel_mps2`` (the
  same deceleration the yellow rule counts on), a car standing just before the line included.
  Closer than that the ego is committed and the last (aged) message is passed on. A signal of
  the map ahead with no message at all, from the start of the episode on, is stale.
- a red whose broadcast countdown has run out while the phase is still red (possible with
  actuated timing) is a red with an unknown end, too.

A made-up "treat as red" message is marked ``synthetic``: the ACC obeys it, the planner's SPaT
tracker learns nothing from it. With fresh, valid observations the guard passes them on
unchanged.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ecoacc.config.scenario import Scenario
from ecoacc.config.schema import check_field_bounds, field
from ecoacc.models.observation import Observation, RadarTrack, SpatMessage, finite_value
from ecoacc.models.signals import Phase

SPAT_MAX_AGE_S = 1.0  # [s] SPaT older than this is stale (the signal is treated as red)
SENSOR_HOLD_S = 1.0  # [s] an invalid value is replaced by the last valid one this long
RADAR_HOLD_S = 1.0  # [s] a lost radar track is coasted this long
LEAD_ACCEL_SMOOTHING = 0.3  # [-] weight of a new finite difference in the lead's acceleration estimate
LEAD_SAME_TRACK_M = 3.0  # [m] a fix this far from the prediction is a new vehicle (estimate restarts)
RADAR_PHANTOM_S = 2.0  # [s] a close lost track is kept as a braking phantom this long after the coast
PHANTOM_TIME_GAP_S = 3.0  # [s] ... if it was lost within this time gap (+ d_min) of the ego,
PHANTOM_MIN_GAP_M = 15.0  # [m] ... or this close (a standing ego behind a standing queue)
JUNCTION_BEFORE_M = 5.0  # [m] a lead whose rear is this close before a stop line is entering the junction
JUNCTION_AFTER_M = 30.0  # [m] ... or this far past it is still in it (where it may turn off)
JUNCTION_MIN_SPEED_MPS = 1.0  # [m/s] ... if it moves at least this fast (a standing car turns nowhere)
LEAD_DECEL_BOUND_MPS2 = 8.0  # [m/s^2] the estimate is clipped to [-this, 0] for coasting
UNKNOWN_RED_EXTRA_S = 1.0  # [s] a red of unknown end lasts the MPC horizon plus this
TIME_EPS_S = 1e-9  # [s] float slack on step times


@dataclass(frozen=True, kw_only=True)
class GuardOptions:
    """Settings of :class:`ObservationGuard`."""

    spat_max_age_s: float = field(SPAT_MAX_AGE_S, doc="SPaT older than this is stale [s]", gt=0.0, le=60.0)
    sensor_hold_s: float = field(SENSOR_HOLD_S, doc="hold the last valid sensor value this long [s]", ge=0.0, le=60.0)
    radar_hold_s: float = field(RADAR_HOLD_S, doc="coast a lost radar track this long [s]", ge=0.0, le=60.0)
    radar_phantom_s: float = field(
        RADAR_PHANTOM_S, doc="then keep a close lost track as a braking phantom this long [s]", ge=0.0, le=60.0)

    def __post_init__(self) -> None:
        check_field_bounds(self, "guard.")


def _braking(x_m: float, v_mps: float, a_mps2: float, tau_s: float) -> tuple[float, float]:
    """Position and speed after ``tau_s`` at acceleration ``a_mps2 <= 0``, standing once stopped."""
    if a_mps2 < 0.0:
        tau_s = min(tau_s, v_mps / -a_mps2)
    return x_m + v_mps * tau_s + 0.5 * a_mps2 * tau_s * tau_s, max(v_mps + a_mps2 * tau_s, 0.0)


def _ok(x: float, *, nonneg: bool = False) -> bool:
    return finite_value(x) and (not nonneg or float(x) >= 0.0)


class ObservationGuard:
    """Plausibility and freshness filter of the observations given to the ACC (module docstring)."""

    def __init__(self, scenario: Scenario, options: GuardOptions | None = None) -> None:
        self.options = options or GuardOptions()
        self.dt_s = scenario.acc.dt_s
        self.positions_m = [sig.position_m for sig in scenario.signals]
        self.unknown_red_s = scenario.acc.horizon_steps * scenario.acc.dt_s + UNKNOWN_RED_EXTRA_S
        self.reach_decel_mps2 = scenario.acc.yellow_decel_mps2
        self.lead_decel_max_mps2 = scenario.acc.lead_decel_max_mps2
        self.d_min_m = scenario.acc.d_min_m
        self.reset()

    def reset(self) -> None:
        self._t: float | None = None
        self._v: tuple[float, float] | None = None  # (t of last valid, value)
        self._s: tuple[float, float] | None = None
        self._lead: tuple[float, float, float] | None = None  # (t, lead position, lead speed)
        self._lead_close = False  # the last fix was within PHANTOM_TIME_GAP_S of the ego
        self._lead_accel = 0.0  # [m/s^2] smoothed estimate of the lead's acceleration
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
        radar = self._radar(obs.radar, t, s, v, cut_out=bool(obs.radar_cut_out))
        spat = self._spat_out(obs.spat, t, s, v)
        return dataclasses.replace(obs, t_s=t, v_mps=v, s_m=s, radar=radar, spat=spat)

    def _radar(self, r: RadarTrack | None, t: float, s: float, v: float, *, cut_out: bool = False) -> RadarTrack | None:
        valid_ego = _ok(s) and _ok(v, nonneg=True)
        if r is not None and _ok(r.gap_m, nonneg=True) and _ok(r.rel_speed_mps):
            if valid_ego:
                x, vl = float(s) + r.gap_m, max(float(v) + r.rel_speed_mps, 0.0)
                prev = self._lead
                if prev is not None and 0.0 < t - prev[0] <= 2.0 * self.options.radar_hold_s + TIME_EPS_S and abs(
                        prev[1] + prev[2] * (t - prev[0]) - x) <= LEAD_SAME_TRACK_M:
                    a_new = (vl - prev[2]) / (t - prev[0])
                    self._lead_accel += LEAD_ACCEL_SMOOTHING * (a_new - self._lead_accel)
                else:
                    self._lead_accel = 0.0
                self._lead = (t, x, vl)
                self._lead_close = r.gap_m <= self.d_min_m + max(PHANTOM_TIME_GAP_S * float(v), PHANTOM_MIN_GAP_M)
            return r
        if r is not None:
            self._count("invalid_radar")
        elif cut_out and self._lead is not None:
            # the radar saw its target leave the lane: released, neither coasted nor a phantom
            self._lead = None
            self._count("released_cut_out")
            return None
        hold = self.options.radar_hold_s
        phantom = self._lead_close and self._lead is not None and not self._turning(*self._lead[1:])
        limit = hold + (self.options.radar_phantom_s if phantom else 0.0)
        if self._lead is None or not valid_ego or t - self._lead[0] > limit + TIME_EPS_S:
            return r  # nothing to coast: pass on (None, or invalid -> the ACC's fallback)
        t0, x0, vl = self._lead
        tau = t - t0
        x, v_l = _braking(x0, vl, min(max(self._lead_accel, -LEAD_DECEL_BOUND_MPS2), 0.0), min(tau, hold))
        if tau > hold + TIME_EPS_S:  # the phantom: braking at the assumed maximum to a stop
            self._count("phantom_radar")
            x, v_l = _braking(x, v_l, -self.lead_decel_max_mps2, tau - hold)
        else:
            self._count("coasted_radar")
        return RadarTrack(gap_m=max(x - float(s), 0.0), rel_speed_mps=v_l - float(v))

    def _turning(self, x_m: float, v_mps: float) -> bool:
        """Was a lead last seen with its rear at ``x_m`` and speed ``v_mps`` crossing an
        intersection (where it may turn off)?"""
        return v_mps >= JUNCTION_MIN_SPEED_MPS and any(
            p - JUNCTION_BEFORE_M <= x_m <= p + JUNCTION_AFTER_M for p in self.positions_m)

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
            # still able to stop before the line itself (a car standing or creeping just before
            # it included): then a signal without fresh SPaT is red; past that, it is committed
            d = self.positions_m[i] - float(s)
            reach = float(v) ** 2 <= 2.0 * self.reach_decel_mps2 * d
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
