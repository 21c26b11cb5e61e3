"""The wire's messages: exact JSON round trip, their JSON Schema, and clear errors for bad bytes."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ecoacc.models.observation import SpatMessage
from ecoacc.models.signals import Phase
from ecoacc.sil.messages import (
    COMMAND_SOURCES,
    MESSAGE_TYPES,
    NODE_STATES,
    PHASES,
    Command,
    EgoState,
    Heartbeat,
    MalformedMessageError,
    RadarTrack,
    Reference,
    SchemaVersionError,
    SignalTiming,
    Spat,
    WireError,
    decode_any,
    topic_key,
)
from ecoacc.v2i import j2735

jsonschema = pytest.importorskip("jsonschema")

num = st.floats(allow_nan=False, allow_infinity=False, width=64)
nonneg = st.floats(min_value=0.0, allow_nan=False, allow_infinity=False)
header = {"seq": st.integers(0, 2**63 - 1), "stamp_s": num, "wall_ns": st.integers(0, 2**63 - 1)}
name = st.text(st.characters(min_codepoint=33, max_codepoint=0x2FFF, exclude_characters="/*$?# "), min_size=1,
               max_size=12)


@st.composite
def timing(draw: st.DrawFn) -> SignalTiming:
    lo = draw(st.none() | num)
    hi = draw(st.none() | (num if lo is None else st.floats(min_value=lo, allow_nan=False, allow_infinity=False)))
    likely = draw(st.none() | num)
    return SignalTiming(signal_index=draw(st.integers(0, 50)), position_m=draw(num),
                        phase=draw(st.sampled_from(PHASES)),
                        timestamp_s=draw(num), start_s=draw(st.none() | num), min_end_s=lo, max_end_s=hi,
                        likely_end_s=likely,
                        confidence_class=None if likely is None else draw(st.none() | st.integers(0, 15)))


@st.composite
def reference(draw: st.DrawFn) -> Reference:
    n = draw(st.integers(0, 30))
    s = sorted(set(draw(st.lists(num, min_size=n, max_size=n))))
    return draw(st.builds(Reference, **header, policy_version=st.text(max_size=20), s_m=st.just(tuple(s)),
                          v_ref_mps=st.lists(nonneg, min_size=len(s), max_size=len(s)).map(tuple),
                          horizon_dt_s=st.floats(0.01, 1.0), horizon_v_mps=st.lists(nonneg, max_size=40).map(tuple),
                          feasible=st.booleans()))


MESSAGES = st.one_of(
    st.builds(EgoState, **header, s_m=num, v_mps=nonneg, a_mps2=num,
              grade_rad=st.floats(-1.5, 1.5)),
    st.builds(RadarTrack, **header, valid=st.just(True), gap_m=nonneg, rel_speed_mps=num, lead_v_mps=nonneg,
              cut_out=st.booleans()),
    st.builds(RadarTrack, **header, valid=st.just(False), cut_out=st.booleans()),
    st.builds(Spat, **header, signals=st.lists(timing(), max_size=4).map(tuple)),
    reference(),
    st.builds(Command, **header, accel_mps2=num, source=st.sampled_from(COMMAND_SOURCES), enable=st.booleans(),
              stop_request=st.booleans(), jerk_upper_mps3=nonneg, jerk_lower_mps3=nonneg,
              wheel_torque_nm=st.none() | num),
    st.builds(Heartbeat, **header, node=name, state=st.sampled_from(NODE_STATES)),
)


def _bits(x: object) -> list:
    """Every leaf value, floats as their exact bits (== would let -0.0 pass for 0.0)."""
    if dataclasses.is_dataclass(x):
        return [_bits(getattr(x, f.name)) for f in dataclasses.fields(x)]
    if isinstance(x, tuple):
        return [_bits(v) for v in x]
    return [x.hex() if isinstance(x, float) else x]


@settings(max_examples=300, deadline=None)
@given(MESSAGES)
def test_every_message_round_trips_bit_exact_and_matches_its_schema(msg):
    data = msg.to_bytes()
    back = type(msg).from_bytes(data)
    assert back == msg
    assert back.to_bytes() == data  # deterministic: the same bytes again
    assert decode_any(data) == msg
    # floats bit-exact (== would let -0.0 pass for 0.0)
    assert _bits(back) == _bits(msg)
    jsonschema.validate(json.loads(data), type(msg).json_schema())


def test_the_encoding_is_compact_sorted_json():
    m = EgoState(seq=7, stamp_s=0.1, wall_ns=5, s_m=3, v_mps=10.5, a_mps2=-0.2)
    assert m.to_bytes() == (b'{"a_mps2":-0.2,"grade_rad":0.0,"s_m":3.0,"schema":"ecoacc.EgoState","seq":7,'
                            b'"stamp_s":0.1,"v_mps":10.5,"version":1,"wall_ns":5}')


def test_a_schema_version_mismatch_is_its_own_error():
    obj = json.loads(EgoState(seq=0, stamp_s=0.0, s_m=0, v_mps=0, a_mps2=0).to_bytes())
    obj["version"] = 2
    with pytest.raises(SchemaVersionError, match="schema version 2 received; this receiver reads version 1"):
        EgoState.from_bytes(json.dumps(obj).encode())


GOOD = EgoState(seq=0, stamp_s=0.0, wall_ns=1, s_m=0.0, v_mps=1.0, a_mps2=0.0).to_bytes()


@pytest.mark.parametrize(("data", "field"), [
    (b"\xff\xfe", "(bytes)"),
    (b"[1, 2]", "(root)"),
    (b"{", "(bytes)"),
    (GOOD.replace(b'"v_mps":1.0', b'"v_mps":NaN'), "(bytes)"),
    (GOOD.replace(b'"v_mps":1.0', b'"v_mps":1e999'), "v_mps"),  # parses to inf: not finite
    (GOOD.replace(b'"v_mps":1.0', b'"v_mps":-1.0'), "v_mps"),  # a negative speed
    (GOOD.replace(b'"v_mps":1.0', b'"v_mps":"1"'), "v_mps"),
    (GOOD.replace(b'"v_mps":1.0,', b""), "v_mps"),  # missing
    (GOOD.replace(b'"seq":0', b'"seq":-1'), "seq"),
    (GOOD.replace(b'"seq":0', b'"seq":true'), "seq"),
    (GOOD.replace(b'"seq":0', b'"seq":0,"extra":1'), "extra"),
    (GOOD.replace(b"ecoacc.EgoState", b"ecoacc.Command"), "schema"),
])
def test_malformed_bytes_raise_a_wire_error_naming_the_field(data, field):
    with pytest.raises(MalformedMessageError) as e:
        EgoState.from_bytes(data)
    assert e.value.field == field and isinstance(e.value, WireError | ValueError)
    assert str(e.value).startswith(f"ecoacc.EgoState.{field}: got ")


def test_nested_and_cross_field_errors():
    spat = Spat(seq=0, stamp_s=0.0, signals=(SignalTiming(signal_index=0, position_m=1.0, phase="red",
                                                          timestamp_s=0.0),))
    bad = spat.to_bytes().replace(b'"phase":"red"', b'"phase":"blue"')
    with pytest.raises(MalformedMessageError, match=r"Spat\.signals\[0\]\.phase: got 'blue'; allowed: one of green"):
        Spat.from_bytes(bad)
    with pytest.raises(MalformedMessageError, match="max_end_s"):
        Spat.from_bytes(spat.to_bytes().replace(b'"max_end_s":null,"min_end_s":null',
                                                b'"max_end_s":1.0,"min_end_s":2.0'))
    with pytest.raises(MalformedMessageError, match="confidence_class"):
        Spat.from_bytes(spat.to_bytes().replace(b'"confidence_class":null', b'"confidence_class":16'))


def test_spat_carries_the_j2735_timing_of_the_loop_as_instants():
    m = SpatMessage(signal_index=1, position_m=420.0, phase=Phase.GREEN, time_to_change_s=4.0, timestamp_s=10.0,
                    min_time_to_change_s=4.0, max_time_to_change_s=9.0, likely_time_to_change_s=6.0,
                    likely_confidence=0.8, phase_elapsed_s=3.0)
    wire = Spat.from_observation((m,), seq=0, stamp_s=10.0)
    (t,) = wire.signals
    assert (t.start_s, t.min_end_s, t.max_end_s, t.likely_end_s) == (7.0, 14.0, 19.0, 16.0)
    assert t.confidence_class == j2735.confidence_class(0.8) == 7  # class 7: P = 0.77 <= 0.8 < 0.81
    (back,) = Spat.from_bytes(wire.to_bytes()).to_observation()
    assert (back.phase, back.time_to_change_s, back.max_time_to_change_s, back.likely_time_to_change_s) == (
        Phase.GREEN, 4.0, 9.0, 6.0)
    assert back.likely_confidence == j2735.CONFIDENCE_PROBABILITY[7]
    # the standard's own form: the same facts as the v2i encoder gives for the loop's message
    clock = j2735.UtcClock(epoch_utc_s=1.7e9)
    assert wire.to_j2735(clock)["intersections"][0]["states"] == j2735.spat_to_j2735((m,), 10.0, clock)[
        "intersections"][0]["states"]
    # an unknown end is null on the wire and inf in the loop; made-up messages are not broadcast
    unknown = SpatMessage(signal_index=0, position_m=1.0, phase=Phase.RED, time_to_change_s=math.inf, timestamp_s=0.0)
    synthetic = SpatMessage(signal_index=2, position_m=9.0, phase=Phase.RED, time_to_change_s=1.0, timestamp_s=0.0,
                            synthetic=True)
    w = Spat.from_observation((unknown, synthetic), seq=1, stamp_s=0.0)
    assert len(w.signals) == 1 and w.signals[0].min_end_s is None
    assert w.to_observation()[0].time_to_change_s == math.inf


def test_radar_from_and_to_the_loop():
    from ecoacc.models.observation import RadarTrack as Observed

    r = RadarTrack.from_observation(Observed(gap_m=30.0, rel_speed_mps=-2.5), 12.0, seq=0, stamp_s=0.0)
    assert (r.valid, r.gap_m, r.rel_speed_mps, r.lead_v_mps) == (True, 30.0, -2.5, 9.5)
    assert r.to_observation() == Observed(gap_m=30.0, rel_speed_mps=-2.5)
    none = RadarTrack.from_observation(None, 12.0, seq=1, stamp_s=0.0)
    assert not none.valid and none.to_observation() is None and not none.cut_out


def test_a_radar_cut_out_crosses_the_wire_into_the_acc_nodes_observation():
    """Observation.radar_cut_out -> RadarTrack.cut_out (version 2) -> bytes -> the observation
    the ACC node builds (node.observation_of): set only by a radar message of the state's instant."""
    from ecoacc.config.scenario import load_scenario
    from ecoacc.sil.node import observation_of

    sc = load_scenario("arcadia")
    msg = RadarTrack.from_observation(None, 12.0, seq=3, stamp_s=4.2, cut_out=True)
    back = RadarTrack.from_bytes(msg.to_bytes())
    assert back.cut_out and back.SCHEMA_VERSION == 2
    state = EgoState(seq=3, stamp_s=4.2, s_m=100.0, v_mps=12.0, a_mps2=0.0, grade_rad=0.0)
    assert observation_of(sc, state, back, None).radar_cut_out
    late = EgoState(seq=4, stamp_s=4.4, s_m=102.4, v_mps=12.0, a_mps2=0.0, grade_rad=0.0)
    assert not observation_of(sc, late, back, None).radar_cut_out  # a stale message says nothing


def test_topics_and_schemas():
    assert topic_key("state") == "ecoacc/state" == topic_key("ecoacc/state")
    assert [t.TOPIC for t in MESSAGE_TYPES] == ["state", "radar", "spat", "reference", "command", "heartbeat"]
    assert Heartbeat(seq=0, stamp_s=0.0, node="acc", state="running").topic() == "heartbeat/acc"
    for t in MESSAGE_TYPES:
        s = t.json_schema()
        jsonschema.Draft202012Validator.check_schema(s)
        assert s["title"] == t.schema_name()
        assert {"seq", "stamp_s", "wall_ns", "schema", "version"} <= set(s["required"])
    with pytest.raises(ValueError, match="topic"):
        topic_key("ecoacc/*")
