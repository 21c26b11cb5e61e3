"""The CAN side of the wire: ecoacc's DBC frames, their counter and CRC, a link, a logger, a gateway.

Two classic CAN frames (8 bytes, 20 ms cycle) are defined in ``ecoacc/data/can/ecoacc.dbc``:
``ECOACC_ACCEL_CMD`` (0x2A0, ACC -> vehicle interface: acceleration request, jerk limits, stop
request, enable, source, optional wheel torque) and ``ECOACC_VEHICLE_STATUS`` (0x2B0, vehicle
interface -> ACC: speed, acceleration, status, standstill). Both end with a 4-bit rolling
``COUNTER`` (bits 48..51) and an 8-bit ``CHECKSUM`` (byte 7).

Checksum
    CRC-8/SAE-J1850 (polynomial 0x1D, initial value 0xFF, final XOR 0xFF, not reflected; check
    value 0x4B for ASCII ``123456789``) over the arbitration id's low byte, its high byte and data
    bytes 0..6. The id in the CRC (the *data id* of AUTOSAR E2E) makes a frame whose bytes were
    put on the wrong id fail.
Counter
    +1 mod 16 per frame sent. A receiver refuses a repeated counter (``repeated_counter``: a
    stuck sender), accepts a jump of up to ``MAX_LOST_FRAMES + 1`` with the frames in between
    counted as lost (``ok_some_lost``), and refuses a larger jump (``wrong_sequence``; the next
    frame is compared with it, so the link resynchronises).
Ranges
    Encoding refuses a value outside its signal's DBC range (``out_of_range``) instead of clipping
    it; decoding refuses a raw value outside it.

:class:`CanLink` sends and receives these frames over a python-can bus (``interface="virtual"``:
python-can's in-process bus; ``"socketcan"`` on a Linux machine with a real or ``vcan`` device:
configuration only). A receive that sees no frame within the timeout returns ``timed_out`` (the
vehicle interface's watchdog); a send the bus refuses puts the link in ``bus_off`` until
:meth:`CanLink.recover`. :class:`CandumpLogger` writes every frame in candump's log format.
:class:`CanGateway` carries a CAN channel over the Zenoh bus (``ecoacc/can/<channel>``), so that
nodes in separate processes share one CAN (a CAN-over-IP gateway; the payload layout is in
docs/sil.md).
"""

from __future__ import annotations

import dataclasses
import functools
import os
import secrets
import struct
import threading
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from ecoacc.errors import ConfigError, SimulatorError
from ecoacc.sil.bus import SilBus
from ecoacc.sil.messages import COMMAND_SOURCES, Command, WireError

COMMAND_FRAME = "ECOACC_ACCEL_CMD"
STATUS_FRAME = "ECOACC_VEHICLE_STATUS"
VEHICLE_STATES = ("standby", "active", "override", "fault", "safe_stop")  # VI_STATUS, by value
COUNTER_MODULO = 16  # 4-bit rolling counter
MAX_LOST_FRAMES = 4  # frames a counter jump may skip and still be accepted (80 ms at the 20 ms cycle)
CAN_INTERFACES = ("virtual", "socketcan")
CRC8_POLY, CRC8_INIT, CRC8_XOR_OUT = 0x1D, 0xFF, 0xFF  # CRC-8/SAE-J1850
DEFAULT_TIMEOUT_S = 0.1  # [s] five 20 ms cycles without a valid frame: timed out
GATEWAY_VERSION = 1
# gateway payload header: version, origin id, gateway seq, timestamp [s], arbitration id, flags, dlc
_GW_HEADER = struct.Struct("<BQIdIBB")
_GW_EXTENDED, _GW_REMOTE, _GW_ERROR, _GW_FD = 1, 2, 4, 8


def _can() -> Any:
    try:
        import can
    except ImportError as e:  # pragma: no cover - the sil extra is installed in the test environment
        raise SimulatorError("the SIL CAN link needs python-can: pip install 'ecoacc[sil]'") from e
    return can


@functools.cache
def load_dbc() -> Any:
    """The cantools database of ``ecoacc/data/can/ecoacc.dbc`` (loaded once)."""
    try:
        import cantools
    except ImportError as e:  # pragma: no cover
        raise SimulatorError("the SIL CAN frames need cantools: pip install 'ecoacc[sil]'") from e
    text = resources.files("ecoacc").joinpath("data/can/ecoacc.dbc").read_text("utf-8")
    return cantools.database.load_string(text, database_format="dbc")


def crc8_sae_j1850(data: bytes) -> int:
    """CRC-8/SAE-J1850 of ``data`` (poly 0x1D, init 0xFF, xorout 0xFF, MSB first)."""
    crc = CRC8_INIT
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ CRC8_POLY) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ CRC8_XOR_OUT


def frame_checksum(arbitration_id: int, data: bytes) -> int:
    """The CHECKSUM byte of a frame: CRC-8 of id low byte, id high byte and ``data[0:7]``."""
    return crc8_sae_j1850(bytes((arbitration_id & 0xFF, (arbitration_id >> 8) & 0xFF)) + bytes(data[:7]))


# -- frames and their content ---------------------------------------------------------------------
@dataclass(frozen=True)
class CanFrame:
    """One CAN frame as it travels (python-can's Message without its bus)."""

    arbitration_id: int
    data: bytes
    timestamp_s: float = 0.0  # when it was sent (the sender's wall clock, as python-can stamps it) [s]
    channel: str = "vcan0"
    is_extended_id: bool = False
    is_remote_frame: bool = False
    is_error_frame: bool = False
    is_fd: bool = False

    @property
    def dlc(self) -> int:
        return len(self.data)

    @classmethod
    def from_message(cls, msg: Any, channel: str | None = None) -> CanFrame:
        return cls(arbitration_id=msg.arbitration_id, data=bytes(msg.data), timestamp_s=float(msg.timestamp or 0.0),
                   channel=str(channel if channel is not None else (msg.channel or "vcan0")),
                   is_extended_id=bool(msg.is_extended_id), is_remote_frame=bool(msg.is_remote_frame),
                   is_error_frame=bool(msg.is_error_frame), is_fd=bool(msg.is_fd))

    def to_message(self, *, is_rx: bool = True) -> Any:
        return _can().Message(arbitration_id=self.arbitration_id, data=self.data, timestamp=self.timestamp_s,
                              channel=self.channel, is_extended_id=self.is_extended_id,
                              is_remote_frame=self.is_remote_frame, is_error_frame=self.is_error_frame,
                              is_fd=self.is_fd, is_rx=is_rx, dlc=self.dlc)

    def to_gateway_bytes(self, origin: int, seq: int) -> bytes:
        """The gateway payload: header (see docs/sil.md) then the data bytes."""
        flags = (_GW_EXTENDED * self.is_extended_id) | (_GW_REMOTE * self.is_remote_frame) | (
            _GW_ERROR * self.is_error_frame) | (_GW_FD * self.is_fd)
        return _GW_HEADER.pack(GATEWAY_VERSION, origin, seq & 0xFFFFFFFF, self.timestamp_s, self.arbitration_id,
                               flags, self.dlc) + self.data

    @classmethod
    def from_gateway_bytes(cls, payload: bytes, channel: str) -> tuple[CanFrame, int, int]:
        """``(frame, origin, seq)`` of a gateway payload (WireError if it is not one)."""
        if len(payload) < _GW_HEADER.size:
            raise WireError(f"can/{channel}: a gateway payload of {len(payload)} bytes; at least {_GW_HEADER.size}")
        version, origin, seq, ts, arb, flags, dlc = _GW_HEADER.unpack_from(payload)
        data = payload[_GW_HEADER.size:]
        if version != GATEWAY_VERSION:
            raise WireError(f"can/{channel}: gateway version {version}; this gateway reads {GATEWAY_VERSION}")
        if dlc != len(data) or dlc > (64 if flags & _GW_FD else 8):
            raise WireError(f"can/{channel}: dlc {dlc} with {len(data)} data bytes")
        return cls(arbitration_id=arb, data=bytes(data), timestamp_s=ts, channel=channel,
                   is_extended_id=bool(flags & _GW_EXTENDED), is_remote_frame=bool(flags & _GW_REMOTE),
                   is_error_frame=bool(flags & _GW_ERROR), is_fd=bool(flags & _GW_FD)), origin, seq


@dataclass(frozen=True)
class CommandFrame:
    """The content of ``ECOACC_ACCEL_CMD`` in SI units (a :class:`Command` without its header)."""

    accel_mps2: float
    jerk_upper_mps3: float
    jerk_lower_mps3: float
    stop_request: bool
    enable: bool
    source: str
    wheel_torque_nm: float | None
    state_echo: int = 0  # the seq mod 16 of the state the command answers (STATE_ECHO)

    @classmethod
    def of(cls, cmd: Command) -> CommandFrame:
        return cls(accel_mps2=cmd.accel_mps2, jerk_upper_mps3=cmd.jerk_upper_mps3,
                   jerk_lower_mps3=cmd.jerk_lower_mps3, stop_request=cmd.stop_request, enable=cmd.enable,
                   source=cmd.source, wheel_torque_nm=cmd.wheel_torque_nm)

    def to_command(self, *, seq: int, stamp_s: float) -> Command:
        return Command(seq=seq, stamp_s=stamp_s, accel_mps2=self.accel_mps2, source=self.source,
                       enable=self.enable, stop_request=self.stop_request, jerk_upper_mps3=self.jerk_upper_mps3,
                       jerk_lower_mps3=self.jerk_lower_mps3, wheel_torque_nm=self.wheel_torque_nm)


@dataclass(frozen=True)
class VehicleStatus:
    """The content of ``ECOACC_VEHICLE_STATUS`` in SI units."""

    v_mps: float
    a_mps2: float
    state: str  # one of VEHICLE_STATES
    standstill: bool

    def __post_init__(self) -> None:
        if self.state not in VEHICLE_STATES:
            raise ConfigError("VehicleStatus.state", self.state, "one of " + ", ".join(VEHICLE_STATES))


@dataclass(frozen=True)
class FrameResult:
    """The outcome of encoding, decoding, sending or receiving one frame.

    ``status``: ``ok``, ``ok_some_lost`` (accepted, ``lost`` frames missing before it),
    ``out_of_range``, ``bad_checksum``, ``repeated_counter``, ``wrong_sequence``, ``wrong_length``,
    ``unknown_id``, ``timed_out`` or ``bus_off``. ``value``: the frame's content when accepted.
    """

    status: str
    message: str = ""
    frame: CanFrame | None = None
    value: CommandFrame | VehicleStatus | None = None
    counter: int | None = None
    lost: int = 0

    @property
    def ok(self) -> bool:
        return self.status in ("ok", "ok_some_lost")


def check_counter(counter: int, last: int | None) -> tuple[str, int]:
    """``(status, lost)`` of a received rolling counter after ``last`` (None: the first frame)."""
    if last is None:
        return "ok", 0
    step = (counter - last) % COUNTER_MODULO
    if step == 0:
        return "repeated_counter", 0
    if step == 1:
        return "ok", 0
    if step <= MAX_LOST_FRAMES + 1:
        return "ok_some_lost", step - 1
    return "wrong_sequence", step - 1


def _encode(name: str, values: dict[str, float | int], counter: int, channel: str) -> FrameResult:
    import cantools

    if isinstance(counter, bool) or not isinstance(counter, int) or not 0 <= counter < COUNTER_MODULO:
        raise ConfigError("counter", counter, f"an integer in [0, {COUNTER_MODULO - 1}]")
    msg = load_dbc().get_message_by_name(name)
    try:
        data = bytearray(msg.encode({**values, "COUNTER": counter, "CHECKSUM": 0}, scaling=True, strict=True))
    except cantools.database.EncodeError as e:
        return FrameResult("out_of_range", f"{name}: {e}")
    data[7] = frame_checksum(msg.frame_id, data)
    return FrameResult("ok", "", CanFrame(arbitration_id=msg.frame_id, data=bytes(data), timestamp_s=time.time(),
                                          channel=channel), counter=counter)


def _decode(name: str, frame: CanFrame, last_counter: int | None) -> tuple[FrameResult, dict | None]:
    msg = load_dbc().get_message_by_name(name)
    if frame.arbitration_id != msg.frame_id or frame.is_extended_id:
        return FrameResult("unknown_id", f"{name}: id 0x{frame.arbitration_id:X}; expected 0x{msg.frame_id:X}",
                           frame), None
    if frame.dlc != msg.length:
        return FrameResult("wrong_length", f"{name}: {frame.dlc} bytes; expected {msg.length}", frame), None
    expected = frame_checksum(msg.frame_id, frame.data)
    if frame.data[7] != expected:
        return FrameResult("bad_checksum", f"{name}: checksum 0x{frame.data[7]:02X}; computed 0x{expected:02X}",
                           frame), None
    values = msg.decode(frame.data, decode_choices=False, scaling=True)
    for sig in msg.signals:
        x = values[sig.name]
        if (sig.minimum is not None and x < sig.minimum - 1e-9) or (sig.maximum is not None and x > sig.maximum + 1e-9):
            return FrameResult("out_of_range", f"{name}.{sig.name}: {x} outside [{sig.minimum}, {sig.maximum}]",
                               frame), None
    counter = int(values["COUNTER"])
    status, lost = check_counter(counter, last_counter)
    if status in ("repeated_counter", "wrong_sequence"):
        return FrameResult(status, f"{name}: counter {counter} after {last_counter}", frame, counter=counter,
                           lost=lost), None
    return FrameResult(status, "", frame, counter=counter, lost=lost), values


def encode_command(cmd: Command | CommandFrame, counter: int, *, channel: str = "vcan0",
                   state_seq: int | None = None) -> FrameResult:
    """The ``ECOACC_ACCEL_CMD`` frame of ``cmd`` with rolling ``counter`` (``out_of_range``: not sent).

    ``state_seq``: the seq of the state message the command answers, sent mod 16 as
    ``STATE_ECHO`` (None: the frame's own ``state_echo``, 0 for a :class:`Command`)."""
    c = CommandFrame.of(cmd) if isinstance(cmd, Command) else cmd
    if state_seq is not None:
        if isinstance(state_seq, bool) or not isinstance(state_seq, int) or state_seq < 0:
            raise ConfigError("state_seq", state_seq, "a message seq (an integer >= 0)")
        c = dataclasses.replace(c, state_echo=state_seq % COUNTER_MODULO)
    values = {"ACCEL_REQ": c.accel_mps2, "JERK_UPPER_LIMIT": c.jerk_upper_mps3,
              "JERK_LOWER_LIMIT": c.jerk_lower_mps3, "STOP_REQ": int(c.stop_request), "ACC_ENABLE": int(c.enable),
              "TORQUE_REQ_VALID": int(c.wheel_torque_nm is not None), "CMD_SOURCE": COMMAND_SOURCES.index(c.source),
              "WHEEL_TORQUE_REQ": 0.0 if c.wheel_torque_nm is None else c.wheel_torque_nm,
              "STATE_ECHO": c.state_echo}
    return _encode(COMMAND_FRAME, values, counter, channel)


def decode_command(frame: CanFrame, last_counter: int | None = None) -> FrameResult:
    """The command in ``frame``, checked: id, length, checksum, ranges, counter after ``last_counter``."""
    res, v = _decode(COMMAND_FRAME, frame, last_counter)
    if v is None:
        return res
    value = CommandFrame(accel_mps2=float(v["ACCEL_REQ"]), jerk_upper_mps3=float(v["JERK_UPPER_LIMIT"]),
                         jerk_lower_mps3=float(v["JERK_LOWER_LIMIT"]), stop_request=bool(v["STOP_REQ"]),
                         enable=bool(v["ACC_ENABLE"]), source=COMMAND_SOURCES[int(v["CMD_SOURCE"])],
                         wheel_torque_nm=float(v["WHEEL_TORQUE_REQ"]) if v["TORQUE_REQ_VALID"] else None,
                         state_echo=int(v["STATE_ECHO"]))
    return FrameResult(res.status, res.message, frame, value, res.counter, res.lost)


def encode_status(status: VehicleStatus, counter: int, *, channel: str = "vcan0") -> FrameResult:
    """The ``ECOACC_VEHICLE_STATUS`` frame of ``status`` with rolling ``counter``."""
    values = {"VEHICLE_SPEED": status.v_mps, "LONG_ACCEL": status.a_mps2,
              "VI_STATUS": VEHICLE_STATES.index(status.state), "STANDSTILL": int(status.standstill)}
    return _encode(STATUS_FRAME, values, counter, channel)


def decode_status(frame: CanFrame, last_counter: int | None = None) -> FrameResult:
    """The vehicle status in ``frame``, checked like :func:`decode_command`."""
    res, v = _decode(STATUS_FRAME, frame, last_counter)
    if v is None:
        return res
    value = VehicleStatus(v_mps=float(v["VEHICLE_SPEED"]), a_mps2=float(v["LONG_ACCEL"]),
                          state=VEHICLE_STATES[int(v["VI_STATUS"])], standstill=bool(v["STANDSTILL"]))
    return FrameResult(res.status, res.message, frame, value, res.counter, res.lost)


# -- the candump log ------------------------------------------------------------------------------
class CandumpLogger:
    """Every frame given to it, one candump log line each: ``(1712345678.123456) vcan0 2A0#...``.

    python-can's ``CanutilsLogWriter`` writes the lines (with its ``R``/``T`` direction mark);
    ``candump -l``, ``canplayer`` and python-can's ``CanutilsLogReader`` read them. The log is
    written to ``<path>.tmp`` and renamed to ``path`` on :meth:`close`.
    """

    def __init__(self, path: str | Path, channel: str = "vcan0") -> None:
        self.path = Path(path)
        self._tmp = self.path.with_name(self.path.name + ".tmp")
        self._writer = _can().CanutilsLogWriter(self._tmp, channel=channel)
        self._lock = threading.Lock()
        self.count = 0

    def log(self, frame: CanFrame, *, is_rx: bool = True) -> None:
        with self._lock:
            self._writer.on_message_received(frame.to_message(is_rx=is_rx))
            self.count += 1

    def close(self) -> None:
        with self._lock:
            if self._writer is None:
                return
            self._writer.stop()
            self._writer = None
            os.replace(self._tmp, self.path)


# -- the link ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CanLinkConfig:
    """A CAN channel and how to open it.

    Attributes
    ----------
    channel : str
        ``vcan0``, ``can0``, ...: the python-can channel (a virtual channel's name in process).
    interface : str
        ``virtual`` (python-can's in-process bus: tests, one process) or ``socketcan`` (Linux).
    timeout_s : float
        A receive that sees no frame for this long returns ``timed_out`` [s].
    """

    channel: str = "vcan0"
    interface: str = "virtual"
    timeout_s: float = DEFAULT_TIMEOUT_S

    def __post_init__(self) -> None:
        if self.interface not in CAN_INTERFACES:
            raise ConfigError("can.interface", self.interface, "one of " + ", ".join(CAN_INTERFACES))
        if not self.channel or "/" in self.channel or " " in self.channel:
            raise ConfigError("can.channel", self.channel, "a channel name like 'vcan0'")
        if not self.timeout_s > 0.0:
            raise ConfigError("can.timeout_s", self.timeout_s, "a timeout > 0 s")

    def open_bus(self) -> Any:
        can = _can()
        try:
            return can.Bus(interface=self.interface, channel=self.channel)
        except (can.CanError, OSError) as e:
            raise SimulatorError(f"cannot open CAN {self.interface}:{self.channel}: {e}") from None


class CanLink:
    """A node's end of a CAN channel: send and receive ecoacc's frames, checked and logged.

    Parameters
    ----------
    config : CanLinkConfig
        Channel, interface and receive timeout.
    log_path : path, optional
        A candump log of every frame sent or received on this link.
    """

    def __init__(self, config: CanLinkConfig = CanLinkConfig(), *, log_path: str | Path | None = None) -> None:
        self.config = config
        self._bus = config.open_bus()
        self._log = None if log_path is None else CandumpLogger(log_path, config.channel)
        self._tx_counter: dict[int, int] = {}
        self._rx_counter: dict[int, int] = {}
        self.state = "active"  # or "bus_off"
        self.sent = self.received = self.rejected = self.lost = self.timeouts = 0
        self.last_valid_s: float | None = None  # time.monotonic() of the last accepted frame

    @property
    def bus(self) -> Any:
        """The python-can bus under the link."""
        return self._bus

    def _next_counter(self, frame_id: int) -> int:
        c = self._tx_counter.get(frame_id, -1) + 1
        return c % COUNTER_MODULO

    def send_command(self, cmd: Command | CommandFrame, *, state_seq: int | None = None) -> FrameResult:
        """Encode and send ``cmd`` with the next rolling counter (``state_seq``: see :func:`encode_command`)."""
        frame_id = load_dbc().get_message_by_name(COMMAND_FRAME).frame_id
        return self._send_encoded(frame_id, encode_command(cmd, self._next_counter(frame_id),
                                                           channel=self.config.channel, state_seq=state_seq))

    def lose_command_frame(self) -> None:
        """Use up the next command counter without sending: a frame lost on the wire (a fault
        injection), which the receiver sees as a counter jump."""
        frame_id = load_dbc().get_message_by_name(COMMAND_FRAME).frame_id
        self._tx_counter[frame_id] = self._next_counter(frame_id)

    def send_status(self, status: VehicleStatus) -> FrameResult:
        """Encode and send ``status`` with the next rolling counter."""
        frame_id = load_dbc().get_message_by_name(STATUS_FRAME).frame_id
        return self._send_encoded(frame_id, encode_status(status, self._next_counter(frame_id),
                                                          channel=self.config.channel))

    def _send_encoded(self, frame_id: int, res: FrameResult) -> FrameResult:
        if not res.ok or res.frame is None:
            return res
        sent = self.send_frame(res.frame)
        if sent.ok:
            self._tx_counter[frame_id] = res.counter  # type: ignore[assignment]
        return FrameResult(sent.status, sent.message, sent.frame, res.value, res.counter)

    def send_frame(self, frame: CanFrame) -> FrameResult:
        """Send ``frame`` as it is (``bus_off``: the bus refused it; nothing is sent until recover)."""
        if self.state == "bus_off":
            return FrameResult("bus_off", "the link is bus-off; call recover()", frame)
        can = _can()
        msg = frame.to_message(is_rx=False)
        try:
            self._bus.send(msg)
        except can.CanError as e:
            self.state = "bus_off"
            return FrameResult("bus_off", f"send refused: {e}", frame)
        if self._log is not None:
            self._log.log(frame, is_rx=False)
        self.sent += 1
        return FrameResult("ok", "", frame)

    def recover(self) -> None:
        """Leave bus-off: reopen the bus (a controller's recovery after bus-off)."""
        try:
            self._bus.shutdown()
        except Exception:  # noqa: BLE001 - a bus in error may fail to shut down; it is replaced anyway
            pass
        self._bus = self.config.open_bus()
        self.state = "active"

    def receive(self, timeout_s: float | None = None) -> FrameResult:
        """The next frame on the bus, decoded and checked, or ``timed_out`` after ``timeout_s``.

        Frames of the two DBC ids are decoded (their counters are checked per id); any other id
        is ``unknown_id``.
        """
        can = _can()
        timeout = self.config.timeout_s if timeout_s is None else timeout_s
        try:
            msg = self._bus.recv(timeout=timeout)
        except can.CanError as e:
            self.state = "bus_off"
            return FrameResult("bus_off", f"receive failed: {e}")
        if msg is None:
            self.timeouts += 1
            return FrameResult("timed_out", f"no frame within {timeout} s")
        frame = CanFrame.from_message(msg, self.config.channel)
        if self._log is not None:
            self._log.log(frame, is_rx=True)
        db = load_dbc()
        decode = {db.get_message_by_name(COMMAND_FRAME).frame_id: decode_command,
                  db.get_message_by_name(STATUS_FRAME).frame_id: decode_status}.get(frame.arbitration_id)
        if decode is None:
            self.rejected += 1
            return FrameResult("unknown_id", f"id 0x{frame.arbitration_id:X} is not in ecoacc.dbc", frame)
        res = decode(frame, self._rx_counter.get(frame.arbitration_id))
        if res.counter is not None and res.status != "repeated_counter":
            self._rx_counter[frame.arbitration_id] = res.counter
        if res.ok:
            self.received += 1
            self.lost += res.lost
            self.last_valid_s = time.monotonic()
        else:
            self.rejected += 1
        return res

    def seconds_since_valid(self) -> float:
        """Time since the last accepted frame [s] (inf: none yet)."""
        return float("inf") if self.last_valid_s is None else time.monotonic() - self.last_valid_s

    def close(self) -> None:
        """Shut the bus down and close the log (renamed into place)."""
        try:
            self._bus.shutdown()
        finally:
            if self._log is not None:
                self._log.close()

    def __enter__(self) -> CanLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# -- the gateway ------------------------------------------------------------------------------------
class CanGateway:
    """Carries one CAN channel over the Zenoh bus as ``ecoacc/can/<channel>``, both ways.

    Frames seen on the local CAN bus are published; frames published by other sessions' gateways
    are put on the local bus. Each payload carries the gateway's origin id and its own sequence
    number, so a receiving gateway counts lost frames per origin (:attr:`dropped`).
    """

    def __init__(self, bus: SilBus, config: CanLinkConfig = CanLinkConfig()) -> None:
        can = _can()
        self.config = config
        self.topic = f"can/{config.channel}"
        self._sil = bus
        self._can = config.open_bus()
        self._origin = secrets.randbits(64)
        self._seq = 0
        self._last_seq: dict[int, int] = {}
        self._lock = threading.Lock()
        self.to_zenoh = self.to_can = self.dropped = 0
        self._closed = False
        bus.subscribe_bytes(self.topic, self._from_zenoh, remote_only=True)
        self._notifier = can.Notifier(self._can, [self._from_can], timeout=0.05)

    def _from_can(self, msg: Any) -> None:
        frame = CanFrame.from_message(msg, self.config.channel)
        with self._lock:
            seq = self._seq
            self._seq += 1
            self._sil.publish_bytes(self.topic, frame.to_gateway_bytes(self._origin, seq), remote_only=True)
            self.to_zenoh += 1

    def _from_zenoh(self, payload: bytes) -> None:
        if self._closed:
            return
        frame, origin, seq = CanFrame.from_gateway_bytes(payload, self.config.channel)
        with self._lock:
            last = self._last_seq.get(origin)
            if last is not None:
                self.dropped += max((seq - last - 1) % 2**32, 0)
            self._last_seq[origin] = seq
        self._can.send(frame.to_message(is_rx=False))
        with self._lock:
            self.to_can += 1

    def close(self) -> None:
        """Stop forwarding (idempotent); the Zenoh session stays open (its owner closes it)."""
        if self._closed:
            return
        self._closed = True
        self._notifier.stop()
        self._can.shutdown()

    def __enter__(self) -> CanGateway:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
