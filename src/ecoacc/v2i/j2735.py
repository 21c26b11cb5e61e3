"""SAE J2735 SPaT semantics at the boundary: TimeMark, movement phase states, TimeChangeDetails.

Inside ecoacc a signal's timing is a :class:`~ecoacc.models.observation.SpatMessage`: scenario
time in seconds, the phase, and the times *to* its end (earliest, latest, most likely, with a
confidence). A roadside unit broadcasts the same facts as a J2735 ``SPAT`` message, whose units
are the standard's own; this module converts between the two, and nothing else in the project
sees those units.

The J2735 facts used here (J2735 2016/2020, DF_TimeChangeDetails, DE_TimeMark,
DE_MovementPhaseState, DE_TimeIntervalConfidence, DE_MinuteOfTheYear, DE_DSecond):

``TimeMark ::= INTEGER (0..36001)``
    Tenths of a second within the current or the next UTC hour; ``36000`` means "more than an
    hour away", ``36001`` "unknown". A receiver resolves a mark to an absolute time with its
    own clock: an end time is the first instant at or after "now" with that mark (the current
    or the next hour), a start time the last one at or before "now". Leap seconds are not
    modelled (POSIX UTC).
``TimeChangeDetails``
    ``startTime`` (when the phase began, optional), ``minEndTime`` (earliest end, mandatory),
    ``maxEndTime`` (latest end), ``likelyTime`` (best prediction) with ``confidence`` (a
    ``TimeIntervalConfidence`` class 0..15), ``nextTime`` (when the phase may next begin).
``MovementPhaseState``
    ``unavailable`` (0), ``dark`` (1), ``stop-Then-Proceed`` (2), ``stop-And-Remain`` (3),
    ``pre-Movement`` (4), ``permissive-Movement-Allowed`` (5), ``protected-Movement-Allowed``
    (6), ``permissive-clearance`` (7), ``protected-clearance`` (8),
    ``caution-Conflicting-Traffic`` (9). ecoacc broadcasts green as ``protected-Movement-Allowed``,
    yellow as ``protected-clearance`` and red as ``stop-And-Remain``; it reads 5/6 as green, 7/8
    as yellow and 2/3/4 as red (stop-then-proceed is a flashing red; pre-movement is the
    European red-amber: both forbid entering), and treats 0, 1 and 9 as no usable message.
``MovementState.maneuverAssistList`` / ``ConnectionManeuverAssist.queueLength``
    ``ZoneLength ::= INTEGER (0..10000)``, metres: the distance from the stop line to the rear
    of the last vehicle of the queue standing on the connection's lanes (0: no queue). ecoacc has
    no MAP, so its one connection is ``connectionID`` ``EGO_CONNECTION_ID``: the ego's lane
    through the intersection. It is written rounded up to the metre (a queue never reads
    shorter than it is) and only when the environment broadcasts it (``v2i.queue_length``).
``IntersectionState.moy`` / ``timeStamp``
    The minute of the UTC year and the milliseconds within that minute the message describes.

The J2735 JSON form written and read here uses the ASN.1 names and ranges (``intersections``,
``id.id``, ``revision``, ``status``, ``moy``, ``timeStamp``, ``states``, ``signalGroup``,
``state-time-speed``, ``eventState``, ``timing``); it is a readable form for logs and replay,
not a claim of conformance to one JSON encoding rule set (JER), and UPER is not produced.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ecoacc.errors import ConfigError
from ecoacc.models.observation import SpatMessage
from ecoacc.models.signals import Phase

TIME_MARK_TENTHS_PER_HOUR = 36000  # [0.1 s] one hour of TimeMark
TIME_MARK_BEYOND_HOUR = 36000  # "more than an hour from now"
TIME_MARK_UNKNOWN = 36001  # "not known"
SECONDS_PER_HOUR = 3600.0
SECONDS_PER_MINUTE = 60.0
DSECOND_UNAVAILABLE = 65535  # DSecond: milliseconds within the minute, 65535 = unavailable
RESOLUTION_S = 0.1  # [s] TimeMark resolution
# a mark within half its resolution of "now" counts as now (an end time that is due this tick)
MARK_SLACK_S = 0.5 * RESOLUTION_S

# MovementPhaseState, by number
EVENT_STATES = (
    "unavailable", "dark", "stop-Then-Proceed", "stop-And-Remain", "pre-Movement",
    "permissive-Movement-Allowed", "protected-Movement-Allowed", "permissive-clearance",
    "protected-clearance", "caution-Conflicting-Traffic",
)
_BROADCAST = {Phase.GREEN: "protected-Movement-Allowed", Phase.YELLOW: "protected-clearance",
              Phase.RED: "stop-And-Remain"}
_READ = {"stop-Then-Proceed": Phase.RED, "stop-And-Remain": Phase.RED, "pre-Movement": Phase.RED,
         "permissive-Movement-Allowed": Phase.GREEN, "protected-Movement-Allowed": Phase.GREEN,
         "permissive-clearance": Phase.YELLOW, "protected-clearance": Phase.YELLOW}

# TimeIntervalConfidence: the probability that the true end lies at likelyTime's tenth of a
# second, by class 0..15 (the table of ISO TS 19091 / J2735's description of the element)
CONFIDENCE_PROBABILITY = (0.21, 0.36, 0.47, 0.56, 0.62, 0.68, 0.73, 0.77,
                          0.81, 0.85, 0.88, 0.91, 0.94, 0.96, 0.98, 1.00)

# the movement ecoacc's corridors describe: the ego's through movement, signal group 2 (the NEMA
# number of the major street's through phase); one intersection per signal, id = index + 1
THROUGH_SIGNAL_GROUP = 2
EGO_CONNECTION_ID = 1  # LaneConnectionID of the ego's through connection in maneuverAssistList
ZONE_LENGTH_MAX_M = 10000  # ZoneLength's upper bound [m]


def encode_time_mark(t_utc_s: float | None, now_utc_s: float) -> int:
    """The TimeMark of the absolute time ``t_utc_s`` as broadcast at ``now_utc_s``.

    ``None`` or a non-finite time is ``36001`` (unknown); a time an hour or more after
    ``now_utc_s`` is ``36000``; otherwise the tenths of a second of ``t_utc_s`` within its UTC
    hour, rounded to the nearest tenth.
    """
    if t_utc_s is None or not math.isfinite(t_utc_s):
        return TIME_MARK_UNKNOWN
    if t_utc_s - now_utc_s >= SECONDS_PER_HOUR:
        return TIME_MARK_BEYOND_HOUR
    tenths = math.floor(t_utc_s / RESOLUTION_S + 0.5)
    return int(tenths % TIME_MARK_TENTHS_PER_HOUR)


def decode_time_mark(mark: int, now_utc_s: float, *, past: bool = False) -> float | None:
    """The absolute time of TimeMark ``mark`` received at ``now_utc_s``.

    ``None`` for ``36001`` (unknown), ``inf`` for ``36000`` (beyond an hour). An end time
    (``past`` false) is the first instant at or after ``now_utc_s`` (within half a tenth) with
    that mark; a start time (``past`` true) the last one at or before it.
    """
    if mark == TIME_MARK_UNKNOWN:
        return None
    if mark == TIME_MARK_BEYOND_HOUR:
        return math.inf
    hour_start = math.floor(now_utc_s / SECONDS_PER_HOUR) * SECONDS_PER_HOUR
    t = hour_start + mark * RESOLUTION_S
    if not past and t < now_utc_s - MARK_SLACK_S:
        t += SECONDS_PER_HOUR
    elif past and t > now_utc_s + MARK_SLACK_S:
        t -= SECONDS_PER_HOUR
    return t


def confidence_class(probability: float) -> int:
    """The TimeIntervalConfidence class of ``probability``: the highest class whose probability
    does not exceed it (a broadcast never claims more confidence than it has)."""
    k = 0
    for i, p in enumerate(CONFIDENCE_PROBABILITY):
        if p <= probability + 1e-12:
            k = i
    return k


def event_state(phase: Phase) -> str:
    """The MovementPhaseState ecoacc broadcasts for ``phase``."""
    return _BROADCAST[Phase(phase)]


def phase_of_event_state(name: str) -> Phase | None:
    """The phase a vehicle reads from a MovementPhaseState (None: unavailable, dark, caution)."""
    if name not in EVENT_STATES:
        raise ConfigError("eventState", name, "one of " + ", ".join(EVENT_STATES))
    return _READ.get(name)


@dataclass(frozen=True)
class UtcClock:
    """The one clock at the boundary: scenario time ``t_s`` is UTC ``epoch_utc_s + t_s``."""

    epoch_utc_s: float

    def utc_s(self, t_s: float) -> float:
        return self.epoch_utc_s + t_s

    def scenario_s(self, utc_s: float) -> float:
        return utc_s - self.epoch_utc_s


def _year_start_utc_s(utc_s: float) -> float:
    import datetime as _dt

    year = _dt.datetime.fromtimestamp(utc_s, tz=_dt.UTC).year
    return _dt.datetime(year, 1, 1, tzinfo=_dt.UTC).timestamp()


def moy_and_dsecond(utc_s: float) -> tuple[int, int]:
    """``(MinuteOfTheYear, DSecond)`` of an absolute time (DSecond: ms within the minute)."""
    since = utc_s - _year_start_utc_s(utc_s)
    minute = math.floor(since / SECONDS_PER_MINUTE)
    ms = int(math.floor((since - minute * SECONDS_PER_MINUTE) * 1000.0 + 0.5))
    if ms >= 60000:  # rounding into the next minute
        minute, ms = minute + 1, ms - 60000
    return int(minute), ms


def utc_of_moy(moy: int, dsecond_ms: int, near_utc_s: float) -> float:
    """The absolute time of ``(moy, DSecond)`` in the UTC year of ``near_utc_s`` (the message
    carries no year: the receiver's clock gives it)."""
    return _year_start_utc_s(near_utc_s) + moy * SECONDS_PER_MINUTE + dsecond_ms / 1000.0


# -- SPaT <-> J2735 JSON --------------------------------------------------------------------------
def _timing_marks(m: SpatMessage, clock: UtcClock) -> dict:
    now = clock.utc_s(m.timestamp_s)

    def mark(dt_s: float | None) -> int:
        return encode_time_mark(None if dt_s is None else now + dt_s, now)

    min_end = m.time_to_change_s if m.min_time_to_change_s is None else m.min_time_to_change_s
    timing = {"minEndTime": mark(min_end)}
    if m.phase_elapsed_s is not None:
        timing["startTime"] = encode_time_mark(now - m.phase_elapsed_s, now)
    if m.max_time_to_change_s is not None:
        timing["maxEndTime"] = mark(m.max_time_to_change_s)
    if m.likely_time_to_change_s is not None:
        timing["likelyTime"] = mark(m.likely_time_to_change_s)
        if m.likely_confidence is not None:
            timing["confidence"] = confidence_class(m.likely_confidence)
    return dict(sorted(timing.items(), key=lambda kv: _TIMING_ORDER.index(kv[0])))


_TIMING_ORDER = ("startTime", "minEndTime", "maxEndTime", "likelyTime", "confidence", "nextTime")


def _movement_state(m: SpatMessage, clock: UtcClock) -> dict:
    state = {"signalGroup": THROUGH_SIGNAL_GROUP, "state-time-speed": [
        {"eventState": event_state(m.phase), "timing": _timing_marks(m, clock)}]}
    if m.queue_length_m is not None:
        q = min(ZONE_LENGTH_MAX_M, max(0, math.ceil(m.queue_length_m - 1e-9)))
        state["maneuverAssistList"] = [{"connectionID": EGO_CONNECTION_ID, "queueLength": int(q)}]
    return state


def _objects(items, where: str, kind: str):
    """``(where[k], item)`` of a JSON list of ``kind`` objects, each checked to be an object."""
    if not isinstance(items, list):
        raise ConfigError(where, items, f"a list of {kind} objects")
    for k, item in enumerate(items):
        if not isinstance(item, dict):
            raise ConfigError(f"{where}[{k}]", item, f"a {kind} object")
        yield f"{where}[{k}]", item


def _queue_length(ms_: dict, where: str) -> float | None:
    """The ego connection's ``queueLength`` of a MovementState [m] (None: not broadcast)."""
    assists = ms_.get("maneuverAssistList")
    if assists is None:
        return None
    for aw, a in _objects(assists, f"{where}.maneuverAssistList", "ConnectionManeuverAssist"):
        if _int_field(a, "connectionID", aw, 0, 255) != EGO_CONNECTION_ID:
            continue
        q = _int_field(a, "queueLength", aw, 0, ZONE_LENGTH_MAX_M, required=False)
        return None if q is None else float(q)
    return None


def spat_to_j2735(messages: tuple[SpatMessage, ...], t_s: float, clock: UtcClock) -> dict:
    """The J2735 ``SPAT`` (JSON form) of the messages received at scenario time ``t_s``.

    Messages made up by the observation guard (``synthetic``) are not broadcasts and are left
    out.
    """
    now = clock.utc_s(t_s)
    moy, _ = moy_and_dsecond(now)
    intersections = []
    for m in messages:
        if m.synthetic:
            continue
        m_moy, m_ms = moy_and_dsecond(clock.utc_s(m.timestamp_s))
        intersections.append({
            "id": {"id": m.signal_index + 1}, "revision": 0, "status": [],
            "moy": m_moy, "timeStamp": m_ms,
            "states": [_movement_state(m, clock)],
        })
    return {"timeStamp": moy, "intersections": intersections}


def _int_field(d: dict, key: str, where: str, lo: int, hi: int, *, required: bool = True) -> int | None:
    if key not in d:
        if required:
            raise ConfigError(f"{where}.{key}", None, f"an integer in [{lo}, {hi}] (required)")
        return None
    x = d[key]
    if isinstance(x, bool) or not isinstance(x, int) or not lo <= x <= hi:
        raise ConfigError(f"{where}.{key}", x, f"an integer in [{lo}, {hi}]")
    return x


def _until(mark: int | None, now_utc_s: float) -> float | None:
    """The time from ``now_utc_s`` to an end TimeMark (None: absent or unknown)."""
    if mark is None:
        return None
    t = decode_time_mark(mark, now_utc_s)
    return None if t is None else max(t - now_utc_s, 0.0)


def spat_from_j2735(doc: dict, t_s: float, clock: UtcClock, positions_m: tuple[float, ...]) -> tuple[SpatMessage, ...]:
    """The messages of a J2735 ``SPAT`` (JSON form) received at scenario time ``t_s``.

    ``positions_m``: the stop line of each intersection ``id - 1`` (the MAP's part, which SPaT
    does not carry). Movements other than the through signal group and states without a usable
    phase (unavailable, dark, caution) are skipped. Raises :class:`ConfigError` naming the field
    for anything outside the standard's ranges.
    """
    if not isinstance(doc, dict) or not isinstance(doc.get("intersections"), list):
        raise ConfigError("intersections", None if not isinstance(doc, dict) else doc.get("intersections"),
                          "a list of IntersectionState objects")
    out = []
    for k, ist in enumerate(doc["intersections"]):
        where = f"intersections[{k}]"
        if not isinstance(ist, dict) or not isinstance(ist.get("id"), dict):
            raise ConfigError(f"{where}.id", None if not isinstance(ist, dict) else ist.get("id"),
                              "an object {\"id\": 1..65535}")
        iid = _int_field(ist["id"], "id", f"{where}.id", 1, 65535)
        if iid > len(positions_m):
            raise ConfigError(f"{where}.id.id", iid, f"an intersection of the scenario, 1..{len(positions_m)}")
        moy = _int_field(ist, "moy", where, 0, 527040, required=False)
        ms = _int_field(ist, "timeStamp", where, 0, DSECOND_UNAVAILABLE, required=False)
        rx = clock.utc_s(t_s)
        now = utc_of_moy(moy, ms, rx) if moy is not None and ms is not None and ms < 60000 else rx
        for sw, ms_ in _objects(ist.get("states"), f"{where}.states", "MovementState"):
            if _int_field(ms_, "signalGroup", sw, 0, 255) != THROUGH_SIGNAL_GROUP:
                continue
            events = ms_.get("state-time-speed")
            if not isinstance(events, list) or not events:
                raise ConfigError(f"{sw}.state-time-speed", events, "a non-empty list of MovementEvent objects")
            ev = events[0]  # the current state; later entries are future states
            ew = f"{sw}.state-time-speed[0]"
            if not isinstance(ev, dict):
                raise ConfigError(ew, ev, "a MovementEvent object")
            if ev.get("eventState") not in EVENT_STATES:
                raise ConfigError(f"{ew}.eventState", ev.get("eventState"), "one of " + ", ".join(EVENT_STATES))
            phase = phase_of_event_state(ev["eventState"])
            if phase is None:
                continue
            timing = ev.get("timing")
            if not isinstance(timing, dict):
                raise ConfigError(f"{ew}.timing", timing, "a TimeChangeDetails object (minEndTime is required)")
            tw = f"{ew}.timing"
            marks = {key: _int_field(timing, key, tw, 0, TIME_MARK_UNKNOWN, required=key == "minEndTime")
                     for key in ("startTime", "minEndTime", "maxEndTime", "likelyTime")}
            conf = _int_field(timing, "confidence", tw, 0, 15, required=False)

            min_end = _until(marks["minEndTime"], now)
            start = None if marks["startTime"] is None else decode_time_mark(marks["startTime"], now, past=True)
            ts = clock.scenario_s(now)
            out.append(SpatMessage(
                signal_index=iid - 1, position_m=float(positions_m[iid - 1]), phase=phase,
                time_to_change_s=math.inf if min_end is None else min_end, timestamp_s=ts,
                min_time_to_change_s=min_end, max_time_to_change_s=_until(marks["maxEndTime"], now),
                likely_time_to_change_s=_until(marks["likelyTime"], now),
                likely_confidence=None if conf is None else CONFIDENCE_PROBABILITY[conf],
                phase_elapsed_s=None if start is None or not math.isfinite(start) else max(now - start, 0.0),
                queue_length_m=_queue_length(ms_, sw),
            ))
    return tuple(sorted(out, key=lambda m: m.position_m))
