"""The Zenoh bus between sessions: delivery, drop/stale/malformed counters, latency; the CAN gateway
between two processes."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("zenoh")
can = pytest.importorskip("can")

from ecoacc.sil.bus import BusConfig, SilBus  # noqa: E402
from ecoacc.sil.can import CanGateway, CanLink, CanLinkConfig  # noqa: E402
from ecoacc.sil.messages import Command, EgoState  # noqa: E402

SRC = Path(__file__).resolve().parents[2] / "src"


def _wait(pred, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not pred():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


def _state(seq: int) -> EgoState:
    return EgoState(seq=seq, stamp_s=0.02 * seq, s_m=float(seq), v_mps=10.0, a_mps2=0.0)


def test_the_drop_counter_counts_injected_seq_gaps_exactly():
    with SilBus.listen_local() as rx, SilBus.connect_to(rx.endpoint) as tx:
        got: list[EgoState] = []
        rx.subscribe("state", EgoState, got.append)
        assert tx.wait_for_subscribers("state", 10.0)
        seqs = [*range(0, 10), *range(13, 20), *range(27, 30)]  # gaps of 3 and 7
        for s in seqs:
            tx.publish("state", _state(s))
        tx.publish("state", _state(15))  # a repeated, old one: stale
        tx.publish_bytes("state", b"not json")
        bad_version = json.loads(_state(30).to_bytes())
        bad_version["version"] = 99
        tx.publish_bytes("state", json.dumps(bad_version).encode())
        tx.publish("state", _state(31))  # the bad version 30 is not delivered: 30 counts as dropped
        assert _wait(lambda: rx.stats("state").received == len(seqs) + 1 and rx.stats("state").malformed == 2)
        st = rx.stats("state")
        assert (st.received, st.dropped, st.stale, st.malformed, st.last_seq) == (21, 3 + 7 + 1, 1, 2, 31)
        assert [m.seq for m in got] == [*seqs, 31]  # in order, the bad ones not delivered
        assert (got[3].s_m, got[3].stamp_s, got[3].v_mps) == (3.0, 0.06, 10.0)
        assert "version 99" in rx.last_error("state")
        # latency on one machine's loopback: positive and far under a control step (20 ms)
        assert st.latency.count == 21 and 0.0 < st.latency.p50_s < 0.02


def test_a_restarted_publisher_is_delivered_from_seq_0_and_counted_as_a_restart():
    """A node that starts again publishes from seq 0 in a new session: its messages are not
    stale (a repeat within one session still is), and no loss is made up across the two lives."""
    with SilBus.listen_local() as rx:
        got: list[int] = []
        rx.subscribe("state", EgoState, lambda m: got.append(m.seq))
        with SilBus.connect_to(rx.endpoint) as first:
            assert first.wait_for_subscribers("state", 10.0)
            for s in range(40):
                first.publish("state", _state(s))
            first.publish("state", _state(39))  # a repeat within the same life: stale
            assert _wait(lambda: rx.stats("state").stale == 1)
        with SilBus.connect_to(rx.endpoint) as second:
            assert second.wait_for_subscribers("state", 10.0)
            for s in (0, 1, 2, 4):  # 3 lost in the new life
                second.publish("state", _state(s))
            assert _wait(lambda: rx.stats("state").received == 44)
        st = rx.stats("state")
        assert (st.received, st.stale, st.restarts, st.dropped, st.last_seq) == (44, 1, 1, 1, 4)
        assert got == [*range(40), 0, 1, 2, 4]


def test_a_session_on_a_taken_port_is_an_error_not_a_hang():
    with SilBus.listen_local() as a:
        with pytest.raises(Exception, match="cannot open the Zenoh session"):
            SilBus(BusConfig(listen=(a.endpoint,)))
    with pytest.raises(ValueError, match="bus.connect: got 'localhost:7447'"):
        BusConfig(connect=("localhost:7447",))


CHILD = r"""
import json, sys
from ecoacc.sil.bus import SilBus
from ecoacc.sil.can import CanGateway, CanLink, CanLinkConfig, VehicleStatus
endpoint, out, n, channel = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
cfg = CanLinkConfig(channel=channel, timeout_s=10.0)
bus = SilBus.connect_to(endpoint)
link = CanLink(cfg, log_path=out + "/child.log")
gw = CanGateway(bus, cfg)  # after the link: every forwarded frame has a reader
assert bus.wait_for_subscribers("can/" + channel, 10.0)
rows = []
while len(rows) < n:
    r = link.receive()
    if r.status == "timed_out":
        break
    rows.append([r.status, r.frame.arbitration_id, r.frame.data.hex(), r.counter])
    if r.ok:  # answer each command with a status frame: the other direction
        link.send_status(VehicleStatus(v_mps=0.01 * len(rows), a_mps2=r.value.accel_mps2, state="active",
                                       standstill=False))
json.dump({"rows": rows, "dropped": gw.dropped, "to_can": gw.to_can}, open(out + "/child.json", "w"))
import time; time.sleep(0.3)  # let the last status frames leave
gw.close(); link.close(); bus.close()
"""


def test_can_frames_cross_the_zenoh_gateway_between_two_processes(tmp_path):
    n, channel = 120, "vcan7"
    cfg = CanLinkConfig(channel=channel, timeout_s=10.0)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])}
    with SilBus.listen_local() as bus, CanLink(cfg) as link, CanGateway(bus, cfg) as gw:
        proc = subprocess.Popen([sys.executable, "-c", CHILD, bus.endpoint, str(tmp_path), str(n), channel],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            assert bus.wait_for_subscribers(f"can/{channel}", 30.0), "the child's gateway never subscribed"
            sent = [link.send_command(Command(seq=i, stamp_s=0.02 * i, accel_mps2=-2.0 + 0.03 * i, source="mpc"))
                    for i in range(n)]
            assert all(s.status == "ok" for s in sent)
            back = []
            while len(back) < n and (r := link.receive()).status != "timed_out":  # 10 s without a frame: stop
                back.append(r)
            _, err = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
        assert proc.returncode == 0, err[-2000:]
        # the other direction: every status frame, in order, checked (counter and CRC)
        assert [b.status for b in back] == ["ok"] * n
        assert [round(b.value.v_mps, 2) for b in back] == [round(0.01 * (i + 1), 2) for i in range(n)]
        assert gw.to_zenoh == n and gw.to_can == n and gw.dropped == 0
    child = json.loads((tmp_path / "child.json").read_text())
    # in order, the same bytes, every counter accepted
    assert child["rows"] == [["ok", 0x2A0, s.frame.data.hex(), i % 16] for i, s in enumerate(sent)]
    assert child["dropped"] == 0 and child["to_can"] == n
    # the child's candump log holds every frame: n commands received, n status frames sent
    lines = (tmp_path / "child.log").read_text().splitlines()
    rx = [ln for ln in lines if ln.endswith(" R")]
    tx = [ln for ln in lines if ln.endswith(" T")]
    assert len(lines) == 2 * n and len(rx) == n and len(tx) == n
    assert [re.fullmatch(rf"\(\d+\.\d{{6}}\) {channel} 2A0#([0-9A-F]{{16}}) R", ln).group(1) for ln in rx] == [
        s.frame.data.hex().upper() for s in sent]
    assert [m.arbitration_id for m in can.CanutilsLogReader(tmp_path / "child.log") if not m.is_rx] == [0x2B0] * n
    assert proc.poll() is not None  # no orphan
