"""The ACC controller: SPaT logic, reference shaping, the MPC of eq. 17 and its fallback chain.

One step (``AccController.step(obs, v_ref)``):

1. check the observation (finite, non-negative speed and gap, reference of length ``N + 1``);
2. the stop-line plan (:mod:`ecoacc.control.signal_logic`) and the lead prediction: constant
   speed from the radar (``v_L = v + rel_speed``, clipped at 0); no radar track, no lead;
3. reference shaping: the planner's ``v_ref`` is capped by comfort braking envelopes,
   ``sqrt(2 b_c (d_TL - s - stop_margin))`` towards a stop line the ego is to stop at (until the
   next green) and ``sqrt(v_L^2 + 2 b_c (gap(s) - d_des))`` behind a lead, with
   ``d_des = d_min + stop_margin + t_gap v_L`` and ``b_c = comfort_decel_mps2``, evaluated along a kinematic
   roll-out ``s`` of the capped reference; closer than ``d_des`` (after a cut-in) the cap is
   ``v_L - min(gap_open_speed, (d_des - gap(s)) / gap_open_time)``: the gap is opened at a
   bounded speed difference instead of by braking hard. A quadratic tracking cost alone would otherwise brake
   late and hard, or spread a stop evenly over the horizon. A *planned* reference (``step(...,
   planned=True)``: the eco planner's, whose crossing windows open no earlier than the ACC's
   hold of a red line, ``Scenario.crossing_hold_s``) that itself reaches the stop line no
   earlier than that hold (the broadcast green onset plus ``green_margin_s``) is not capped by
   the stop line's envelope where the signal's timing is exact (J2735 ``minEndTime =
   maxEndTime``; never an actuated signal's uncertain end, stale SPaT or a red an observation
   guard made up): it crosses after the red, and the envelope would have the car able
   to stop comfortably at the onset, ``v^2 / (2 b_c)`` from the line (72 m at 17 m/s), where
   the plan crosses at speed moments after the onset. The MPC's hard stop line, the terminal set
   and the emergency braking are unchanged; a cruise reference is always capped;
4. comfort or emergency: the MPC plans within the ISO 15622 comfort limits unless the
   deceleration the situation requires (:meth:`AccController.emergency_decel_mps2`) exceeds
   them; then, for ``EMERGENCY_HOLD_S``, it may use the full brake;
5. solve (:class:`ecoacc.control.mpc.AccMpc`); a failed, infeasible or late solve resets the
   MPC and falls back (:mod:`ecoacc.control.fallback`). ``step`` never raises.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from ecoacc.config.scenario import Scenario
from ecoacc.control.fallback import (
    RateLimitedLog,
    StoredPlan,
    braking_decel_mps2,
    braking_torque_nm,
    shifted_plan_torque,
)
from ecoacc.control.mpc import TL_HARD, AccMpc, MpcInputs, MpcResult
from ecoacc.control.signal_logic import DECISION_STOP, SignalLogic, StopLinePlan
from ecoacc.models.comfort import decel_limit_mps2
from ecoacc.models.kinematics import (
    LEAD_BRAKING_MPS2,
    LEAD_DECEL_WINDOW_S,
    MIN_ROOM_M,
    NEW_LEAD_JUMP_M,
    required_decel_mps2,
)
from ecoacc.models.observation import Observation, SpatMessage, finite_value, observation_problem
from ecoacc.models.signals import Phase
from ecoacc.models.vehicle import VehicleModel
from ecoacc.units import GRAVITY_MPS2

logger = logging.getLogger(__name__)

SOURCE_MPC, SOURCE_SHIFTED, SOURCE_BRAKING = "mpc", "shifted", "braking"
FALLBACK_SOURCES = (SOURCE_SHIFTED, SOURCE_BRAKING)  # a step on one of these is a fallback step
EMERGENCY_HOLD_S = 1.0  # [s] the comfort constraints stay off this long after an emergency


@dataclass(frozen=True, kw_only=True)
class ControlResult:
    """What the ACC applies now and why."""

    torque_nm: float  # wheel torque to apply during the next step [N*m]
    success: bool  # the MPC solved this step
    status: str  # "solved", "solver_failed", "late", "infeasible", "max_iter", "inaccurate", "invalid_input", "error"
    source: str  # "mpc" | "shifted" | "braking"
    solve_time_s: float  # wall clock of the MPC solve (0 if not attempted) [s]
    predicted_v_mps: np.ndarray = field(default_factory=lambda: np.zeros(0))
    predicted_torque_nm: np.ndarray = field(default_factory=lambda: np.zeros(0))
    message: str = ""
    decision: str = "none"  # stop-line decision: "none", "stop", "go"
    emergency: bool = False  # the comfort constraints were off (emergency braking allowed)


def shape_reference(
    v_ref_mps: np.ndarray,
    *,
    dt_s: float,
    comfort_decel_mps2: float,
    accel_mps2: float,
    stop_distance_m: float | None,
    stop_until_s: float,
    gap_m: float | None,
    lead_speed_mps: float,
    desired_gap_m: float,
    open_speed_mps: float = 0.0,
    open_time_s: float = 1.0,
    speed_caps: tuple[tuple[float, float], ...] = (),
) -> np.ndarray:
    """``v_ref`` capped by the comfort braking envelopes (see the module docstring).

    ``speed_caps``: ``(distance [m], speed [m/s])`` of lower speed limits ahead; the reference
    reaches each at its start, ``sqrt(v_c^2 + 2 b_c (d_c - s))``, and keeps it beyond.
    """
    out = np.array(v_ref_mps, dtype=float)
    s, v = 0.0, 0.0  # the travel to the step before k, and the speed there (step 0: the reference's own)
    two_b = 2.0 * comfort_decel_mps2
    for k in range(len(out)):
        cap = out[k]
        for d_c, v_c in speed_caps:
            cap = min(cap, math.sqrt(v_c * v_c + two_b * max(d_c - s, 0.0)))
        if stop_distance_m is not None and (k - 1) * dt_s < stop_until_s:
            cap = min(cap, math.sqrt(two_b * max(stop_distance_m - s, 0.0)))
        if gap_m is not None:
            # the ego's travel to step k: s (to step k-1) plus one step at the speed of step k-1
            gap = gap_m + lead_speed_mps * k * dt_s - (s + dt_s * v if k else 0.0)
            short = desired_gap_m - gap
            if short > 0.0:  # open the missing gap: run below the lead, at most open_speed_mps
                cap = min(cap, lead_speed_mps - min(open_speed_mps, short / open_time_s))
            else:
                cap = min(cap, math.sqrt(lead_speed_mps**2 + two_b * (gap - desired_gap_m)))
        out[k] = max(cap, 0.0)
        v_next = out[k] if k == 0 else min(out[k], v + accel_mps2 * dt_s)
        s += 0.5 * dt_s * (v + v_next) if k else 0.0
        v = v_next
    return out


class AccController:
    """The ACC MPC plus its fallback chain (build once; ``step`` every ``AccConfig.dt_s``).

    Parameters
    ----------
    scenario : Scenario
        The scenario (vehicle, signals, ``[acc]``).
    mpc : AccMpc, optional
        A prebuilt MPC (tests inject a failing one); default ``AccMpc(scenario)``.
    realtime : bool
        Treat a solve slower than ``acc.max_solve_ms`` of wall clock as late (fallback). The
        deterministic closed loop passes False, so host speed never changes its outcome.
    """

    def __init__(self, scenario: Scenario, *, mpc: AccMpc | None = None, realtime: bool = True) -> None:
        self.scenario = scenario
        self.acc = scenario.acc
        self.N = scenario.acc.horizon_steps
        self.vehicle = VehicleModel(scenario.vehicle)
        self.mpc = mpc if mpc is not None else AccMpc(scenario, enforce_deadline=realtime)
        self.signal_logic = SignalLogic(scenario)
        self.log = RateLimitedLog(logger, self.acc.log_period_s)
        self._new_episode()  # the parts above are new: nothing of theirs to forget

    def reset(self) -> None:
        """Forget all history (new episode)."""
        self.mpc.reset()
        self.signal_logic.reset()
        self.log.reset()
        self._new_episode()

    def _new_episode(self) -> None:
        self._plan: StoredPlan | None = None
        self._torque_prev_nm = 0.0
        self._v_last_mps = 0.0
        self._lead_track: list[tuple[float, float, float]] = []  # (t, gap, v_L) of the current lead
        self._emergency_until_s = -math.inf

    # ------------------------------------------------------------------------------------
    def step(self, obs: Observation, v_ref_mps: np.ndarray, *, planned: bool = False) -> ControlResult:
        """One control step; never raises (problems give a fallback result with a status).

        ``planned``: ``v_ref_mps`` is a plan's that respects the ACC's hold of red lines (the eco
        planner's; module docstring, step 3), not a cruise reference."""
        try:
            problem = self._check(obs, v_ref_mps)
            if problem:
                return self._fallback(obs, "invalid_input", problem, 0.0, None)
            stop = self.signal_logic.plan(obs, v_ref_mps)
            inputs = self._inputs(obs, np.asarray(v_ref_mps, dtype=float), stop, planned)
            res = self.mpc.solve(inputs)
            if res.success:
                return self._accept(obs, stop, res, emergency=not inputs.comfort)
            self.mpc.forget()
            return self._fallback(obs, res.status, res.message, res.solve_time_s, stop)
        except Exception as exc:  # noqa: BLE001 - the loop must keep running
            self.mpc.forget()
            try:
                return self._fallback(obs, "error", f"{type(exc).__name__}: {exc}", 0.0, None)
            except Exception as exc2:  # noqa: BLE001
                t = self.vehicle.config.wheel_torque_min_nm * 0.5
                return ControlResult(torque_nm=t, success=False, status="error", source=SOURCE_BRAKING,
                                     solve_time_s=0.0, message=f"{exc!r}; fallback failed: {exc2!r}")

    # ------------------------------------------------------------------------------------
    def _check(self, obs: Observation, v_ref) -> str:
        problem = observation_problem(obs)
        if problem:
            return problem
        try:
            ref = np.asarray(v_ref, dtype=float)
        except (TypeError, ValueError):
            ref = np.zeros(0)
        if ref.shape != (self.N + 1,) or not np.all(np.isfinite(ref)) or np.any(ref < 0.0):
            return f"v_ref_mps must be {self.N + 1} finite speeds >= 0 (got shape {np.shape(v_ref)})"
        return ""

    def _lead(self, obs: Observation) -> tuple[float | None, float]:
        if obs.radar is None:
            return None, 0.0
        return obs.radar.gap_m, max(obs.radar.lead_speed_mps(obs.v_mps), 0.0)

    def _track_lead(self, obs: Observation) -> float:
        """Record the radar track (once per step); the current lead's deceleration (>= 0) over
        the last ``LEAD_DECEL_WINDOW_S`` (0 until that much history of the same lead exists)."""
        gap, vl = self._lead(obs)
        track = self._lead_track
        if gap is None:
            track.clear()
            return 0.0
        if track:
            t0, g0, v0 = track[-1]
            expected = g0 + 0.5 * (obs.t_s - t0) * ((v0 - self._v_last_mps) + (vl - obs.v_mps))
            if abs(gap - expected) > NEW_LEAD_JUMP_M or obs.t_s <= t0:
                track.clear()
        track.append((float(obs.t_s), float(gap), float(vl)))
        while len(track) > 1 and track[-1][0] - track[0][0] > LEAD_DECEL_WINDOW_S + 1e-9:
            track.pop(0)
        if len(track) < 2 or track[-1][0] - track[0][0] < 0.5 * LEAD_DECEL_WINDOW_S:
            return 0.0
        return max(-(track[-1][2] - track[0][2]) / (track[-1][0] - track[0][0]), 0.0)

    def emergency_decel_mps2(self, obs: Observation, stop: StopLinePlan, lead_decel_mps2: float = 0.0) -> float:
        """The deceleration the situation requires now [m/s^2]; above the comfort limit the MPC
        weights its comfort constraints by ``acc.w_comfort_emergency`` instead of ``acc.w_comfort``
        (an emergency, held ``EMERGENCY_HOLD_S``).

        The largest of: keeping ``d_min`` behind a lead at its current speed,
        ``(v - v_L)^2 / (2 (gap - d_min))``; stopping ``d_min`` behind a lead that keeps braking
        at its estimated deceleration ``a_L = lead_decel_mps2``,
        ``v^2 / (2 (gap - d_min + v_L^2 / (2 a_L)))``; stopping before a red line ahead,
        ``v^2 / (2 d_TL)``.
        """
        v = float(obs.v_mps)
        need = 0.0
        gap, vl = self._lead(obs)
        if gap is not None:
            room = max(gap - self.acc.d_min_m, MIN_ROOM_M)
            need = max(v - vl, 0.0) ** 2 / (2.0 * room)
            if lead_decel_mps2 > LEAD_BRAKING_MPS2:
                need = max(need, v * v / (2.0 * max(room + vl * vl / (2.0 * lead_decel_mps2), MIN_ROOM_M)))
        if stop.decision == DECISION_STOP and np.any(np.asarray(stop.tl_mode)[1:] == TL_HARD):
            need = max(need, required_decel_mps2(v, stop.distance_m))
        return need

    def _comfort_applies(self, obs: Observation, stop: StopLinePlan) -> bool:
        limit = self.acc.comfort_fraction * float(decel_limit_mps2(obs.v_mps))
        need = self.emergency_decel_mps2(obs, stop, self._track_lead(obs))
        if need > limit:
            self._emergency_until_s = float(obs.t_s) + EMERGENCY_HOLD_S
        return float(obs.t_s) >= self._emergency_until_s

    def _grade(self, s_m: float) -> float:
        road = self.scenario.road
        return road.grade_rad_at(min(max(float(s_m), 0.0), road.length_m)) if road.grade is not None else 0.0

    def _brake_limit_mps2(self, grade_rad: float) -> float:
        """The deceleration the brakes give at ``grade_rad`` (less downhill) [m/s^2]."""
        veh = self.vehicle.config
        return float(-veh.wheel_torque_min_nm / (veh.mass_kg * veh.wheel_radius_m)
                     + GRAVITY_MPS2 * (math.cos(grade_rad) * veh.rolling_coef + math.sin(grade_rad)))

    def speed_caps(self, s_m: float, v_max_mps: float) -> tuple[tuple[float, float], ...]:
        """``(distance, limit)`` of every speed limit ahead lower than ``v_max_mps``, within the
        distance a comfort stop from it takes plus the horizon (the map is the scenario's)."""
        road = self.scenario.road
        reach = v_max_mps**2 / (2.0 * self.acc.comfort_decel_mps2) + v_max_mps * self.N * self.acc.dt_s
        out = []
        for p in road.speed_limit_changes():
            if s_m < p <= s_m + reach:
                lim = road.speed_limit_at(p)
                if lim < v_max_mps:
                    out.append((p - s_m, lim))
        return tuple(out)

    def planned_crossing_after_hold(self, v_ref_mps: np.ndarray, stop: StopLinePlan,
                                    msg: SpatMessage | None) -> bool:
        """Does the reference itself reach the stop line of ``stop`` no earlier than the ACC's
        hold, ``green_margin_s`` past the red's end, on a signal whose timing is exact? Rolled
        out with the trapezoidal rule at ``dt_s``; the first step at or past the line (less
        ``stop_margin_m``) is the arrival; a reference that does not reach it within the horizon
        arrives later still.

        ``msg``, the line's SPaT message (None: none, no way given): only a broadcast whose change is exact (J2735
        ``minEndTime = maxEndTime``: a fixed-time signal, or a controller that has decided)
        gives way. An actuated signal's uncertain end, a message without the timing details, one
        a fault made stale (its time to change no longer its ``maxEndTime``) or a red an
        observation guard made up keep the envelope: there the plan's crossing is a forecast,
        and the envelope keeps the car able to stop comfortably if the green comes late."""
        if msg is None or msg.synthetic:
            return False
        hi = msg.max_time_to_change_s
        if hi is None or not abs(hi - msg.time_to_change_s) <= 1e-9:
            return False
        acc = self.acc
        v = np.asarray(v_ref_mps, dtype=float)
        s = np.concatenate(([0.0], np.cumsum(0.5 * acc.dt_s * (v[1:] + v[:-1]))))
        reach = np.flatnonzero(s >= stop.distance_m - acc.stop_margin_m)
        arrival_s = float(reach[0]) * acc.dt_s if len(reach) else math.inf
        return arrival_s >= stop.red_end_s + acc.green_margin_s - 1e-9

    def _inputs(self, obs: Observation, v_ref: np.ndarray, stop: StopLinePlan, planned: bool = False) -> MpcInputs:
        acc, N = self.acc, self.N
        comfort = self._comfort_applies(obs, stop)
        gap, vl = self._lead(obs)
        v_max = self.scenario.road.speed_limit_at(obs.s_m)
        capped = np.minimum(v_ref, v_max)
        stop_d = (stop.distance_m - acc.stop_margin_m) if stop.decision == DECISION_STOP else None
        if stop_d is not None and planned and self.planned_crossing_after_hold(
                capped, stop, self._binding_signal(obs, stop)):
            stop_d = None  # a plan that crosses after the hold: the MPC's stop line holds it back
        ref = shape_reference(
            capped, dt_s=acc.dt_s,
            comfort_decel_mps2=acc.comfort_decel_mps2, accel_mps2=self.vehicle.config.accel_max_mps2,
            stop_distance_m=stop_d,
            stop_until_s=stop.red_end_s, gap_m=gap, lead_speed_mps=vl,
            desired_gap_m=acc.d_min_m + acc.stop_margin_m + acc.time_gap_s * vl,
            open_speed_mps=acc.gap_open_speed_mps, open_time_s=acc.gap_open_time_s,
            speed_caps=self.speed_caps(obs.s_m, v_max),
        )
        return MpcInputs(
            x0=np.array([stop.distance_m, gap if gap is not None else 0.0, obs.v_mps]),
            torque_prev_nm=self._torque_prev_nm, v_ref_mps=ref, v_max_mps=v_max,
            lead_speed_mps=None if gap is None else np.full(N + 1, vl),
            tl_mode=stop.tl_mode, terminal_tl=stop.terminal_tl, comfort=comfort, s0_m=float(obs.s_m),
        )

    @staticmethod
    def _context(obs: Observation, stop: StopLinePlan) -> tuple:
        """What a stored plan was made for: (binding signal, decision, lead present)."""
        return (stop.signal_index, stop.decision, obs.radar is not None)

    @staticmethod
    def _binding_signal(obs: Observation, stop: StopLinePlan):
        """The SPaT message of the stop line the plan binds (close signals: not always the
        nearest), else the nearest."""
        if stop.signal_index is not None:
            for m in obs.spat:
                if m.signal_index == stop.signal_index:
                    return m
        return obs.next_signal()

    def signal_logic_decision(self) -> str:
        return self.signal_logic.current_decision

    def _accept(self, obs: Observation, stop: StopLinePlan, res: MpcResult, *, emergency: bool) -> ControlResult:
        self._plan = StoredPlan(obs.t_s, res.torque_nm, res.v_mps, res.d_tl_m, res.d_f_m, self._context(obs, stop))
        # the QP meets its bounds only to the solver's tolerance (up to ~20 N*m): the command is
        # clamped to the tractive and comfort-acceleration bound at the measured speed and grade
        upper = float(self.mpc.torque_upper_nm(np.array([obs.v_mps]), self._grade(obs.s_m))[0])
        torque = float(min(res.torque_nm[0], max(upper, 0.0)))
        self._torque_prev_nm = torque
        self._v_last_mps = obs.v_mps
        return ControlResult(
            torque_nm=torque, success=True, status="solved", source=SOURCE_MPC,
            solve_time_s=res.solve_time_s, predicted_v_mps=res.v_mps, predicted_torque_nm=res.torque_nm,
            message=res.message, decision=stop.decision, emergency=emergency,
        )

    def _fallback(self, obs, status: str, message: str, solve_time_s: float,
                  stop: StopLinePlan | None) -> ControlResult:
        """The fallback chain's command. ``stop`` is ``None`` when the observation itself is
        unusable (invalid input, an exception): then the car is blind and stops firmly."""
        valid = stop is not None
        t_s = float(obs.t_s) if finite_value(obs.t_s) else math.nan
        v = float(obs.v_mps) if finite_value(obs.v_mps) and obs.v_mps >= 0 else self._v_last_mps
        decision = stop.decision if valid else self.signal_logic_decision()
        shifted = None
        if valid:  # the observation passed _check: time, position and speed are finite
            msg = self._binding_signal(obs, stop)
            d_tl = (msg.position_m - obs.s_m) if msg is not None else 0.0  # (no signal: not compared)
            gap, vl = self._lead(obs)
            shifted = shifted_plan_torque(
                self._plan, t_s=t_s, dt_s=self.acc.dt_s, v_mps=v, d_tl_m=d_tl, gap_m=gap,
                context=self._context(obs, stop), acc=self.acc,
                red_now=msg is not None and msg.phase == Phase.RED,
            )
        if shifted is not None:
            torque, v_pred, t_pred = shifted
            source = SOURCE_SHIFTED
        else:
            if valid:
                grade = self._grade(obs.s_m)
                stop_d = d_tl - self.acc.stop_margin_m * 0.5 if decision == DECISION_STOP else None
                v_here = self.scenario.road.speed_limit_at(min(max(obs.s_m, 0.0), self.scenario.road.length_m))
                decel = braking_decel_mps2(v, acc=self.acc, brake_limit_mps2=self._brake_limit_mps2(grade),
                                           stop_distance_m=stop_d, gap_m=gap, lead_speed_mps=vl,
                                           speed_targets=((0.0, v_here), *self.speed_caps(obs.s_m, v_here)))
            else:  # blind: a firm deterministic stop, with the brake torque of the steepest downhill
                grade = self.mpc.grade_range_rad[0]
                decel = self.acc.brake_decel_mps2
            torque = braking_torque_nm(self.vehicle, v, decel, grade)
            v_pred = np.maximum(v - decel * self.acc.dt_s * np.arange(self.N + 1), 0.0)
            t_pred = np.full(self.N, torque)
            source = SOURCE_BRAKING
        self._torque_prev_nm = torque
        self._v_last_mps = v
        self.log.warning(status, t_s, "ACC fallback at t=%.1f s: %s (%s) -> %s", t_s, status, message, source)
        return ControlResult(
            torque_nm=torque, success=False, status=status, source=source, solve_time_s=solve_time_s,
            predicted_v_mps=v_pred, predicted_torque_nm=t_pred, message=message, decision=decision,
        )

