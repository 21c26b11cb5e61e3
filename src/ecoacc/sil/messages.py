"""The messages of the wire: typed, versioned, stamped with one clock, JSON with a JSON Schema.

Every message is a frozen dataclass with SI units in its field names and three header fields:

``seq``
    The publisher's sequence number on the message's topic (0, 1, 2, ...): a receiver counts a
    gap as dropped messages.
``stamp_s``
    The simulation clock [s]: the time the message describes (the ego state's ``t_s``, the
    command's step). Every node runs on this one clock; SPaT end times are instants of it too.
``wall_ns``
    The wall clock (``time.time_ns()``) when the message was made [ns]: receivers measure the
    transport latency with it; nothing in the loop depends on it.

On the wire a message is one compact JSON object: its fields plus ``"schema"`` (e.g.
``"ecoacc.EgoState"``) and ``"version"`` (the class's ``SCHEMA_VERSION``), keys sorted, no
spaces, no NaN or infinity (an unknown value is ``null``). The encoding is deterministic and
exact: ``from_bytes(m.to_bytes()) == m`` and ``from_bytes(b).to_bytes() == b`` for every ``b``
made by ``to_bytes`` (floats are written with Python's shortest round-trip repr).

A receiver that gets bytes of another schema version raises :class:`SchemaVersionError`; any
other bad input (not JSON, a missing or unknown field, a wrong type, a value outside its range)
raises :class:`MalformedMessageError`. Both are :class:`WireError` (a ``ValueError``): the bus
counts them as malformed and drops the message, it does not stop.

SPaT carries the facts of the J2735 ``TimeChangeDetails`` (:mod:`ecoacc.v2i.j2735`): the phase,
the start and the earliest, latest and most likely end of the current phase, and the
``TimeIntervalConfidence`` class of the likely end, as instants of the simulation clock (exact
floats; :meth:`Spat.to_j2735` gives the standard's own TimeMarks at 0.1 s).
"""

from __future__ import annotations

import json
import math
import time
import types
import typing
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from ecoacc.errors import ConfigError, EcoAccError
from ecoacc.models.observation import RadarTrack as ObservedRadar
from ecoacc.models.observation import SpatMessage
from ecoacc.models.signals import Phase
from ecoacc.v2i import j2735

TOPIC_PREFIX = "ecoacc"  # every key of the wire is ecoacc/<topic>
SCHEMA_PREFIX = "ecoacc."  # JSON Schema / MCAP schema names: ecoacc.<Class>
PHASES = ("green", "yellow", "red")  # ecoacc's phases (J2735 MovementPhaseState in docs/sil.md)
NODE_STATES = ("starting", "running", "degraded", "stopping", "fault")
# who made a command: the ACC's sources (ecoacc.control.controller), the vehicle interface's
# watchdog (a safe stop), or nobody (the interface holds the vehicle)
COMMAND_SOURCES = ("none", "mpc", "shifted", "braking", "watchdog")
CONFIDENCE_CLASSES = len(j2735.CONFIDENCE_PROBABILITY)  # J2735 TimeIntervalConfidence 0..15
_INT64_MAX = 2**63 - 1


class WireError(EcoAccError, ValueError):
    """Bytes that are not a message of the expected type and version (the receiver drops them)."""


class MalformedMessageError(WireError):
    """Bytes that do not decode to a valid message: the field, the value and what is allowed."""

    def __init__(self, schema: str, field: str, value: object, allowed: str) -> None:
        self.schema, self.field, self.value, self.allowed = schema, field, value, allowed
        super().__init__(f"{schema}.{field}: got {_short(value)}; allowed: {allowed}")


class SchemaVersionError(WireError):
    """A message of another schema version than this receiver's."""

    def __init__(self, schema: str, got: object, expected: int) -> None:
        self.schema, self.got, self.expected = schema, got, expected
        super().__init__(f"{schema}: schema version {got!r} received; this receiver reads version {expected}")


def _short(value: object, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def topic_key(topic: str) -> str:
    """The Zenoh key of ``topic``: ``ecoacc/<topic>`` (a key already under ``ecoacc/`` is kept)."""
    if not topic or topic.startswith("/") or topic.endswith("/") or any(c in topic for c in "*$?#"):
        raise ConfigError("topic", topic,
                          "a key like 'state' or 'ecoacc/state' (no wildcards, no leading or trailing /)")
    return topic if topic == TOPIC_PREFIX or topic.startswith(TOPIC_PREFIX + "/") else f"{TOPIC_PREFIX}/{topic}"


# -- the generic codec: field types -> check, JSON value, JSON Schema ---------------------------------
def _strip_optional(hint: Any) -> tuple[Any, bool]:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(hint)) == 2:
            return args[0], True
    return hint, False


def _convert(value: Any, hint: Any, path: str) -> Any:
    """``value`` as the type ``hint`` (ints as floats, lists as tuples), or ConfigError(path)."""
    base, optional = _strip_optional(hint)
    if value is None:
        if optional:
            return None
        raise ConfigError(path, value, _describe(base))
    if base is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(path, value, "a finite number")
        x = float(value)
        if not math.isfinite(x):
            raise ConfigError(path, value, "a finite number" + (" or null (unknown)" if optional else ""))
        return x
    if base is int:
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= _INT64_MAX:
            raise ConfigError(path, value, "an integer in [0, 2**63 - 1]")
        return value
    if base is bool:
        if not isinstance(value, bool):
            raise ConfigError(path, value, "true or false")
        return value
    if base is str:
        if not isinstance(value, str):
            raise ConfigError(path, value, "a string")
        return value
    if typing.get_origin(base) is tuple:
        item = typing.get_args(base)[0]
        if not isinstance(value, (list, tuple)):
            raise ConfigError(path, value, f"a list of {_describe(item)}")
        return tuple(_convert(v, item, f"{path}[{i}]") for i, v in enumerate(value))
    if isinstance(base, type) and hasattr(base, "_from_json"):
        if isinstance(value, base):
            return value
        if not isinstance(value, dict):
            raise ConfigError(path, value, f"an object ({base.__name__})")
        return base._from_json(value, path)
    raise TypeError(f"unsupported field type {hint!r} at {path}")  # a programming error


def _describe(hint: Any) -> str:
    base, _ = _strip_optional(hint)
    return {float: "a finite number", int: "an integer >= 0", bool: "true or false", str: "a string"}.get(
        base, getattr(base, "__name__", str(base)))


def _json_value(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_json_value(v) for v in value]
    if hasattr(value, "_to_json"):
        return value._to_json()
    return value


def _json_schema(hint: Any) -> dict:
    base, optional = _strip_optional(hint)
    if base is float:
        s: dict = {"type": "number"}
    elif base is int:
        s = {"type": "integer", "minimum": 0}
    elif base is bool:
        s = {"type": "boolean"}
    elif base is str:
        s = {"type": "string"}
    elif typing.get_origin(base) is tuple:
        s = {"type": "array", "items": _json_schema(typing.get_args(base)[0])}
    else:
        s = base._object_schema()
    if optional:
        return {"anyOf": [s, {"type": "null"}]}
    return s


class _Record:
    """The codec of a frozen dataclass: checked, normalised fields; JSON object; JSON Schema."""

    # field -> (allowed values) for string fields with a fixed vocabulary
    _CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {}
    _UNITS: ClassVar[dict[str, str]] = {}

    @classmethod
    def _hints(cls) -> dict[str, Any]:
        cache = cls.__dict__.get("_hints_cache")
        if cache is None:
            cache = typing.get_type_hints(cls)
            cache = {f.name: cache[f.name] for f in fields(cls)}  # type: ignore[arg-type]
            cls._hints_cache = cache  # type: ignore[attr-defined]
        return cache

    def __post_init__(self) -> None:
        name = type(self).__name__
        for key, hint in self._hints().items():
            value = _convert(getattr(self, key), hint, f"{name}.{key}")
            choices = self._CHOICES.get(key)
            if choices is not None and value not in choices:
                raise ConfigError(f"{name}.{key}", value, "one of " + ", ".join(choices))
            object.__setattr__(self, key, value)
        self._validate()

    def _validate(self) -> None:
        """Ranges and relations between fields (ConfigError naming the field)."""

    def _to_json(self) -> dict:
        return {key: _json_value(getattr(self, key)) for key in self._hints()}

    @classmethod
    def _from_json(cls, obj: dict, path: str) -> Any:
        hints = cls._hints()
        unknown = sorted(set(obj) - set(hints))
        if unknown:
            raise ConfigError(f"{path}.{unknown[0]}", obj[unknown[0]],
                              "a field of " + cls.__name__ + ": " + ", ".join(hints))
        missing = [k for k in hints if k not in obj]
        if missing:
            raise ConfigError(f"{path}.{missing[0]}", None, f"{_describe(hints[missing[0]])} (required)")
        values = {k: _convert(obj[k], hints[k], f"{path}.{k}") for k in hints}
        try:
            return cls(**values)
        except ConfigError as e:  # a range or cross-field check: name the field by its path
            own = cls.__name__ + "."
            name = path + "." + e.field[len(own):] if e.field.startswith(own) else e.field
            raise ConfigError(name, e.value, e.allowed) from None

    @classmethod
    def _object_schema(cls) -> dict:
        props = {}
        for key, hint in cls._hints().items():
            s = _json_schema(hint)
            if key in cls._CHOICES:
                s = {"enum": list(cls._CHOICES[key])}
            doc = cls._UNITS.get(key)
            if doc:
                s = {**s, "description": doc}
            props[key] = s
        return {"type": "object", "title": cls.__name__, "properties": props,
                "required": list(props), "additionalProperties": False}


_HEADER_UNITS = {
    "seq": "sequence number of the publisher on this topic (gaps = dropped messages)",
    "stamp_s": "simulation clock: the time the message describes [s]",
    "wall_ns": "wall clock when the message was made (time.time_ns) [ns], for latency",
}


@dataclass(frozen=True, kw_only=True)
class Message(_Record):
    """The header every message carries (see the module docstring)."""

    SCHEMA_VERSION: ClassVar[int] = 1
    TOPIC: ClassVar[str] = ""

    seq: int
    stamp_s: float
    wall_ns: int = field(default_factory=time.time_ns)

    @classmethod
    def schema_name(cls) -> str:
        return SCHEMA_PREFIX + cls.__name__

    @classmethod
    def json_schema(cls) -> dict:
        """The JSON Schema (draft 2020-12) of this message's JSON form (MCAP ``jsonschema``)."""
        body = cls._object_schema()
        body["properties"] = {"schema": {"const": cls.schema_name()}, "version": {"const": cls.SCHEMA_VERSION},
                              **body["properties"]}
        body["required"] = list(body["properties"])
        return {"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": cls.schema_name(),
                "description": (cls.__doc__ or "").strip().splitlines()[0], **body, "title": cls.schema_name()}

    def to_json(self) -> dict:
        """The JSON object of this message (header, schema, version and fields)."""
        return {"schema": self.schema_name(), "version": self.SCHEMA_VERSION, **self._to_json()}

    def to_bytes(self) -> bytes:
        """Compact, deterministic JSON (UTF-8): sorted keys, no spaces, no NaN."""
        return json.dumps(self.to_json(), sort_keys=True, separators=(",", ":"), allow_nan=False,
                          ensure_ascii=False).encode("utf-8")

    @classmethod
    def from_json(cls, obj: object) -> Message:
        """The message of a decoded JSON object (WireError for anything else)."""
        name = cls.schema_name()
        if not isinstance(obj, dict):
            raise MalformedMessageError(name, "(root)", obj, "a JSON object")
        if obj.get("schema") != name:
            raise MalformedMessageError(name, "schema", obj.get("schema"), repr(name))
        if obj.get("version") != cls.SCHEMA_VERSION or isinstance(obj.get("version"), bool):
            raise SchemaVersionError(name, obj.get("version"), cls.SCHEMA_VERSION)
        body = {k: v for k, v in obj.items() if k not in ("schema", "version")}
        try:
            return cls._from_json(body, cls.__name__)
        except ConfigError as e:
            raise MalformedMessageError(name, e.field.partition(".")[2] or e.field, e.value, e.allowed) from None

    @classmethod
    def from_bytes(cls, data: bytes | bytearray | memoryview) -> Message:
        """The message of ``data`` (as made by :meth:`to_bytes`; WireError for anything else)."""
        try:
            obj = json.loads(bytes(data).decode("utf-8"), parse_constant=_reject_constant)
        except (UnicodeDecodeError, json.JSONDecodeError, ValueError) as e:
            raise MalformedMessageError(cls.schema_name(), "(bytes)", bytes(data[:40]), f"UTF-8 JSON ({e})") from None
        return cls.from_json(obj)


def _reject_constant(name: str) -> None:
    raise ValueError(f"{name} is not JSON")


@dataclass(frozen=True, kw_only=True)
class EgoState(Message):
    """The ego vehicle's state at ``stamp_s`` (the loop's ``t_s``), from the vehicle interface."""

    TOPIC: ClassVar[str] = "state"
    _UNITS: ClassVar[dict[str, str]] = {**_HEADER_UNITS, "s_m": "front-bumper position along the route [m]",
                                        "v_mps": "speed [m/s]", "a_mps2": "acceleration over the last step [m/s^2]",
                                        "grade_rad": "road grade at s_m [rad]"}

    s_m: float
    v_mps: float
    a_mps2: float
    grade_rad: float = 0.0

    def _validate(self) -> None:
        if self.v_mps < 0.0:
            raise ConfigError("EgoState.v_mps", self.v_mps, "a speed >= 0")
        if abs(self.grade_rad) >= math.pi / 2:
            raise ConfigError("EgoState.grade_rad", self.grade_rad, "a grade in (-pi/2, pi/2)")


@dataclass(frozen=True, kw_only=True)
class RadarTrack(Message):
    """The closest vehicle ahead in the ego lane (``valid`` false: none within radar range)."""

    TOPIC: ClassVar[str] = "radar"
    SCHEMA_VERSION: ClassVar[int] = 2  # 2: cut_out
    _UNITS: ClassVar[dict[str, str]] = {**_HEADER_UNITS, "valid": "a vehicle is tracked (false: gap and speeds are 0)",
                                        "gap_m": "bumper-to-bumper distance [m]",
                                        "rel_speed_mps": "lead speed minus ego speed (< 0: closing) [m/s]",
                                        "lead_v_mps": "lead speed [m/s]",
                                        "cut_out": "the previous target left the ego's lane since the last message "
                                                   "(a lane change, a turn): the tracker released it"}

    valid: bool
    gap_m: float = 0.0
    rel_speed_mps: float = 0.0
    lead_v_mps: float = 0.0
    cut_out: bool = False

    def _validate(self) -> None:
        if self.gap_m < 0.0:
            raise ConfigError("RadarTrack.gap_m", self.gap_m, "a gap >= 0")
        if self.lead_v_mps < 0.0:
            raise ConfigError("RadarTrack.lead_v_mps", self.lead_v_mps, "a speed >= 0")
        if not self.valid and (self.gap_m, self.rel_speed_mps, self.lead_v_mps) != (0.0, 0.0, 0.0):
            raise ConfigError("RadarTrack.gap_m", self.gap_m,
                              "0 with rel_speed_mps = lead_v_mps = 0 when valid is false")

    @classmethod
    def from_observation(cls, radar: ObservedRadar | None, ego_v_mps: float, *, seq: int, stamp_s: float,
                         wall_ns: int | None = None, cut_out: bool = False) -> RadarTrack:
        """The message of the loop's radar track (None: nothing tracked; ``cut_out``:
        ``Observation.radar_cut_out``)."""
        extra = {} if wall_ns is None else {"wall_ns": wall_ns}
        if radar is None:
            return cls(seq=seq, stamp_s=stamp_s, valid=False, cut_out=bool(cut_out), **extra)
        return cls(seq=seq, stamp_s=stamp_s, valid=True, gap_m=radar.gap_m, rel_speed_mps=radar.rel_speed_mps,
                   lead_v_mps=max(radar.lead_speed_mps(ego_v_mps), 0.0), cut_out=bool(cut_out), **extra)

    def to_observation(self) -> ObservedRadar | None:
        return ObservedRadar(gap_m=self.gap_m, rel_speed_mps=self.rel_speed_mps) if self.valid else None


@dataclass(frozen=True, kw_only=True)
class SignalTiming(_Record):
    """One signal's J2735 TimeChangeDetails, as instants of the simulation clock [s] (null: not known)."""

    _CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {"phase": PHASES}
    _UNITS: ClassVar[dict[str, str]] = {
        "signal_index": "index of the signal in the scenario (J2735 intersection id - 1)",
        "position_m": "stop line along the route [m]",
        "phase": "current phase (J2735 eventState: see docs/sil.md)",
        "timestamp_s": "the instant the broadcast describes (J2735 moy/timeStamp) [s]",
        "start_s": "when the current phase began (startTime) [s]",
        "min_end_s": "earliest end of the current phase (minEndTime) [s]",
        "max_end_s": "latest end (maxEndTime) [s]",
        "likely_end_s": "most likely end (likelyTime) [s]",
        "confidence_class": "J2735 TimeIntervalConfidence of likely_end_s, 0..15",
        "queue_length_m": "the queue standing on the ego's approach, stop line to its last rear (queueLength) [m]",
    }

    signal_index: int
    position_m: float
    phase: str
    timestamp_s: float
    start_s: float | None = None
    min_end_s: float | None = None
    max_end_s: float | None = None
    likely_end_s: float | None = None
    confidence_class: int | None = None
    queue_length_m: float | None = None

    def _validate(self) -> None:
        if self.confidence_class is not None and self.confidence_class >= CONFIDENCE_CLASSES:
            raise ConfigError("SignalTiming.confidence_class", self.confidence_class,
                              f"an integer in [0, {CONFIDENCE_CLASSES - 1}] (J2735 TimeIntervalConfidence) or null")
        if self.confidence_class is not None and self.likely_end_s is None:
            raise ConfigError("SignalTiming.confidence_class", self.confidence_class, "null when likely_end_s is null")
        lo, hi = self.min_end_s, self.max_end_s
        if lo is not None and hi is not None and hi < lo:
            raise ConfigError("SignalTiming.max_end_s", hi, f"an instant >= min_end_s = {lo!r}")
        if self.queue_length_m is not None and not self.queue_length_m >= 0.0:
            raise ConfigError("SignalTiming.queue_length_m", self.queue_length_m, "a length >= 0 [m] or null")

    @classmethod
    def from_observation(cls, m: SpatMessage) -> SignalTiming:
        """The timing of a received SPaT message (its times *to* change made instants)."""

        def at(dt_s: float | None) -> float | None:
            return None if dt_s is None or not math.isfinite(dt_s) else m.timestamp_s + dt_s

        min_dt = m.time_to_change_s if m.min_time_to_change_s is None else m.min_time_to_change_s
        conf = None if m.likely_confidence is None or m.likely_time_to_change_s is None else j2735.confidence_class(
            m.likely_confidence)
        return cls(signal_index=m.signal_index, position_m=m.position_m, phase=PHASES[int(m.phase)],
                   timestamp_s=m.timestamp_s,
                   start_s=None if m.phase_elapsed_s is None else m.timestamp_s - m.phase_elapsed_s,
                   min_end_s=at(min_dt), max_end_s=at(m.max_time_to_change_s),
                   likely_end_s=at(m.likely_time_to_change_s), confidence_class=conf,
                   queue_length_m=m.queue_length_m)

    def to_observation(self) -> SpatMessage:
        """The SPaT message the loop reads (times to change from ``timestamp_s``; unknown end: inf)."""

        def until(t_s: float | None) -> float | None:
            return None if t_s is None else max(t_s - self.timestamp_s, 0.0)

        min_dt = until(self.min_end_s)
        return SpatMessage(
            signal_index=self.signal_index, position_m=self.position_m, phase=Phase(PHASES.index(self.phase)),
            time_to_change_s=math.inf if min_dt is None else min_dt, timestamp_s=self.timestamp_s,
            min_time_to_change_s=min_dt, max_time_to_change_s=until(self.max_end_s),
            likely_time_to_change_s=until(self.likely_end_s),
            likely_confidence=None if self.confidence_class is None else j2735.CONFIDENCE_PROBABILITY[
                self.confidence_class],
            phase_elapsed_s=None if self.start_s is None else max(self.timestamp_s - self.start_s, 0.0),
            queue_length_m=self.queue_length_m)


@dataclass(frozen=True, kw_only=True)
class Spat(Message):
    """Signal phase and timing of the signals ahead, nearest first (the roadside unit's broadcast)."""

    TOPIC: ClassVar[str] = "spat"
    _UNITS: ClassVar[dict[str, str]] = {**_HEADER_UNITS, "signals": "one entry per signal ahead, nearest first"}

    signals: tuple[SignalTiming, ...] = ()

    @classmethod
    def from_observation(cls, spat: tuple[SpatMessage, ...], *, seq: int, stamp_s: float,
                         wall_ns: int | None = None) -> Spat:
        """The broadcast of the loop's SPaT messages (made-up ``synthetic`` ones are not broadcasts)."""
        extra = {} if wall_ns is None else {"wall_ns": wall_ns}
        return cls(seq=seq, stamp_s=stamp_s, signals=tuple(SignalTiming.from_observation(m) for m in spat
                                                           if not m.synthetic), **extra)

    def to_observation(self) -> tuple[SpatMessage, ...]:
        return tuple(s.to_observation() for s in self.signals)

    def to_j2735(self, clock: j2735.UtcClock) -> dict:
        """The J2735 ``SPAT`` (JSON form, TimeMarks at 0.1 s) of this message at ``stamp_s``."""
        return j2735.spat_to_j2735(self.to_observation(), self.stamp_s, clock)


@dataclass(frozen=True, kw_only=True)
class Reference(Message):
    """The planner's output at ``stamp_s``: the reference over the ACC's horizon, and the plan.

    ``horizon_v_mps[k]`` is the reference speed at ``stamp_s + k * horizon_dt_s`` (what the ACC
    tracks at this step: the policy forward-simulated from the state of ``stamp_s``);
    ``v_ref_mps[i]`` is the plan's speed at position ``s_m[i]`` over the rest of the route (what
    the ACC keeps following when the planner falls silent). Version 2 added the horizon.
    """

    SCHEMA_VERSION: ClassVar[int] = 2
    TOPIC: ClassVar[str] = "reference"
    _UNITS: ClassVar[dict[str, str]] = {**_HEADER_UNITS, "policy_version": "identifier of the plan or policy",
                                        "s_m": "positions along the route, increasing [m]",
                                        "v_ref_mps": "the plan's speed at each position [m/s]",
                                        "horizon_dt_s": "time step of horizon_v_mps [s]",
                                        "horizon_v_mps": "reference speed at stamp_s + k * horizon_dt_s [m/s]",
                                        "feasible": "the plan is followed: it meets every constraint, or misses a "
                                                    "window or the deadline only within the planner's time cell "
                                                    "(false: a cruise reference)"}

    policy_version: str
    s_m: tuple[float, ...] = ()
    v_ref_mps: tuple[float, ...] = ()
    horizon_dt_s: float = 0.2
    horizon_v_mps: tuple[float, ...] = ()
    feasible: bool = True

    def _validate(self) -> None:
        if len(self.s_m) != len(self.v_ref_mps):
            raise ConfigError("Reference.v_ref_mps", f"{len(self.v_ref_mps)} values",
                              f"one per position: {len(self.s_m)}")
        if any(b <= a for a, b in zip(self.s_m, self.s_m[1:], strict=False)):
            raise ConfigError("Reference.s_m", self.s_m[:8], "strictly increasing positions")
        if any(v < 0.0 for v in self.v_ref_mps):
            raise ConfigError("Reference.v_ref_mps", min(self.v_ref_mps), "speeds >= 0")
        if any(v < 0.0 for v in self.horizon_v_mps):
            raise ConfigError("Reference.horizon_v_mps", min(self.horizon_v_mps), "speeds >= 0")
        if not self.horizon_dt_s > 0.0:
            raise ConfigError("Reference.horizon_dt_s", self.horizon_dt_s, "a time step > 0 s")


@dataclass(frozen=True, kw_only=True)
class Command(Message):
    """The longitudinal command the ACC sends the vehicle interface (one per control step)."""

    TOPIC: ClassVar[str] = "command"
    _CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {"source": COMMAND_SOURCES}
    _UNITS: ClassVar[dict[str, str]] = {
        **_HEADER_UNITS, "accel_mps2": "requested acceleration [m/s^2]",
        "wheel_torque_nm": "requested wheel torque, when the source computed one [N*m]",
        "jerk_upper_mps3": "largest rate of increase of the acceleration the actuator may use [m/s^3]",
        "jerk_lower_mps3": "largest rate of decrease (a magnitude) [m/s^3]",
        "stop_request": "hold the vehicle at standstill", "enable": "the ACC controls the vehicle",
        "source": "what made the command"}

    accel_mps2: float
    source: str
    enable: bool = True
    stop_request: bool = False
    jerk_upper_mps3: float = 5.0
    jerk_lower_mps3: float = 5.0
    wheel_torque_nm: float | None = None

    def _validate(self) -> None:
        for name in ("jerk_upper_mps3", "jerk_lower_mps3"):
            if getattr(self, name) < 0.0:
                raise ConfigError(f"Command.{name}", getattr(self, name), "a jerk magnitude >= 0")


@dataclass(frozen=True, kw_only=True)
class Heartbeat(Message):
    """A node's liveness: published on ``heartbeat/<node>`` at a fixed rate; a watchdog reads it."""

    TOPIC: ClassVar[str] = "heartbeat"
    _CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {"state": NODE_STATES}
    _UNITS: ClassVar[dict[str, str]] = {**_HEADER_UNITS, "node": "the node's name", "state": "the node's state"}

    node: str
    state: str

    def _validate(self) -> None:
        if not self.node or "/" in self.node or any(c in self.node for c in "*$?# "):
            raise ConfigError("Heartbeat.node", self.node, "a non-empty name without '/', spaces or wildcards")

    def topic(self) -> str:
        return f"{self.TOPIC}/{self.node}"


MESSAGE_TYPES: tuple[type[Message], ...] = (EgoState, RadarTrack, Spat, Reference, Command, Heartbeat)
BY_SCHEMA: dict[str, type[Message]] = {t.schema_name(): t for t in MESSAGE_TYPES}


def decode_any(data: bytes | bytearray | memoryview) -> Message:
    """The message of ``data``, whichever type its ``"schema"`` names (WireError otherwise)."""
    try:
        obj = json.loads(bytes(data).decode("utf-8"), parse_constant=_reject_constant)
    except (UnicodeDecodeError, ValueError) as e:
        raise MalformedMessageError("ecoacc", "(bytes)", bytes(data[:40]), f"UTF-8 JSON ({e})") from None
    name = obj.get("schema") if isinstance(obj, dict) else None
    if name not in BY_SCHEMA:
        raise MalformedMessageError("ecoacc", "schema", name, "one of " + ", ".join(BY_SCHEMA))
    return BY_SCHEMA[name].from_json(obj)
