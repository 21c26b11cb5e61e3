"""MCAP recordings of the wire: one JSON channel per topic, each with its message's JSON Schema.

An MCAP file (https://mcap.dev) holds the messages of every topic with their schemas; Foxglove
opens it as it is (File > Open, or drag the file in): the Raw Messages and Plot panels read the
JSON fields (``ecoacc/state.v_mps``...), the timeline is the wall clock at reception
(``log_time``), and ``publish_time`` is the message's own ``wall_ns``. The simulation clock is the
payload's ``stamp_s``.

Schemas: every ecoacc message has its own JSON Schema (``ecoacc.EgoState``, ...; schema encoding
``jsonschema``, message encoding ``json``). None of Foxglove's well-known schemas fits them:
``foxglove.Log`` is a text log line, ``foxglove.PoseInFrame``/``FrameTransform`` are 3-D poses,
and there is no well-known schema for a vehicle's longitudinal state, a radar track, a signal's
timing or a CAN frame. CAN frames from the gateway are recorded as ``ecoacc.CanFrame`` (id, dlc,
data as hex, timestamp).

The recorder writes ``<path>.tmp`` and renames it to ``path`` on :meth:`McapRecorder.close`: a run
that stops early leaves no half-written ``.mcap``.
"""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ecoacc.errors import SimulatorError
from ecoacc.sil.bus import SilBus
from ecoacc.sil.can import CanFrame
from ecoacc.sil.messages import BY_SCHEMA, Message, WireError, topic_key

PROFILE = ""  # no ROS profile: plain JSON channels
CAN_FRAME_SCHEMA = "ecoacc.CanFrame"
CAN_FRAME_JSON_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema", "$id": CAN_FRAME_SCHEMA, "title": CAN_FRAME_SCHEMA,
    "description": "One CAN frame carried by the CAN-over-Zenoh gateway.",
    "type": "object", "additionalProperties": False,
    "required": ["arbitration_id", "dlc", "data", "timestamp_s", "channel", "is_extended_id"],
    "properties": {
        "arbitration_id": {"type": "integer", "minimum": 0, "description": "CAN id"},
        "dlc": {"type": "integer", "minimum": 0, "maximum": 64, "description": "data bytes"},
        "data": {"type": "string", "pattern": "^([0-9A-F]{2})*$", "description": "data bytes as hex"},
        "timestamp_s": {"type": "number", "description": "sender's timestamp [s]"},
        "channel": {"type": "string"},
        "is_extended_id": {"type": "boolean"},
    },
}


def _mcap() -> tuple[Any, Any]:
    try:
        from mcap import reader, writer
    except ImportError as e:  # pragma: no cover - the sil extra is installed in the test environment
        raise SimulatorError("MCAP recording needs the mcap package: pip install 'ecoacc[sil]'") from e
    return reader, writer


def can_frame_json(frame: CanFrame) -> bytes:
    """The JSON payload of a CAN frame in a recording (schema ``ecoacc.CanFrame``)."""
    return json.dumps({"arbitration_id": frame.arbitration_id, "dlc": frame.dlc, "data": frame.data.hex().upper(),
                       "timestamp_s": frame.timestamp_s, "channel": frame.channel,
                       "is_extended_id": frame.is_extended_id}, sort_keys=True, separators=(",", ":")).encode()


class McapRecorder:
    """Writes messages to an MCAP file, one channel per topic (registered on first use).

    Parameters
    ----------
    path : path
        The ``.mcap`` file (written as ``<path>.tmp`` until :meth:`close`).
    metadata : dict of str to str, optional
        Recorded as the MCAP metadata record ``ecoacc`` (the run's scenario, options, command).
    """

    def __init__(self, path: str | Path, *, metadata: dict[str, str] | None = None) -> None:
        from ecoacc import __version__

        _, writer = _mcap()
        self.path = Path(path)
        self._tmp = self.path.with_name(self.path.name + ".tmp")
        self._file = open(self._tmp, "wb")  # noqa: SIM115 - closed in close()
        self._writer = writer.Writer(self._file)
        self._writer.start(profile=PROFILE, library=f"ecoacc {__version__}")
        if metadata:
            self._writer.add_metadata("ecoacc", {str(k): str(v) for k, v in metadata.items()})
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._seq: dict[str, int] = {}
        self._lock = threading.Lock()
        self.count = 0
        self._closed = False

    def _channel(self, key: str, schema_name: str, schema: dict) -> int:
        ch = self._channels.get(key)
        if ch is None:
            sid = self._schemas.get(schema_name)
            if sid is None:
                sid = self._writer.register_schema(
                    name=schema_name, encoding="jsonschema",
                    data=json.dumps(schema, sort_keys=True, separators=(",", ":")).encode())
                self._schemas[schema_name] = sid
            ch = self._writer.register_channel(topic=key, message_encoding="json", schema_id=sid)
            self._channels[key] = ch
        return ch

    def _add(self, key: str, schema_name: str, schema: dict, data: bytes, publish_ns: int, sequence: int,
             log_ns: int | None) -> None:
        with self._lock:
            if self._closed:
                raise SimulatorError(f"the recording {self.path} is closed")
            ch = self._channel(key, schema_name, schema)
            self._writer.add_message(channel_id=ch, log_time=time.time_ns() if log_ns is None else log_ns,
                                     data=data, publish_time=publish_ns, sequence=sequence & 0xFFFFFFFF)
            self.count += 1

    def write(self, topic: str, msg: Message, *, log_time_ns: int | None = None) -> None:
        """Record ``msg`` on ``ecoacc/<topic>`` (log time: now, or ``log_time_ns``)."""
        self._add(topic_key(topic), msg.schema_name(), type(msg).json_schema(), msg.to_bytes(), msg.wall_ns,
                  msg.seq, log_time_ns)

    def write_can(self, topic: str, frame: CanFrame, *, log_time_ns: int | None = None) -> None:
        """Record a CAN frame on ``ecoacc/<topic>`` (e.g. ``can/vcan0``)."""
        key = topic_key(topic)
        with self._lock:
            seq = self._seq.get(key, 0)
            self._seq[key] = seq + 1
        self._add(key, CAN_FRAME_SCHEMA, CAN_FRAME_JSON_SCHEMA, can_frame_json(frame),
                  int(frame.timestamp_s * 1e9), seq, log_time_ns)

    def record(self, bus: SilBus, topic: str, message_type: type[Message]) -> None:
        """Record every valid message of ``topic`` the bus receives from now on."""
        bus.subscribe(topic, message_type, lambda m: self.write(topic, m))

    def record_can(self, bus: SilBus, channel: str = "vcan0") -> None:
        """Record every frame the CAN gateways publish on ``ecoacc/can/<channel>``."""
        topic = f"can/{channel}"
        bus.subscribe_bytes(topic, lambda p: self.write_can(topic, CanFrame.from_gateway_bytes(p, channel)[0]))

    def close(self) -> None:
        """Finish the file (summary and index) and rename it into place (idempotent)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._writer.finish()
            self._file.close()
            os.replace(self._tmp, self.path)

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class TopicSummary:
    """One channel of a recording: its schema, message count and rate over its log times."""

    topic: str
    schema: str
    count: int
    first_ns: int
    last_ns: int

    @property
    def rate_hz(self) -> float:
        """Messages per second between the first and the last (0 for fewer than two)."""
        span_s = (self.last_ns - self.first_ns) * 1e-9
        return (self.count - 1) / span_s if self.count > 1 and span_s > 0 else 0.0


def summarize(path: str | Path) -> dict[str, TopicSummary]:
    """Per topic of the MCAP file: schema, count, first and last log time (read from its messages)."""
    reader, _ = _mcap()
    out: dict[str, list] = {}
    with open(path, "rb") as f:
        for schema, channel, message in reader.make_reader(f).iter_messages():
            row = out.setdefault(channel.topic, [schema.name if schema else "", 0, message.log_time, message.log_time])
            row[1] += 1
            row[2] = min(row[2], message.log_time)
            row[3] = max(row[3], message.log_time)
    return {t: TopicSummary(t, *row) for t, row in sorted(out.items())}


def iter_messages(path: str | Path) -> Iterator[tuple[str, Message | dict]]:
    """``(topic, message)`` for each record of the file, in log-time order: ecoacc messages decoded
    (:class:`WireError` if one does not decode), CAN frames and others as their JSON object."""
    reader, _ = _mcap()
    with open(path, "rb") as f:
        for schema, channel, message in reader.make_reader(f).iter_messages(log_time_order=True):
            cls = BY_SCHEMA.get(schema.name if schema else "")
            if cls is not None:
                yield channel.topic, cls.from_bytes(message.data)
            else:
                try:
                    yield channel.topic, json.loads(message.data)
                except ValueError as e:
                    raise WireError(f"{channel.topic}: a record that is not JSON ({e})") from None
