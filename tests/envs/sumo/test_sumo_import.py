"""``ecoacc scenario from-osm`` / ``from-sumo``: a scenario from a map, checked against the map's
node coordinates, and the SUMO comparison on it (through the network built for it)."""

from __future__ import annotations

import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from ecoacc.cli import main
from ecoacc.config.scenario import load_scenario

pytest.importorskip("libsumo")
pytest.importorskip("sumolib")
pytestmark = pytest.mark.sumo

OSM = Path(__file__).parent / "data" / "arterial.osm"
MAIN_WAY = "100"
WGS84_A_M, WGS84_F = 6378137.0, 1 / 298.257223563
# [m] the route's length against the distance on the ellipsoid: UTM scale (0.9997 here, 97 km
# from zone 11's central meridian) plus the internal lanes through the junctions
LENGTH_TOL_M = 1.0
# [m] a stop line lies upstream of its signal node by the junction's half size (one side-street
# lane per direction, SUMO's 3.2 m lanes and corner radii)
STOP_SETBACK_M = (3.0, 10.0)


def _osm_distances() -> tuple[list[float], float]:
    """Distances [m] from the way's first node to each traffic_signals node and to its last node,
    along the parallel on the WGS84 ellipsoid (the way runs due east at constant latitude)."""
    root = ET.parse(OSM).getroot()
    nodes = {n.get("id"): n for n in root.iter("node")}
    way = next(w for w in root.iter("way") if w.get("id") == MAIN_WAY)
    refs = [nd.get("ref") for nd in way.iter("nd")]
    lat = math.radians(float(nodes[refs[0]].get("lat")))
    assert all(nodes[r].get("lat") == nodes[refs[0]].get("lat") for r in refs)
    e2 = WGS84_F * (2 - WGS84_F)
    radius = WGS84_A_M / math.sqrt(1 - e2 * math.sin(lat) ** 2) * math.cos(lat)  # of the parallel

    def dist(r):
        return radius * math.radians(float(nodes[r].get("lon")) - float(nodes[refs[0]].get("lon")))

    signals = [dist(r) for r in refs if any(t.get("v") == "traffic_signals" for t in nodes[r].iter("tag"))]
    return signals, dist(refs[-1])


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path / "cache"))


def test_from_osm_matches_the_map_both_ways(tmp_path, capsys):
    signals_m, total_m = _osm_distances()
    out, net = tmp_path / "east.toml", tmp_path / "map.net.xml"
    assert main(["scenario", "from-osm", str(OSM), "--route", MAIN_WAY, "--out", str(out),
                 "--net-out", str(net)]) == 0
    assert "3 signals" in capsys.readouterr().out
    sc = load_scenario(out)
    assert abs(sc.road.length_m - total_m) <= LENGTH_TOL_M
    assert len(sc.signals) == len(signals_m) == 3
    for sg, d in zip(sc.signals, signals_m, strict=True):
        assert STOP_SETBACK_M[0] <= d - sg.position_m <= STOP_SETBACK_M[1], (sg.position_m, d)
    assert sc.road.speed_limit_mps == 13.89 and sc.road.speed_zones == ()  # maxspeed=50 km/h
    for sg in sc.signals:  # netconvert's default program: 90 s cycle, the cross street's green as red
        assert sg.cycle_s == 90.0 and sg.green_s > 0.0 and sg.red_s > sg.yellow_s > 0.0
    assert sc.vehicle == load_scenario("arcadia").vehicle
    # the file is the short form a user edits: it extends its base and writes what the map gave,
    # and it is the importer's scenario exactly
    import tomllib

    from ecoacc.config.scenario import scenario_to_mapping
    from ecoacc.envs.sumo.importer import scenario_from_net

    raw = tomllib.loads(out.read_text("utf-8"))
    assert raw["extends"] == "arcadia" and "vehicle" not in raw and "acc" not in raw
    direct = scenario_from_net(net, [f"{MAIN_WAY}#{i}" for i in range(4)], load_scenario("arcadia"), name="east")
    def drop_text(m):  # the descriptions name the file read (the OSM extract or the net)
        return {**m, "description": "", "signals": [{**g, "source": ""} for g in m["signals"]]}

    assert drop_text(scenario_to_mapping(sc)) == drop_text(scenario_to_mapping(direct))
    # against the way (-100): the same road, the stop lines measured from the east end
    west = tmp_path / "west.toml"
    assert main(["scenario", "from-sumo", str(net), "--route=-100#3,-100#2,-100#1,-100#0",
                 "--out", str(west)]) == 0
    wsc = load_scenario(west)
    assert abs(wsc.road.length_m - total_m) <= LENGTH_TOL_M
    for sg, d in zip(wsc.signals, reversed(signals_m), strict=True):
        assert STOP_SETBACK_M[0] <= (total_m - d) - sg.position_m <= STOP_SETBACK_M[1]


@pytest.mark.parametrize(("route", "match"), [
    ("100#0,100#2", r"--route: got '100#0,100#2'; allowed: consecutive edges connected .*100#1"),
    ("100#0,nowhere", r"--route: got 'nowhere'; allowed: edge ids of the network"),
    ("201#1", r"--route: got '201#1'; allowed: a route through at least one junction with a traffic light"),
])
def test_from_sumo_bad_route_is_one_clear_line(tmp_path, capsys, route, match):
    net = tmp_path / "map.net.xml"
    assert main(["scenario", "from-osm", str(OSM), "--route", MAIN_WAY, "--out", str(tmp_path / "a.toml"),
                 "--net-out", str(net)]) == 0
    capsys.readouterr()
    out = tmp_path / "bad.toml"
    assert main(["scenario", "from-sumo", str(net), "--route", route, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("ecoacc: error: ")
    assert re.search(match, err), err
    assert not out.exists()


def test_osm_to_sumo_comparison_end_to_end(tmp_path, cache, capsys):
    """The documented commands: from-osm, then run without traffic and compare in SUMO traffic
    (the straight corridor built for the scenario): every trip completes, no red run, no collision."""
    out = tmp_path / "arterial.toml"
    assert main(["scenario", "from-osm", str(OSM), "--route", MAIN_WAY, "--out", str(out)]) == 0
    assert main(["run", str(out), "--traffic", "none"]) == 0
    assert "red violations   0   collisions 0" in capsys.readouterr().out
    cmp_dir = tmp_path / "cmp"
    assert main(["compare", str(out), "--traffic", "sumo", "--seeds", "1", "--out", str(cmp_dir)]) == 0
    table = json.loads((cmp_dir / "compare.json").read_text())["table"]
    assert {row["controller"] for row in table} >= {"eco-acc", "acc-only"}
    for row in table:
        assert (row["runs"], row["completed"], row["red_light_violations"], row["collisions"]) == (1, 1, 0, 0), row
        assert row["min_gap_m"] > 0.0
