"""J2735 at the boundary: TimeMark arithmetic by hand, the movement states both ways, the
confidence classes, and SPaT messages through the JSON form and back."""

from __future__ import annotations

import datetime as dt
import math
import re

import numpy as np
import pytest

from ecoacc.errors import ConfigError
from ecoacc.models.observation import SpatMessage
from ecoacc.models.signals import Phase
from ecoacc.v2i import j2735
from ecoacc.v2i.j2735 import (
    TIME_MARK_BEYOND_HOUR,
    TIME_MARK_UNKNOWN,
    UtcClock,
    confidence_class,
    decode_time_mark,
    encode_time_mark,
    moy_and_dsecond,
    phase_of_event_state,
    spat_from_j2735,
    spat_to_j2735,
    utc_of_moy,
)

HOUR = dt.datetime(2019, 6, 3, 16, tzinfo=dt.UTC).timestamp()  # a UTC hour start [s]
TENTH = 0.1  # [s] the TimeMark resolution: round trips are exact to half of it


def test_a_time_mark_counts_tenths_within_its_utc_hour():
    assert encode_time_mark(HOUR + 123.4, HOUR + 100.0) == 1234
    assert encode_time_mark(HOUR + 3599.9, HOUR + 3599.0) == 35999
    assert encode_time_mark(HOUR + 3600.0 + 5.0, HOUR + 3590.0) == 50  # the next hour's 5 s
    assert encode_time_mark(HOUR + 12.34, HOUR) == 123  # to the nearest tenth
    assert encode_time_mark(HOUR + 12.36, HOUR) == 124


def test_an_hour_or_more_ahead_and_unknown_have_their_own_marks():
    assert encode_time_mark(HOUR + 3600.0, HOUR) == TIME_MARK_BEYOND_HOUR == 36000
    assert encode_time_mark(HOUR + 3599.9, HOUR) == 35999
    for unknown in (None, math.nan, math.inf):
        assert encode_time_mark(unknown, HOUR) == TIME_MARK_UNKNOWN == 36001
    assert decode_time_mark(36001, HOUR) is None
    assert decode_time_mark(36000, HOUR) == math.inf


def test_an_end_time_is_resolved_forward_and_a_start_time_backward_across_the_hour():
    assert decode_time_mark(50, HOUR + 3590.0) == pytest.approx(HOUR + 3605.0, abs=1e-9)
    assert decode_time_mark(35950, HOUR + 5.0, past=True) == pytest.approx(HOUR - 5.0, abs=1e-9)
    assert decode_time_mark(35960, HOUR + 3596.04) == pytest.approx(HOUR + 3596.0, abs=1e-9)  # due this tenth
    assert decode_time_mark(35950, HOUR + 3596.0) == pytest.approx(HOUR + 7195.0, abs=1e-9)  # passed: next hour
    assert decode_time_mark(100, HOUR + 20.0, past=True) == pytest.approx(HOUR + 10.0, abs=1e-9)


def test_time_marks_round_trip_to_half_a_tenth_anywhere_in_the_hour():
    rng = np.random.default_rng(7)
    for now_off, ahead in zip(rng.uniform(0.0, 3600.0, 500), rng.uniform(0.0, 3599.0, 500), strict=True):
        now = HOUR + now_off
        back = decode_time_mark(encode_time_mark(now + ahead, now), now)
        assert abs(back - (now + ahead)) <= 0.5 * TENTH + 1e-9
        start = decode_time_mark(encode_time_mark(now - ahead, now), now, past=True)
        assert abs(start - (now - ahead)) <= 0.5 * TENTH + 1e-9


def test_minute_of_the_year_and_milliseconds():
    # 2019-06-03 is day 153 of the year (31 + 28 + 31 + 30 + 31 + 2 days before it)
    assert moy_and_dsecond(HOUR + 12.4) == (153 * 1440 + 16 * 60, 12400)
    assert moy_and_dsecond(HOUR + 59.9996) == (153 * 1440 + 16 * 60 + 1, 0)  # rounds into the next minute
    assert utc_of_moy(153 * 1440 + 16 * 60, 12400, HOUR) == pytest.approx(HOUR + 12.4, abs=1e-6)


def test_the_phases_are_broadcast_and_read_as_the_standard_names_them():
    assert [j2735.event_state(p) for p in (Phase.GREEN, Phase.YELLOW, Phase.RED)] == [
        "protected-Movement-Allowed", "protected-clearance", "stop-And-Remain"]
    read = {name: phase_of_event_state(name) for name in j2735.EVENT_STATES}
    assert read == {
        "unavailable": None, "dark": None, "stop-Then-Proceed": Phase.RED, "stop-And-Remain": Phase.RED,
        "pre-Movement": Phase.RED, "permissive-Movement-Allowed": Phase.GREEN,
        "protected-Movement-Allowed": Phase.GREEN, "permissive-clearance": Phase.YELLOW,
        "protected-clearance": Phase.YELLOW, "caution-Conflicting-Traffic": None}
    with pytest.raises(ConfigError, match="eventState: got 'green'; allowed: one of unavailable"):
        phase_of_event_state("green")


def test_a_confidence_is_never_broadcast_higher_than_it_is():
    assert confidence_class(1.0) == 15
    assert confidence_class(0.99) == 14  # 0.98 <= 0.99 < 1.00
    assert confidence_class(0.5) == 2  # 0.47
    assert confidence_class(0.21) == 0 and confidence_class(0.05) == 0
    for k, p in enumerate(j2735.CONFIDENCE_PROBABILITY):
        assert confidence_class(p) == k


CLOCK = UtcClock(HOUR - 600.0)  # scenario time 600 s is the hour start
POS = (300.0, 700.0, 1200.0)


def _msg(i, phase, ttc, t, **kw):
    return SpatMessage(signal_index=i, position_m=POS[i], phase=phase, time_to_change_s=ttc, timestamp_s=t, **kw)


def test_an_exact_broadcast_survives_the_json_form():
    t = 3590.0 + 600.0 - 0.2  # the last seconds of the hour: the ends fall in the next hour
    sent = (_msg(0, Phase.RED, 12.4, t, min_time_to_change_s=12.4, max_time_to_change_s=12.4,
                 likely_time_to_change_s=12.4, likely_confidence=1.0, phase_elapsed_s=27.6),
            _msg(2, Phase.GREEN, 41.0, t - 0.2))
    doc = spat_to_j2735(sent, t, CLOCK)
    assert [x["id"]["id"] for x in doc["intersections"]] == [1, 3]
    timing = doc["intersections"][0]["states"][0]["state-time-speed"][0]["timing"]
    assert list(timing) == ["startTime", "minEndTime", "maxEndTime", "likelyTime", "confidence"]
    # sent at 3589.8 s into the hour: the end at 3602.2 s is 2.2 s into the next hour
    assert timing["minEndTime"] == timing["maxEndTime"] == timing["likelyTime"] == 22
    assert timing["confidence"] == 15 and timing["startTime"] == 35622  # 27.6 s before 3589.8 s
    got = spat_from_j2735(doc, t, CLOCK, POS)
    assert [(m.signal_index, m.position_m, m.phase) for m in got] == [(0, 300.0, Phase.RED), (2, 1200.0, Phase.GREEN)]
    a, b = got
    assert a.timestamp_s == pytest.approx(t, abs=1e-3) and b.timestamp_s == pytest.approx(t - 0.2, abs=1e-3)
    for x in (a.time_to_change_s, a.min_time_to_change_s, a.max_time_to_change_s, a.likely_time_to_change_s):
        assert x == pytest.approx(12.4, abs=0.5 * TENTH)
    assert a.likely_confidence == 1.0 and a.phase_elapsed_s == pytest.approx(27.6, abs=0.5 * TENTH)
    assert b.time_to_change_s == pytest.approx(41.0, abs=0.5 * TENTH)
    assert b.max_time_to_change_s is None and b.likely_time_to_change_s is None and b.phase_elapsed_s is None


def test_an_actuated_broadcast_keeps_its_window_and_a_synthetic_message_is_not_broadcast():
    sent = (_msg(0, Phase.RED, 0.0, 100.0, synthetic=True),
            _msg(1, Phase.RED, 8.0, 100.0, min_time_to_change_s=8.0, max_time_to_change_s=23.0))
    doc = spat_to_j2735(sent, 100.0, CLOCK)
    assert [x["id"]["id"] for x in doc["intersections"]] == [2]
    (m,) = spat_from_j2735(doc, 100.0, CLOCK, POS)
    assert m.min_time_to_change_s == pytest.approx(8.0, abs=0.05) == m.time_to_change_s
    assert m.max_time_to_change_s == pytest.approx(23.0, abs=0.05) and m.likely_time_to_change_s is None


def _doc(timing=None, **ist):
    state = {"signalGroup": 2, "state-time-speed": [{"eventState": "stop-And-Remain",
                                                      "timing": {"minEndTime": 100} if timing is None else timing}]}
    base = {"id": {"id": 1}, "revision": 0, "status": [], "states": [state]}
    base.update(ist)
    return {"timeStamp": 0, "intersections": [base]}


TIMING = "intersections[0].states[0].state-time-speed[0].timing"


@pytest.mark.parametrize(("doc", "field", "allowed"), [
    (_doc(timing={}), f"{TIMING}.minEndTime", r"\[0, 36001\] \(required\)"),
    (_doc(timing={"minEndTime": 36002}), f"{TIMING}.minEndTime", r"\[0, 36001\]"),
    (_doc(timing={"minEndTime": 10, "confidence": 16}), f"{TIMING}.confidence", r"\[0, 15\]"),
    (_doc(id={"id": 4}), "intersections[0].id.id", "an intersection of the scenario, 1..3"),
    (_doc(moy=600000), "intersections[0].moy", r"\[0, 527040\]"),
    ({"intersections": "x"}, "intersections", "a list of IntersectionState"),
])
def test_a_message_outside_the_standard_is_refused_naming_the_field(doc, field, allowed):
    with pytest.raises(ConfigError, match=rf"^{re.escape(field)}: got .*; allowed: .*{allowed}"):
        spat_from_j2735(doc, 0.0, CLOCK, POS)


def test_other_movements_and_unusable_states_are_skipped():
    doc = _doc()
    doc["intersections"][0]["states"].insert(0, {"signalGroup": 4, "state-time-speed": [
        {"eventState": "protected-Movement-Allowed", "timing": {"minEndTime": 5}}]})
    doc["intersections"][0]["states"].append({"signalGroup": 2, "state-time-speed": [
        {"eventState": "dark", "timing": {"minEndTime": 5}}]})
    got = spat_from_j2735(doc, 0.0, CLOCK, POS)
    assert [m.phase for m in got] == [Phase.RED]
