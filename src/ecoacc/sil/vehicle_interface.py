"""The vehicle-interface node: between the ACC and the plant, with the watchdog.

It decodes and checks the ACC's ``ECOACC_ACCEL_CMD`` frames (checksum, rolling counter, range),
publishes the ``actuation`` the plant applies, answers each state with an
``ECOACC_VEHICLE_STATUS`` frame, and after :data:`WATCHDOG_STEPS` control steps without a valid
command (and :data:`WATCHDOG_MIN_WALL_S` of wall time, five CAN cycles) brings the car to a
controlled stop (:mod:`ecoacc.sil.safe_stop`) and holds it: latched, as a production ACC that
hands back to the driver.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np

from ecoacc.models.vehicle import VehicleModel
from ecoacc.sil.can import COUNTER_MODULO
from ecoacc.sil.messages import Command, EgoState, RadarTrack, Spat
from ecoacc.sil.node import ACCEL_FRAME_LIMITS, Inbox, Node, Publisher, torque_within_limits_nm

WATCHDOG_STEPS = 3  # control steps without a valid command before the controlled stop ...
RATE_TOL_MPS3 = 0.5  # [m/s^3] above the frame's jerk limits: a rate exceedance (the frame's 0.1 resolution and more)
WATCHDOG_MIN_WALL_S = 0.1  # [s] ... and at least this much wall time (five 20 ms CAN cycles)
STATE_WAIT_S = 0.1  # [s] of wall time a frame waits for the state it answers (see `answered_state`)
ECHO_BEHIND_MAX = 7  # states behind the newest a frame's echo may name; further: a state still to come


class VehicleInterfaceNode(Node):
    name = "vehicle-interface"

    def __init__(self, config: dict) -> None:
        super().__init__(config)
        self.inbox = Inbox(self, {"state": EgoState, "radar": RadarTrack, "spat": Spat})
        self.pub = Publisher(self, "actuation")
        self.open_can(timeout_s=0.05, log_path=Path(config["out_dir"]) / "can.log" if config.get("out_dir") else None)
        self.model = VehicleModel(self.scenario.vehicle)
        self._lock = threading.Lock()
        self._last_cmd_stamp: float | None = None  # the simulation time the last valid command came at
        self._last_cmd_wall = 0.0
        self.safe_stop_at_s: float | None = None
        self.standstill_at_s: float | None = None
        self.max_stop_decel = 0.0
        self.stop_decisions: dict[str, int] = {}
        self.emergency_steps = 0
        self.frames = {"accepted": 0, "rejected": 0, "lost": 0, "clamped": 0, "rate_exceeded": 0}
        self.reject_reasons: dict[str, int] = {}
        self._a_prev = 0.0
        self._going: int | None = None

    def _receive(self) -> None:
        from ecoacc.sil.can import COMMAND_FRAME, load_dbc

        cmd_id = load_dbc().get_message_by_name(COMMAND_FRAME).frame_id
        while not self.stop.is_set():
            res = self.link.receive(0.05)
            if res.status in ("timed_out",) or res.frame is None or res.frame.arbitration_id != cmd_id:
                continue
            if not res.ok:
                self.frames["rejected"] += 1
                self.reject_reasons[res.status] = self.reject_reasons.get(res.status, 0) + 1
                continue
            self.frames["accepted"] += 1
            self.frames["lost"] += res.lost
            cmd = res.value
            st = self.answered_state(cmd.state_echo)
            if st is None:
                continue
            with self._lock:
                if self.safe_stop_at_s is not None:
                    continue  # latched: the driver re-engages, not the ACC
                if self._last_cmd_stamp is not None and st.stamp_s > self._last_cmd_stamp:
                    # the rate check: faster than the jerk limits the frame itself states (counted; an
                    # emergency brake is not slowed down)
                    rate = (float(cmd.accel_mps2) - self._a_prev) / (st.stamp_s - self._last_cmd_stamp)
                    if rate > cmd.jerk_upper_mps3 + RATE_TOL_MPS3 or -rate > cmd.jerk_lower_mps3 + RATE_TOL_MPS3:
                        self.frames["rate_exceeded"] += 1
                self._last_cmd_stamp = st.stamp_s
                self._last_cmd_wall = time.perf_counter()
                self._a_prev = float(cmd.accel_mps2)
            torque = cmd.wheel_torque_nm
            lo, hi = self.model.config.wheel_torque_min_nm, float(self.model.torque_max_nm(st.v_mps))
            if torque is not None and not lo - 1.0 <= torque <= hi + 1.0:
                self.frames["clamped"] += 1
                torque = float(np.clip(torque, lo, hi))
            self.pub.send(Command(seq=self.pub.seq(), stamp_s=st.stamp_s, accel_mps2=float(cmd.accel_mps2),
                                  source=cmd.source, wheel_torque_nm=torque, stop_request=bool(cmd.stop_request)))

    def answered_state(self, echo: int) -> EgoState | None:
        """The state a command frame answers, by the frame's ``STATE_ECHO`` (the state's seq mod 16).

        The ACC and this node each get the traffic node's state over the middleware, and the
        ACC's copy may come first: its frame for state k can then arrive while this node's newest
        state is still k-1, or, before the clock starts (when the first instant is repeated
        without waiting for answers), after k+1 or k+2. The echo names the state: the kept state
        with that seq mod 16 when it is at most :data:`ECHO_BEHIND_MAX` behind the newest;
        otherwise the frame's state is still on its way, and is waited for at most
        :data:`STATE_WAIT_S` (then the newest state; None: no state yet). Each frame is matched
        on its own, so that one matched wrongly (a state later than that wait) is not carried
        into the next. Its instant stamps the actuation the traffic node's lockstep clock waits for."""
        deadline = time.perf_counter() + STATE_WAIT_S
        while True:
            states = self.inbox.recent("state")
            newest = states[-1] if states else None
            for m in reversed(states):
                if newest.seq - m.seq > ECHO_BEHIND_MAX:
                    break
                if m.seq % COUNTER_MODULO == echo:
                    return m
            left = deadline - time.perf_counter()
            if left <= 0 or self.inbox.wait_new_state(-1 if newest is None else newest.seq, left) is None:
                return newest

    def run(self) -> None:
        from ecoacc.sil.can import VehicleStatus

        rx = threading.Thread(target=self._receive, name="vi-can-rx", daemon=True)
        rx.start()
        self.state = "running"
        last = -1
        while not self.stop.is_set():
            st = self.inbox.wait_new_state(last, 0.1)
            if st is None:
                continue
            last = st.seq
            self.t_sim = st.stamp_s
            with self._lock:
                stale = self._last_cmd_stamp is not None and (
                    st.stamp_s - self._last_cmd_stamp > WATCHDOG_STEPS * self.dt_s + 1e-9) and (
                    time.perf_counter() - self._last_cmd_wall >= WATCHDOG_MIN_WALL_S)
                if stale and self.safe_stop_at_s is None:
                    self.safe_stop_at_s = st.stamp_s
                    self.state = "degraded"
                stopping = self.safe_stop_at_s is not None
            if stopping:
                self._safe_stop_step(st)
            status = "safe_stop" if stopping else ("active" if self._last_cmd_stamp is not None else "standby")
            self.link.send_status(VehicleStatus(v_mps=min(st.v_mps, 655.0),
                                                a_mps2=float(np.clip(st.a_mps2, *ACCEL_FRAME_LIMITS)),
                                                state=status, standstill=st.v_mps <= 0.0))
        rx.join(timeout=1.0)

    def _safe_stop_step(self, st: EgoState) -> None:
        from ecoacc.sil.safe_stop import StopInput, safe_stop_accel

        sc = self.scenario
        self.inbox.wait_stamped(("radar", "spat"), st.stamp_s, self.input_wait_s)
        radar, spat = self.inbox.at("radar", st.stamp_s), self.inbox.at("spat", st.stamp_s)
        line = phase = ttr = None
        idx = None
        if spat is not None:
            ahead = [m for m in spat.signals if m.position_m > st.s_m]
            if ahead:
                m = ahead[0]
                idx = m.signal_index
                line, phase = m.position_m - st.s_m, m.phase
                yellow = sc.signals[m.signal_index].yellow_s
                end = m.min_end_s
                age = st.stamp_s - m.timestamp_s
                if phase == "red" or age > 1.0:
                    ttr = 0.0
                elif end is not None:
                    ttr = max(end - st.stamp_s, 0.0) + (yellow if phase == "green" else 0.0)
        gap = lead_v = None
        if radar is not None and radar.valid and abs(radar.stamp_s - st.stamp_s) < 1e-9:
            gap, lead_v = radar.gap_m, radar.lead_v_mps
        x = StopInput(v_mps=st.v_mps, a_prev_mps2=self._a_prev, dt_s=self.dt_s,
                      max_decel_mps2=-self.model.max_decel_mps2, stop_line_m=line, phase=phase, time_to_red_s=ttr,
                      gap_m=gap, lead_v_mps=lead_v or 0.0)
        out = safe_stop_accel(x, going=idx is not None and idx == self._going)
        if out.decision == "go":
            self._going = idx
        elif idx != self._going:  # another signal ahead now: the "go" was for the last one
            self._going = None
        self.stop_decisions[out.decision] = self.stop_decisions.get(out.decision, 0) + 1
        self.emergency_steps += int(out.emergency)
        self.max_stop_decel = max(self.max_stop_decel, -out.accel_mps2)
        if st.v_mps <= 0.0 and self.standstill_at_s is None:
            self.standstill_at_s = st.stamp_s
        self._a_prev = out.accel_mps2
        if out.decision == "hold":  # brake hold at standstill: the braking limit keeps it there
            torque = self.model.config.wheel_torque_min_nm
        else:
            torque = torque_within_limits_nm(self.model, out.accel_mps2, st.v_mps, st.grade_rad)
        self.pub.send(Command(seq=self.pub.seq(), stamp_s=st.stamp_s, accel_mps2=out.accel_mps2, source="watchdog",
                              wheel_torque_nm=torque, stop_request=out.decision == "hold", enable=False))

    def stats(self) -> dict:
        return {"safe_stop_at_s": self.safe_stop_at_s, "standstill_at_s": self.standstill_at_s,
                "safe_stop_max_decel_mps2": self.max_stop_decel, "safe_stop_decisions": self.stop_decisions,
                "emergency_steps": self.emergency_steps, "frames": self.frames,
                "reject_reasons": self.reject_reasons, "bus": self.bus_stats(("state", "radar", "spat"))}

