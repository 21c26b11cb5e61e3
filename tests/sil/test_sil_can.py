"""The DBC frames: scaling, range, CRC and counter checks; the link's timeout, bus-off and candump log."""

from __future__ import annotations

import re
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

can = pytest.importorskip("can")
pytest.importorskip("cantools")

from ecoacc.sil.can import (  # noqa: E402
    COMMAND_FRAME,
    MAX_LOST_FRAMES,
    CanFrame,
    CanLink,
    CanLinkConfig,
    CommandFrame,
    VehicleStatus,
    check_counter,
    crc8_sae_j1850,
    decode_command,
    decode_status,
    encode_command,
    encode_status,
    frame_checksum,
    load_dbc,
)
from ecoacc.sil.messages import COMMAND_SOURCES, Command  # noqa: E402

DB = load_dbc()
CMD = DB.get_message_by_name(COMMAND_FRAME)
SIG = {s.name: s for s in CMD.signals}


def _cmd(**kw) -> Command:
    return Command(seq=0, stamp_s=0.0, **{"accel_mps2": 0.5, "source": "mpc", **kw})


def test_the_crc_is_crc8_sae_j1850():
    # the catalogue's check value of CRC-8/SAE-J1850 (reveng): 0x4B for "123456789"
    assert crc8_sae_j1850(b"123456789") == 0x4B
    assert crc8_sae_j1850(b"") == 0x00  # init 0xFF xor out 0xFF


def rng(name: str) -> st.SearchStrategy[float]:
    return st.floats(SIG[name].minimum, SIG[name].maximum, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(a=rng("ACCEL_REQ"), ju=rng("JERK_UPPER_LIMIT"), jl=rng("JERK_LOWER_LIMIT"),
       torque=st.none() | rng("WHEEL_TORQUE_REQ"), stop=st.booleans(), enable=st.booleans(),
       source=st.sampled_from(COMMAND_SOURCES), counter=st.integers(0, 15))
def test_a_command_round_trips_within_the_dbc_resolution(a, ju, jl, torque, stop, enable, source, counter):
    cmd = _cmd(accel_mps2=a, jerk_upper_mps3=ju, jerk_lower_mps3=jl, wheel_torque_nm=torque, stop_request=stop,
               enable=enable, source=source)
    enc = encode_command(cmd, counter)
    assert enc.status == "ok" and enc.frame.dlc == 8 and enc.frame.arbitration_id == 0x2A0
    dec = decode_command(enc.frame)
    assert dec.status == "ok" and dec.counter == counter
    v = dec.value
    # the oracle: half the DBC factor (the raw value is the nearest integer), plus float rounding
    for name, sent, got in (("ACCEL_REQ", a, v.accel_mps2), ("JERK_UPPER_LIMIT", ju, v.jerk_upper_mps3),
                            ("JERK_LOWER_LIMIT", jl, v.jerk_lower_mps3)):
        assert abs(got - sent) <= SIG[name].scale / 2 + 1e-9, name
    if torque is None:
        assert v.wheel_torque_nm is None
    else:
        assert abs(v.wheel_torque_nm - torque) <= SIG["WHEEL_TORQUE_REQ"].scale / 2 + 1e-9
    assert (v.stop_request, v.enable, v.source) == (stop, enable, source)
    assert enc.frame.data[7] == frame_checksum(0x2A0, enc.frame.data)


def test_the_layout_is_the_documented_one():
    # 0.5 m/s^2: raw (0.5 + 10.23) / 0.01 = 1073 = 0x431 in bits 0..10; jerks 5.0 -> raw 50 each
    enc = encode_command(_cmd(accel_mps2=0.5, wheel_torque_nm=-100.0, stop_request=True), 9, state_seq=27)
    d = enc.frame.data
    word = int.from_bytes(d[:7], "little")
    assert word & 0x7FF == 1073
    assert (word >> 11) & 0x7F == 50 and (word >> 18) & 0x7F == 50
    assert (word >> 25) & 1 == 1 and (word >> 26) & 1 == 1 and (word >> 27) & 1 == 1  # stop, enable, torque valid
    assert (word >> 28) & 0x7 == COMMAND_SOURCES.index("mpc")
    assert int.from_bytes(d[4:6], "little", signed=True) == -100
    assert d[6] & 0x0F == 9
    assert d[6] >> 4 == 27 % 16  # STATE_ECHO in bits 52..55


@pytest.mark.parametrize("kw", [{"accel_mps2": 10.3}, {"accel_mps2": -10.3}, {"jerk_upper_mps3": 12.8},
                                {"wheel_torque_nm": 20001.0}])
def test_a_value_outside_the_dbc_range_is_refused_not_clipped(kw):
    res = encode_command(_cmd(**kw), 0)
    assert res.status == "out_of_range" and res.frame is None and not res.ok


def test_a_raw_value_outside_the_range_is_refused_on_receive():
    data = bytearray(encode_command(_cmd(), 0).frame.data)
    data[3] |= 0x70  # CMD_SOURCE (bits 28..30) = 7: above its range [0, 4]
    data[7] = frame_checksum(0x2A0, data)
    assert decode_command(CanFrame(0x2A0, bytes(data))).status == "out_of_range"


def test_every_single_bit_error_fails_the_checksum():
    frame = encode_command(_cmd(), 3).frame
    for bit in range(64):
        data = bytearray(frame.data)
        data[bit // 8] ^= 1 << (bit % 8)
        res = decode_command(CanFrame(frame.arbitration_id, bytes(data)))
        assert res.status == "bad_checksum" and res.value is None, bit


def test_the_id_is_part_of_the_checksum():
    frame = encode_command(_cmd(), 3).frame
    assert decode_command(CanFrame(0x2B0, frame.data)).status == "unknown_id"
    # the command's bytes on the status id: a valid layout but the CRC covers the id
    assert decode_status(CanFrame(0x2B0, frame.data)).status == "bad_checksum"
    assert decode_command(CanFrame(0x2A0, frame.data[:7])).status == "wrong_length"


def test_the_rolling_counter():
    frame = encode_command(_cmd(), 5).frame
    assert decode_command(frame, last_counter=4).status == "ok"
    assert decode_command(frame, last_counter=5).status == "repeated_counter"
    assert not decode_command(frame, last_counter=5).ok
    res = decode_command(frame, last_counter=2)
    assert (res.status, res.lost, res.ok) == ("ok_some_lost", 2, True)
    assert decode_command(frame, last_counter=(5 - MAX_LOST_FRAMES - 2) % 16).status == "wrong_sequence"
    assert check_counter(0, 15) == ("ok", 0)  # wraps at 16
    with pytest.raises(ValueError, match="counter"):
        encode_command(_cmd(), 16)


def test_vehicle_status_round_trip():
    st_ = VehicleStatus(v_mps=13.894, a_mps2=-0.456, state="active", standstill=False)
    dec = decode_status(encode_status(st_, 0).frame)
    assert dec.ok and dec.value.state == "active" and not dec.value.standstill
    assert abs(dec.value.v_mps - 13.894) <= 0.005 + 1e-9 and abs(dec.value.a_mps2 + 0.456) <= 0.005 + 1e-9
    assert encode_status(VehicleStatus(v_mps=-0.1, a_mps2=0.0, state="fault", standstill=True), 0).status == (
        "out_of_range")


def test_a_link_sends_checks_times_out_and_logs_in_candump_format(tmp_path):
    cfg = CanLinkConfig(channel="sil-test-link", timeout_s=0.05)
    log = tmp_path / "rx.log"
    with CanLink(cfg) as tx, CanLink(cfg, log_path=log) as rx:
        sent = [tx.send_command(_cmd(accel_mps2=0.01 * i)) for i in range(20)]
        got = [rx.receive(timeout_s=2.0) for _ in range(20)]
        assert [g.status for g in got] == ["ok"] * 20
        assert [g.counter for g in got] == [i % 16 for i in range(20)]
        assert [g.frame.data for g in got] == [s.frame.data for s in sent]
        # a repeated frame (a stuck sender) is refused
        tx.send_frame(sent[-1].frame)
        assert rx.receive(timeout_s=2.0).status == "repeated_counter" and rx.rejected == 1
        # nothing on the bus: the receive times out after its timeout
        t0 = time.monotonic()
        res = rx.receive()
        assert res.status == "timed_out" and time.monotonic() - t0 >= 0.045 and rx.timeouts == 1
        assert not log.exists()  # written as .tmp until closed
    lines = log.read_text().splitlines()
    assert len(lines) == 21
    for line, s in zip(lines, [*sent, sent[-1]], strict=True):
        assert re.fullmatch(r"\(\d+\.\d{6}\) sil-test-link 2A0#[0-9A-F]{16} R", line), line
        assert line.split("#")[1].split()[0] == s.frame.data.hex().upper()
    back = list(can.CanutilsLogReader(log))
    assert [bytes(m.data) for m in back] == [s.frame.data for s in [*sent, sent[-1]]]


def test_bus_off_stops_sending_until_recover():
    with CanLink(CanLinkConfig(channel="sil-test-busoff")) as link:
        link.bus.shutdown()  # the controller went bus-off: the bus refuses frames
        assert link.send_command(_cmd()).status == "bus_off" and link.state == "bus_off"
        assert link.send_command(_cmd()).status == "bus_off"  # refused without touching the bus
        link.recover()
        assert link.state == "active" and link.send_command(_cmd()).status == "ok"
        assert link.sent == 1


def test_bad_link_config():
    with pytest.raises(ValueError, match="can.interface: got 'pcan'"):
        CanLinkConfig(interface="pcan")
    with pytest.raises(ValueError, match="can.timeout_s"):
        CanLinkConfig(timeout_s=0.0)
    assert CommandFrame.of(_cmd()).to_command(seq=3, stamp_s=1.0).accel_mps2 == 0.5
