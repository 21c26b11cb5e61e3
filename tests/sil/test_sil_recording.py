"""MCAP recordings: exact counts per topic, decodable payloads, rates, atomic write."""

from __future__ import annotations

import json
import time

import pytest

mcap_reader = pytest.importorskip("mcap.reader")
pytest.importorskip("zenoh")

from ecoacc.sil.bus import SilBus  # noqa: E402
from ecoacc.sil.can import CanFrame, encode_command  # noqa: E402
from ecoacc.sil.messages import Command, EgoState, Heartbeat, RadarTrack, SignalTiming, Spat  # noqa: E402
from ecoacc.sil.recording import McapRecorder, iter_messages, summarize  # noqa: E402

STEP_NS = 20_000_000  # a 20 ms control step


def _messages() -> dict[str, list]:
    return {
        "state": [EgoState(seq=i, stamp_s=0.02 * i, s_m=0.5 * i, v_mps=12.0, a_mps2=0.1) for i in range(50)],
        "radar": [RadarTrack(seq=i, stamp_s=0.02 * i, valid=i % 2 == 0, **(
            {"gap_m": 30.0 - i, "rel_speed_mps": -1.0, "lead_v_mps": 11.0} if i % 2 == 0 else {})) for i in range(25)],
        "spat": [Spat(seq=i, stamp_s=0.1 * i, signals=(SignalTiming(signal_index=0, position_m=300.0, phase="red",
                                                                    timestamp_s=0.1 * i, min_end_s=12.0),))
                 for i in range(7)],
        "command": [Command(seq=i, stamp_s=0.02 * i, accel_mps2=0.3, source="mpc") for i in range(50)],
        "heartbeat/acc": [Heartbeat(seq=i, stamp_s=1.0 * i, node="acc", state="running") for i in range(3)],
    }


def test_a_recording_reads_back_with_exact_counts_and_decodable_payloads(tmp_path):
    path = tmp_path / "run.mcap"
    msgs = _messages()
    frames = [encode_command(Command(seq=i, stamp_s=0.0, accel_mps2=0.01 * i, source="mpc"), i % 16).frame
              for i in range(13)]
    rec = McapRecorder(path, metadata={"scenario": "arcadia", "command": "pytest"})
    for topic, ms in msgs.items():
        for i, m in enumerate(ms):
            rec.write(topic, m, log_time_ns=i * STEP_NS)
    for i, f in enumerate(frames):
        rec.write_can("can/vcan0", f, log_time_ns=i * STEP_NS)
    assert not path.exists() and (tmp_path / "run.mcap.tmp").exists()  # atomic: in place only when closed
    rec.close()
    assert path.exists() and not (tmp_path / "run.mcap.tmp").exists()

    summary = summarize(path)
    expected = {f"ecoacc/{t}": len(ms) for t, ms in msgs.items()} | {"ecoacc/can/vcan0": 13}
    assert {t: s.count for t, s in summary.items()} == expected
    assert summary["ecoacc/state"].schema == "ecoacc.EgoState"
    assert summary["ecoacc/state"].rate_hz == pytest.approx(50.0, rel=1e-12)  # 49 intervals of 20 ms
    assert summary["ecoacc/heartbeat/acc"].rate_hz == pytest.approx(50.0, rel=1e-12)

    by_topic: dict[str, list] = {}
    for topic, m in iter_messages(path):
        by_topic.setdefault(topic, []).append(m)
    for t, ms in msgs.items():
        assert by_topic[f"ecoacc/{t}"] == ms  # decoded with from_bytes: equal to what was written
    assert [bytes.fromhex(d["data"]) for d in by_topic["ecoacc/can/vcan0"]] == [f.data for f in frames]

    # an independent reader: the mcap package itself, schemas and metadata included
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["ecoacc"] == {"scenario": "arcadia", "command": "pytest"}
        stats = reader.get_summary().statistics
        assert stats.message_count == sum(expected.values())
        schemas = {s.name: json.loads(s.data) for s in reader.get_summary().schemas.values()}
    assert schemas["ecoacc.Spat"] == Spat.json_schema()
    assert {s.encoding for s in reader.get_summary().schemas.values()} == {"jsonschema"}


def test_recording_from_the_bus(tmp_path):
    path = tmp_path / "bus.mcap"
    with SilBus.listen_local() as rx, SilBus.connect_to(rx.endpoint) as tx, McapRecorder(path) as rec:
        rec.record(rx, "state", EgoState)
        rec.record_can(rx, "vcan0")
        assert tx.wait_for_subscribers("state", 10.0) and tx.wait_for_subscribers("can/vcan0", 10.0)
        for i in range(20):
            tx.publish("state", EgoState(seq=i, stamp_s=0.02 * i, s_m=float(i), v_mps=1.0, a_mps2=0.0))
        frame = CanFrame(0x2A0, bytes(range(8)), timestamp_s=1.5)
        for i in range(4):
            tx.publish_bytes("can/vcan0", frame.to_gateway_bytes(origin=7, seq=i))
        deadline = time.monotonic() + 10.0
        while rec.count < 24 and time.monotonic() < deadline:
            time.sleep(0.01)
    assert {t: s.count for t, s in summarize(path).items()} == {"ecoacc/state": 20, "ecoacc/can/vcan0": 4}
    states = [m for t, m in iter_messages(path) if t == "ecoacc/state"]
    assert [m.seq for m in states] == list(range(20))
