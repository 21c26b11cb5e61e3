"""Which state a command frame answers: the vehicle interface stamps the actuation the traffic
node's lockstep clock waits for with the instant of the state named by the frame's
``STATE_ECHO`` (the state's seq mod 16), whichever of the two came first."""

from __future__ import annotations

import threading
import time

from ecoacc.sil.can import decode_command, encode_command
from ecoacc.sil.messages import Command, EgoState
from ecoacc.sil.node import Inbox
from ecoacc.sil.vehicle_interface import STATE_WAIT_S, VehicleInterfaceNode


class _Bus:
    """Hands each put straight to the subscriber, as the middleware's callback does."""

    def __init__(self) -> None:
        self.callbacks: dict[str, object] = {}

    def subscribe(self, topic, cls, cb) -> None:
        self.callbacks[topic] = cb


class _Node:
    def __init__(self) -> None:
        self.bus = _Bus()


def _vi(*states: tuple[int, float]):
    node = _Node()
    vi = object.__new__(VehicleInterfaceNode)  # the attribution alone: no CAN link, no session
    vi.inbox = Inbox(node, {"state": EgoState})
    put = node.bus.callbacks["state"]
    for seq, t in states:
        put(_state(seq, t))
    return vi, put


def _state(seq: int, stamp_s: float) -> EgoState:
    return EgoState(seq=seq, stamp_s=stamp_s, s_m=float(seq), v_mps=10.0, a_mps2=0.0)


def _echo_on_the_wire(seq: int) -> int:
    """The echo as the vehicle interface decodes it from the ACC's frame for state ``seq``."""
    frame = encode_command(Command(seq=0, stamp_s=0.0, accel_mps2=0.0, source="mpc"), 0, state_seq=seq).frame
    return decode_command(frame).value.state_echo


def test_the_echo_is_the_state_seq_mod_16_on_the_wire() -> None:
    assert [_echo_on_the_wire(s) for s in (0, 5, 15, 16, 37)] == [0, 5, 15, 0, 5]
    assert encode_command(Command(seq=0, stamp_s=0.0, accel_mps2=0.0, source="mpc"), 0).frame.data[6] >> 4 == 0


def test_a_frame_that_overtakes_its_state_is_stamped_with_that_state() -> None:
    """The ACC's frame for seq 6 (t = 1.2 s) comes 30 ms before this node's copy of seq 6: the
    frame answers seq 6, not the newest state held (seq 5), which would stamp it 0.2 s early and
    make the lockstep clock wait out its timeout."""
    vi, put = _vi((4, 0.8), (5, 1.0))
    threading.Timer(0.03, put, args=(_state(6, 1.2),)).start()
    st = vi.answered_state(_echo_on_the_wire(6))
    assert st is not None and st.seq == 6 and abs(st.stamp_s - 1.2) < 1e-12


def test_a_frame_that_comes_late_answers_its_own_state_not_the_newest() -> None:
    """Before the clock starts the first instant is repeated (seq 1, 2, 3, all t = 0) without
    waiting for answers: the frame for seq 1 arriving after seq 3 answers seq 1, then the one for
    3 seq 3, and one for 2 still seq 2 (each frame is matched on its own: a frame matched later
    than its state must not push the next ones onto states still to come)."""
    vi, _ = _vi((0, 0.0), (1, 0.0), (2, 0.0), (3, 0.0))
    echoes = [_echo_on_the_wire(s) for s in (1, 3, 2)]
    t0 = time.perf_counter()
    assert [vi.answered_state(e).seq for e in echoes] == [1, 3, 2]
    assert time.perf_counter() - t0 < 0.5 * STATE_WAIT_S  # all were there: no waiting


def test_an_echo_too_far_behind_the_newest_is_a_state_to_come() -> None:
    """16 states kept (seq 10..25): echo 10 is seq 26 (to come, 30 ms later), not the seq 10 kept
    from 3 s before; echo 25 is the newest, echo 18 (7 behind) is kept seq 18."""
    vi, put = _vi(*((s, 0.2 * s) for s in range(10, 26)))
    assert vi.answered_state(_echo_on_the_wire(25)).seq == 25
    assert vi.answered_state(_echo_on_the_wire(18)).seq == 18
    threading.Timer(0.03, put, args=(_state(26, 5.2),)).start()
    assert vi.answered_state(_echo_on_the_wire(26)).seq == 26


def test_a_state_that_never_comes_costs_at_most_the_wait() -> None:
    """The traffic node gone: the frame answers the newest state after STATE_WAIT_S."""
    vi, _ = _vi((4, 0.8), (5, 1.0))
    t0 = time.perf_counter()
    st = vi.answered_state(_echo_on_the_wire(6))
    waited = time.perf_counter() - t0
    assert st.seq == 5 and STATE_WAIT_S - 0.01 <= waited < STATE_WAIT_S + 0.5
    vi, _ = _vi()
    assert vi.answered_state(0) is None  # no state at all: the frame is not forwarded
