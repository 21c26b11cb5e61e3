"""The SUMO network of any scenario: stop lines where the scenario says, zones, the cache."""

from __future__ import annotations

import dataclasses
import logging
import threading
from pathlib import Path

import pytest

from ecoacc.config.scenario import SpeedZone, load_scenario
from ecoacc.errors import SimulatorError

pytest.importorskip("libsumo")
sumolib = pytest.importorskip("sumolib")
pytestmark = pytest.mark.sumo

from sumolib.geomhelper import polyLength  # noqa: E402

from ecoacc.envs.sumo import build  # noqa: E402
from ecoacc.envs.sumo import network as sn  # noqa: E402

STOPS_M = (150.0, 520.0, 905.5)
ZONE = SpeedZone(start_m=300.0, end_m=700.0, limit_mps=11.0)
STOP_TOL_M = 0.01  # [m] the generator's promise


def _three(stops=STOPS_M, zones=(ZONE,)):
    base = load_scenario("arcadia")
    sigs = tuple(dataclasses.replace(s, position_m=p) for s, p in zip(base.signals, stops, strict=False))
    road = dataclasses.replace(base.road, length_m=1200.0, speed_zones=tuple(zones))
    return base.replace(name="three", road=road, signals=sigs)


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path))
    return tmp_path / "sumo"


def test_built_network_has_the_scenarios_stop_lines_and_zone_limits(cache):
    """Read back with sumolib: the eastbound lane into each traffic light ends at position_m (s = x,
    and the lanes' geometric lengths along the route from x = 0 agree; SUMO stores the internal
    lane of a zone node, which has no area, as 0.1 m long, so its stored length is not used), and
    every main-road lane drives at the scenario's limit at its middle (the zone boundaries are
    150+ m from any stop line)."""
    sc = _three()
    net_path, route_path = build.corridor_files(sc)
    assert net_path.parent.parent == cache and route_path.is_file()
    net = sumolib.net.readNet(str(net_path), withInternal=True)
    tls_ids = sorted(t.getID() for t in net.getTrafficLights())
    assert tls_ids == ["J1", "J2", "J3"]
    for k, want in enumerate(STOPS_M, start=1):
        into = [e for e in net.getNode(f"J{k}").getIncoming() if e.getID().startswith("EB")]
        assert len(into) == 1
        end_x = into[0].getLanes()[0].getShape()[-1][0]
        assert abs(end_x - want) <= STOP_TOL_M, (k, end_x, want)
    # along the route: the ego's route edges, their lane-0 lengths and the internal lanes between
    edges = sn.load_corridor(net_path).route_edges
    s = net.getEdge(edges[0]).getLanes()[0].getShape()[0][0]  # x of the network's west end
    found = []
    for a, b in zip(edges, edges[1:], strict=False):
        lane = net.getEdge(a).getLanes()[0]
        s += polyLength(lane.getShape())
        conn = next(c for c in net.getEdge(a).getOutgoing()[net.getEdge(b)] if c.getFromLane().getIndex() == 0)
        if conn.getTLSID():
            found.append(s)
        s += polyLength(net.getLane(conn.getViaLaneID()).getShape())
    assert found == pytest.approx(STOPS_M, abs=STOP_TOL_M)
    for e in net.getEdges(withInternal=False):
        if e.getID().startswith(("EB", "WB")):
            (x0, _), (x1, _) = e.getShape()[0], e.getShape()[-1]
            mid = min(max(0.5 * (x0 + x1), 0.0), 1200.0)
            assert e.getSpeed() == pytest.approx(sc.road.speed_limit_at(mid)), e.getID()
    assert {round(e.getSpeed(), 2) for e in net.getEdges() if e.getID().startswith("EB")} == {11.0, 15.0}


def test_second_use_hits_the_cache_without_netconvert(cache, monkeypatch):
    sc = _three()
    net_path, _ = build.corridor_files(sc)
    mtime, runs = net_path.stat().st_mtime_ns, build.netconvert_runs
    monkeypatch.setattr(build, "sumo_tool", lambda name: None)  # netconvert gone: the cache must do
    again, _ = build.corridor_files(sc)
    assert again == net_path and net_path.stat().st_mtime_ns == mtime and build.netconvert_runs == runs
    moved = _three(stops=(150.0, 520.0, 910.0))  # another network: needs netconvert, which is missing
    with pytest.raises(SimulatorError, match=r'netconvert, which is not installed: pip install "ecoacc\[sumo\]"'):
        build.corridor_files(moved)


def test_arcadia_keeps_the_shipped_files_and_a_zone_builds_its_own(cache):
    arcadia = load_scenario("arcadia")
    assert build.corridor_files(arcadia) == (sn.data_dir() / sn.NET_FILE, sn.data_dir() / sn.ROUTE_FILE)
    road = dataclasses.replace(arcadia.road, speed_zones=(SpeedZone(start_m=700.0, end_m=1000.0, limit_mps=11.0),))
    zoned, _ = build.corridor_files(arcadia.replace(road=road))
    assert zoned.parent.parent == cache
    assert build.network_key(arcadia) != build.network_key(arcadia.replace(road=road))
    # what does not shape the network does not change the key: timings, vehicle, planner
    retimed = arcadia.replace(signals=tuple(dataclasses.replace(s, cycle_s=120.0, red_s=50.0) for s in arcadia.signals))
    assert build.network_key(retimed) == build.network_key(arcadia)


def test_concurrent_builds_of_one_network_build_it_once(cache, caplog):
    sc = _three(zones=())
    got: list[Path] = []
    errors: list[BaseException] = []

    def worker():
        try:
            got.append(build.cached_corridor(sc))
        except BaseException as exc:  # noqa: BLE001
            errors.append(exc)

    with caplog.at_level(logging.WARNING, logger=build.__name__):
        threads = [threading.Thread(target=worker) for _ in range(3)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    assert not errors and len(set(got)) == 1
    assert sum("building the SUMO network" in r.getMessage() for r in caplog.records) == 1
    assert sorted(p.name for p in cache.iterdir() if p.is_dir()) == [got[0].name]  # no temp folder left
    assert sn.load_corridor(got[0] / sn.NET_FILE).stop_lines_m == pytest.approx(STOPS_M, abs=STOP_TOL_M)
