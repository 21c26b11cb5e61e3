"""From SPaT to the convex stop-line constraints of the ACC MPC (paper eq. 18-19, 17 terminal).

The paper constrains the stop line by the *current* phase only (red: ``d_TL >= 0``; yellow:
``d_TL + phi >= 0``). We use the SPaT ``time_to_change_s`` to place the red interval on the
prediction time axis and take one discrete decision per signal, *stop* or *go*, so the QP stays
convex:

Red interval. From the phase and the time to change (corrected for the message age
``t_s - timestamp_s``): green -> red starts after ``ttc + yellow_s``; yellow -> after ``ttc``;
red -> it has started, and green returns after ``ttc``. A red that starts in the future is
assumed to last ``red_s`` (plus the largest red extension of an adaptive signal). Step ``k``
(time ``k t_s``) is *red* if ``k t_s >= t_red`` and ``(k - 1) t_s < t_green`` (the ego may only
be past the line at a step whose whole preceding interval is green).

Decision (sticky per signal; re-checked every step):

- no red inside the horizon: no constraint (``none``);
- red now: ``stop``;
- yellow: ``go`` if the ego clears the line at its current speed half ``eco.yellow_margin_s``
  before red (``d + clear_margin <= v (t_red - yellow_margin_s / 2)``: the planner may plan a
  crossing up to ``yellow_margin_s`` before red, so a plan on schedule at a steady speed passes
  this test with half the margin to spare, and the ACC never brakes for a yellow the plan meant
  to take); otherwise ``stop`` if the stop needs at most ``yellow_decel_mps2``; otherwise ``go``
  if it clears before red at all; otherwise ``stop`` if the brakes can still make it; otherwise
  ``go`` (the dilemma zone, which the paper's assumption ``yellow_s >= t_stop^max`` rules out);
- green with the red inside the horizon: ``go`` if the ego clears with that margin at its
  current speed, or following its reference (below), else ``stop`` if the brakes can make it,
  else ``go``.
- a ``go`` that can no longer clear (at its current speed or following its reference) turns
  into ``stop`` while the brakes can still make it; a ``stop`` stays a stop unless the brakes
  can no longer make it and the ego can clear, or the light is still green and the ego now
  clears with the margin (it sped up towards a crossing its plan had scheduled on the yellow,
  or its reference moves it off a standstill at the line).
- a ``stop`` for a made-up red (the guard's ``synthetic`` message: stale SPaT within stopping
  reach) is not sticky: when a broadcast message comes back, its phase is decided afresh. A
  campaign draw crept through a yellow it had planned to take at 2 m/s, 3 m before the line;
  half its SPaT was lost, the last message aged past 1 s, and the stop decided on that made-up
  red outlived the yellow that came back 0.2 s later, which it would have cleared with the
  margin: it stood through a 40 s red.

Following the reference (``plan(obs, v_ref_mps)``): the reference rolled out with the
acceleration capped at ``GO_ACCEL_FRACTION`` of the vehicle's limit (and of its power), at most
the speed limit, and no closer to a radar lead (at its speed) than ``d_min_m``, reaches the
line, and accelerating the same way the ego is past it by the clear margin, both half the
yellow margin before red (a ``go`` kept: both before red). The current-speed test alone never
lets a car standing at the line go, however long the green lasts (a SPaT outage stopped one
0.6 m before a line and held it there through 2.5 s of green and the yellow: a whole red more),
it holds back a car that a queue released slowly near the end of its green, and it stops a
plan that creeps through the end of a yellow at 1 m/s (the clear margin alone is a second
there: a campaign draw stood 30 s at a red its plan had crossed before). A reference that slows
for a later green does not reach the line in time, so the ACC still never takes a yellow its
plan did not mean to take.

Close signals (a double intersection, stop lines 15-60 m apart): the nearest line that needs
a ``stop`` binds, not only the nearest line. When the nearest is ``none`` or ``go`` and a later
one within stopping reach is ``stop``, the QP stops before that later line, unless braking for
it would leave the ego short of the nearer line when that one turns red: then it stops before
the nearer line (if the brakes can make it).

Modes given to the QP: ``stop`` -> ``TL_SOFT`` (eq. 19) before the red interval, ``TL_HARD``
(eq. 18) inside it, nothing after the next green onset, and ``x_N in C_TL`` if step ``N`` is
red; ``go`` -> ``TL_GO`` (past the line by ``clear_margin_m``) from the last step before red on.
A red that turns green inside the horizon therefore only holds the ego back until the green,
so it need not brake to a stop early.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.control.mpc import TL_GO, TL_HARD, TL_NONE, TL_SOFT
from ecoacc.models.kinematics import required_decel_mps2
from ecoacc.models.observation import Observation, SpatMessage
from ecoacc.models.signals import Phase
from ecoacc.models.vehicle import VehicleModel
from ecoacc.units import GRAVITY_MPS2

DECISION_NONE, DECISION_STOP, DECISION_GO = "none", "stop", "go"
BRAKE_RESERVE = 0.9  # [-] fraction of the brake limit the decision logic may count on
GO_ACCEL_FRACTION = 0.5  # [-] fraction of accel_max the reference test counts on to clear a line


@dataclass(frozen=True)
class StopLinePlan:
    """The stop-line constraints of one solve."""

    signal_index: int | None
    distance_m: float  # d_TL now [m] (0 when no signal)
    decision: str
    tl_mode: np.ndarray  # (N+1,) int
    terminal_tl: bool
    red_start_s: float  # from now [s] (inf: no red known)
    red_end_s: float  # from now [s]


class SignalLogic:
    """Turns the nearest SPaT message into a :class:`StopLinePlan` (see the module docstring)."""

    def __init__(self, scenario: Scenario) -> None:
        self.acc = scenario.acc
        self.N = scenario.acc.horizon_steps
        self.signals = scenario.signals
        self.road = scenario.road
        self.vehicle = scenario.vehicle
        self.brake_mps2 = -VehicleModel(scenario.vehicle).max_decel_mps2 * BRAKE_RESERVE  # flat road
        self.go_margin_s = 0.5 * scenario.eco.yellow_margin_s  # go only when clear this long before red
        self._sticky: dict[int, str] = {}  # signal index -> its sticky decision
        self._made_up: set[int] = set()  # signals whose sticky stop a synthetic (made-up) red decided
        self._current: tuple[int, str] | None = None  # the binding signal and its decision
        self._rollout: tuple[np.ndarray, np.ndarray] | None = None  # distances covered, k = 0..N
        self._ref_input: tuple[Observation, np.ndarray] | None = None  # what the roll-out is made of

    def reset(self) -> None:
        self._sticky = {}
        self._made_up = set()
        self._current = None

    @property
    def current_decision(self) -> str:
        """The sticky decision for the binding signal ahead (``"none"`` if there is none)."""
        return self._current[1] if self._current else DECISION_NONE

    def red_interval_s(self, msg: SpatMessage, t_s: float) -> tuple[float, float]:
        """``(t_red, t_green)`` from now [s] for the message."""
        ttc = max(msg.time_to_change_s - max(t_s - msg.timestamp_s, 0.0), 0.0)
        if 0 <= msg.signal_index < len(self.signals):
            cfg = self.signals[msg.signal_index]
            yellow, red = cfg.yellow_s, cfg.red_s + (cfg.red_extension_s.max if cfg.adaptive else 0.0)
        else:  # unknown signal: assume a long red
            yellow, red = 4.0, 1e9
        if msg.phase == Phase.GREEN:
            return ttc + yellow, ttc + yellow + red
        if msg.phase == Phase.YELLOW:
            return ttc, ttc + red
        return 0.0, ttc

    def plan(self, obs: Observation, v_ref_mps: np.ndarray | None = None) -> StopLinePlan:
        """The binding stop line's plan (module docstring: close signals); ``v_ref_mps`` (N + 1
        speeds, None: the current-speed tests alone): the reference the ego follows."""
        self._ref_input = (obs, v_ref_mps) if v_ref_mps is not None else None  # rolled out on first use
        self._rollout = None
        msgs = [m for m in obs.spat if m.position_m > obs.s_m - 1e-9] if obs.spat else []
        if not msgs:
            self._sticky, self._current, self._made_up = {}, None, set()
            return StopLinePlan(None, 0.0, DECISION_NONE, np.full(self.N + 1, TL_NONE, dtype=int),
                                False, math.inf, math.inf)
        ahead = {m.signal_index for m in msgs}
        self._sticky = {i: d for i, d in self._sticky.items() if i in ahead}
        self._made_up &= ahead
        first = self._plan_for(msgs[0], obs)
        chosen = first
        if first.decision != DECISION_STOP:
            v = max(obs.v_mps, 0.0)
            reach = v * self.N * self.acc.dt_s + v * v / (2.0 * self.brake_mps2)
            for m in msgs[1:]:
                if m.position_m - obs.s_m > reach:
                    break
                later = self._plan_for(m, obs)
                if later.decision != DECISION_STOP:
                    continue
                if first.decision == DECISION_GO and not self._clears_first(first, later, v):
                    chosen = self._plan_for(msgs[0], obs, force_stop=True) or first
                else:
                    chosen = later
                break
        self._current = (chosen.signal_index, chosen.decision) if chosen.decision != DECISION_NONE else None
        return chosen

    def _reference_rollout(self, obs: Observation, v_ref_mps: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Distances [m] covered by each step k = 0..N (module docstring: following the
        reference): ``(following the reference, accelerating)``, both with the acceleration
        capped, at most the speed limit and behind the radar's lead; None for a reference of
        another length."""
        ref = np.asarray(v_ref_mps, dtype=float)
        N, ts = self.N, self.acc.dt_s
        if ref.shape != (N + 1,) or not np.isfinite(ref).all():
            return None
        veh = self.vehicle
        a_go = GO_ACCEL_FRACTION * veh.accel_max_mps2
        p_go = GO_ACCEL_FRACTION * veh.power_max_w  # the same fraction of the power limit
        v_lim = max(self.road.speed_limit_at(max(obs.s_m, 0.0)), 0.0)
        v0 = max(float(obs.v_mps), 0.0)
        out = []
        for cap in (np.maximum(ref, 0.0).tolist(), None):  # plain floats: a 40-step loop, every step
            v, s, dist = v0, 0.0, [0.0]
            for k in range(1, N + 1):
                a = min(a_go, p_go / (veh.mass_kg * max(v, 1.0)))
                nxt = min(v + a * ts, max(v_lim, v))
                if cap is not None:
                    nxt = min(nxt, cap[k])
                s += 0.5 * ts * (v + nxt)
                dist.append(s)
                v = nxt
            out.append(np.asarray(dist))
        if obs.radar is not None:
            v_lead = max(obs.radar.lead_speed_mps(obs.v_mps), 0.0)
            room = obs.radar.gap_m + v_lead * ts * np.arange(N + 1) - self.acc.d_min_m
            room = np.maximum.accumulate(np.maximum(room, 0.0))
            out = [np.minimum(s, room) for s in out]
        return out[0], out[1]

    def _reference_times_s(self, d: float) -> tuple[float, float]:
        """``(t_line, t_clear)`` [s from now]: when the reference roll-out reaches the line ``d``
        ahead, and when accelerating the ego is past it by the clear margin (inf: not within the
        horizon, or no reference)."""
        if self._rollout is None and self._ref_input is not None:  # only a red in the horizon asks
            self._rollout = self._reference_rollout(*self._ref_input)
            self._ref_input = None
        if self._rollout is None:
            return math.inf, math.inf
        follow, accel = self._rollout

        def first(s: np.ndarray, x: float) -> float:
            at = np.flatnonzero(s >= x)
            return float(at[0]) * self.acc.dt_s if len(at) else math.inf

        return first(follow, d), first(accel, d + self.acc.clear_margin_m)

    def _clears_first(self, first: StopLinePlan, later: StopLinePlan, v: float) -> bool:
        """Braking evenly to stop before ``later``'s line, is the ego past ``first``'s line (by
        the clear margin) when it turns red?"""
        room = later.distance_m - self.acc.stop_margin_m
        target = first.distance_m + self.acc.clear_margin_m
        if room <= target or v <= 0.0:
            return False
        a = v * v / (2.0 * room)
        t = min(first.red_start_s, v / a)
        return v * t - 0.5 * a * t * t >= target

    def _plan_for(self, msg: SpatMessage, obs: Observation, force_stop: bool = False) -> StopLinePlan | None:
        """The plan for one signal (updates its sticky decision); ``force_stop``: a stop if the
        brakes can still make it, else ``None``."""
        N, ts, acc = self.N, self.acc.dt_s, self.acc
        mode = np.full(N + 1, TL_NONE, dtype=int)
        d = msg.position_m - obs.s_m
        v = obs.v_mps
        t_red, t_green = self.red_interval_s(msg, obs.t_s)
        if t_red > N * ts and not force_stop:
            self._sticky.pop(msg.signal_index, None)
            self._made_up.discard(msg.signal_index)
            return StopLinePlan(msg.signal_index, d, DECISION_NONE, mode, False, t_red, t_green)
        brake = self._brake_mps2(obs.s_m, msg.position_m)
        if force_stop:
            if required_decel_mps2(v, d - 0.5 * acc.dt_s * v) > brake:
                return None
            decision = DECISION_STOP
        else:
            prev = self._sticky.get(msg.signal_index, DECISION_NONE)
            if not msg.synthetic and msg.signal_index in self._made_up:
                prev = DECISION_NONE  # a stop for a made-up red decided nothing about the phase now broadcast
            decision = self._decide(prev, msg.phase, d, v, t_red, brake, *self._reference_times_s(d))
        self._sticky[msg.signal_index] = decision
        if msg.synthetic and decision == DECISION_STOP:
            self._made_up.add(msg.signal_index)
        else:
            self._made_up.discard(msg.signal_index)
        k = np.arange(N + 1)
        red = (k * ts >= t_red - 1e-9) & ((k - 1) * ts < t_green)
        if decision == DECISION_STOP:
            mode[red] = TL_HARD  # the steps after the next green onset stay TL_NONE
            mode[(k * ts < t_red - 1e-9)] = TL_SOFT
            if msg.phase == Phase.RED:
                # still red now: hold the line until green_margin_s after the broadcast onset
                # (the step that starts now always ends behind it). Actuated timing can run
                # late: a fault campaign saw red crossings at 1.6-3.6 m/s when the ego crept
                # towards a predicted green that came later
                mode[((k - 1) * ts < t_green + acc.green_margin_s) & (k >= 1)] = TL_HARD
            terminal = bool(red[N])
        else:
            k_last = int(math.floor(t_red / ts + 1e-9))
            mode[max(k_last, 1) :] = TL_GO
            terminal = False
        mode[0] = TL_NONE
        return StopLinePlan(msg.signal_index, d, decision, mode, terminal, t_red, t_green)

    def _brake_mps2(self, s_m: float, line_m: float) -> float:
        """The deceleration the decision may count on before the line: the brake limit less the
        steepest downhill between the ego and the line, times ``BRAKE_RESERVE``."""
        if self.road.grade is None:
            return self.brake_mps2
        lo, _ = self.road.grade_range_rad(max(s_m, 0.0), max(line_m, s_m, 0.0))
        veh = self.vehicle
        limit = (-veh.wheel_torque_min_nm / (veh.mass_kg * veh.wheel_radius_m)
                 + GRAVITY_MPS2 * (math.cos(lo) * veh.rolling_coef + math.sin(lo)))
        return BRAKE_RESERVE * limit

    def _decide(self, prev: str, phase: Phase, d: float, v: float, t_red: float,
                brake_mps2: float | None = None, ref_line_s: float = math.inf,
                accel_clear_s: float = math.inf) -> str:
        """``ref_line_s``: when the reference reaches the line; ``accel_clear_s``: when
        accelerating the ego clears it [s from now] (module docstring: following the reference)."""
        acc = self.acc
        brake_mps2 = self.brake_mps2 if brake_mps2 is None else brake_mps2
        if t_red <= 0.0:
            return DECISION_STOP
        need = required_decel_mps2(v, d - acc.stop_margin_m)
        can_brake = required_decel_mps2(v, d - 0.5 * acc.dt_s * v) <= brake_mps2
        can_clear = d + acc.clear_margin_m <= v * t_red
        can_go = d + acc.clear_margin_m <= v * (t_red - self.go_margin_s)  # clears with the margin
        if phase == Phase.GREEN and max(ref_line_s, accel_clear_s) <= t_red - self.go_margin_s:
            can_go = True  # its reference crosses, and it can clear, with the margin
        if prev == DECISION_GO and max(ref_line_s, accel_clear_s) <= t_red:
            can_clear = True  # a go its reference still takes stays a go while it can clear
        if prev == DECISION_STOP:
            if phase == Phase.GREEN and can_go:
                return DECISION_GO
            return DECISION_GO if (not can_brake and can_clear) else DECISION_STOP
        if prev == DECISION_GO:
            return DECISION_GO if (can_clear or not can_brake) else DECISION_STOP
        if can_go:
            return DECISION_GO
        if phase == Phase.YELLOW:
            if need <= acc.yellow_decel_mps2:
                return DECISION_STOP
            if can_clear:
                return DECISION_GO
        return DECISION_STOP if can_brake else DECISION_GO
