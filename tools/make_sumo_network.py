"""Regenerate the SUMO corridor shipped in ``src/ecoacc/data/sumo/`` (network and demand).

Usage::

    python tools/make_sumo_network.py [--scenario arcadia|PATH] [--out src/ecoacc/data/sumo]

Needs ``netconvert`` from the ``eclipse-sumo`` wheel (``pip install eclipse-sumo==1.28.*``) or
on ``PATH`` / ``$SUMO_HOME/bin``. The run-time environment needs only ``libsumo``.

What it writes
--------------
- ``corridor.net.xml``: a straight main road (layout in :mod:`ecoacc.envs.sumo.network`), two lanes
  per direction at the scenario's speed limit, one side street per signal (one lane per
  direction, 40 km/h), a traffic light at every intersection (its program is replaced at run
  time by one built from the scenario). Node positions are corrected iteratively until every
  eastbound stop line lies within 0.01 m of the scenario's ``position_m``.
- ``corridor.rou.xml``: random (Bernoulli per second) arrivals on every entry, each entry with a
  ``routeDistribution`` over all its routes, whose probabilities follow the turn ratios below
  at every intersection passed (vehicles turn at intersections by probability).

Evening-peak volumes (plausible values, not counts from Arcadia; the paper's detector data are
not published)
- Main road 900 veh/h eastbound and 800 veh/h westbound (two lanes): 400-450 veh/h/lane, the
  range of a 4-lane suburban signalised arterial at LOS C-D in the peak hour (HCM 6th ed.,
  urban street facilities, Exhibit 16-14 service volumes for a 4-lane arterial: ~1500-2000
  veh/h/direction at LOS E capacity with 0.45 g/C; FHWA Traffic Signal Timing Manual 2nd ed.,
  ch. 3: 400-600 veh/h/lane typical for peak arterial through lanes).
- Side streets 150 veh/h per approach, 300 veh/h at the major cross street (signal 4):
  collector/local cross streets of 150-400 veh/h per approach (FHWA Signal Timing Manual,
  minor-street volumes at signalised arterial intersections).
- Turn ratios: from the main road 8 % right and 5 % left at every intersection; from a side
  street 35 % right, 25 % left, 40 % through (typical peak-hour shares; HCM default
  left/right-turn percentages of 10 % on major approaches).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from ecoacc.config.scenario import load_scenario
from ecoacc.envs.sumo import network as sn
from ecoacc.envs.sumo.backend import sumo_tool

MAIN_EB_VPH = 900.0  # [veh/h] eastbound main-road entry volume
MAIN_WB_VPH = 800.0  # [veh/h] westbound main-road entry volume
SIDE_VPH = 150.0  # [veh/h] per side-street approach
MAJOR_SIDE_VPH = 300.0  # [veh/h] per approach of the major cross street
MAJOR_SIDE_INDEX = 3  # 0-based signal index of the major cross street (signal 4)
MAIN_RIGHT = 0.08  # [-] main-road right-turn share at each intersection
MAIN_LEFT = 0.05  # [-] main-road left-turn share
SIDE_RIGHT = 0.35  # [-] side-street right-turn share
SIDE_LEFT = 0.25  # [-] side-street left-turn share
INITIAL_JUNCTION_HALF_M = 8.0  # [m] first guess of stop line to node centre
POSITION_TOL_M = 0.01  # [m] stop lines placed this close to the scenario
MAX_ITER = 6
S_PER_H = 3600.0  # [s/h]


def find_netconvert() -> str:
    exe = sumo_tool("netconvert")
    if exe is None:
        sys.exit("netconvert not found: pip install 'eclipse-sumo==1.28.*' or set SUMO_HOME")
    return exe


def write_plain(tmp: Path, xs: list[float], length_m: float, v_main: float) -> None:
    n = len(xs)
    nodes = ET.Element("nodes")
    ET.SubElement(nodes, "node", id="w", x=f"{-sn.ENTRY_LENGTH_M}", y="0", type="priority")
    for k, x in enumerate(xs, start=1):
        ET.SubElement(nodes, "node", id=f"J{k}", x=f"{x:.4f}", y="0", type="traffic_light")
        ET.SubElement(nodes, "node", id=f"N{k}", x=f"{x:.4f}", y=f"{sn.SIDE_LENGTH_M}",
                      type="priority")
        ET.SubElement(nodes, "node", id=f"S{k}", x=f"{x:.4f}", y=f"{-sn.SIDE_LENGTH_M}",
                      type="priority")
    ET.SubElement(nodes, "node", id="e", x=f"{length_m + sn.EXIT_EXTRA_M}", y="0",
                  type="priority")
    ET.ElementTree(nodes).write(tmp / "c.nod.xml")
    seq = ["w", *(f"J{k}" for k in range(1, n + 1)), "e"]
    edges = ET.Element("edges")
    main = {"numLanes": str(sn.MAIN_LANES), "speed": f"{v_main}", "priority": "3"}
    side = {"numLanes": str(sn.SIDE_LANES), "speed": f"{sn.SIDE_SPEED_MPS}", "priority": "1"}
    for k in range(n + 1):
        ET.SubElement(edges, "edge", id=sn.edge_eb(k), to=seq[k + 1], **{"from": seq[k]}, **main)
        ET.SubElement(edges, "edge", id=sn.edge_wb(k), to=seq[k], **{"from": seq[k + 1]}, **main)
    for k in range(1, n + 1):
        for end in ("N", "S"):
            ET.SubElement(edges, "edge", id=f"{end}{k}in", to=f"J{k}", **{"from": f"{end}{k}"},
                          **side)
            ET.SubElement(edges, "edge", id=f"{end}{k}out", to=f"{end}{k}", **{"from": f"J{k}"},
                          **side)
    ET.ElementTree(edges).write(tmp / "c.edg.xml")


def run_netconvert(exe: str, tmp: Path, out: Path) -> None:
    cmd = [exe, "-n", str(tmp / "c.nod.xml"), "-e", str(tmp / "c.edg.xml"), "-o", str(out),
           "--no-turnarounds", "true", "--tls.default-type", "static",
           "--offset.disable-normalization", "true", "--junctions.corner-detail", "5",
           "--no-warnings", "true", "--seed", "0"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if res.returncode != 0:
        sys.exit(f"netconvert failed:\n{res.stderr}")


def main_routes(n: int, start: int, eastbound: bool) -> list[tuple[list[str], float]]:
    """Routes on the main road entering before junction ``start`` (1-based), with probs."""
    out, p_stay = [], 1.0
    ks = range(start, n + 1) if eastbound else range(start, 0, -1)
    edges: list[str] = []
    for k in ks:
        edges.append(sn.edge_eb(k - 1) if eastbound else sn.edge_wb(k))
        right, left = (f"S{k}out", f"N{k}out") if eastbound else (f"N{k}out", f"S{k}out")
        out.append(([*edges, right], p_stay * MAIN_RIGHT))
        out.append(([*edges, left], p_stay * MAIN_LEFT))
        p_stay *= 1.0 - MAIN_RIGHT - MAIN_LEFT
    edges.append(sn.edge_eb(n) if eastbound else sn.edge_wb(0))
    out.append((edges, p_stay))
    return out


def write_demand(path: Path, n: int) -> None:
    root = ET.Element("routes")
    ET.SubElement(root, "vType", id="car", vClass="passenger", length="4.5", minGap="2.5",
                  accel="2.6", decel="4.5", emergencyDecel="9", sigma="0.5", speedDev="0.1",
                  lcKeepRight="0")  # US arterials: no keep-right rule, both lanes used
    entries: list[tuple[str, float, list[tuple[list[str], float]]]] = []
    entries.append(("mainEB", MAIN_EB_VPH, main_routes(n, 1, True)))
    entries.append(("mainWB", MAIN_WB_VPH, main_routes(n, n, False)))
    for k in range(1, n + 1):
        vph = MAJOR_SIDE_VPH if k - 1 == MAJOR_SIDE_INDEX else SIDE_VPH
        for end, other in (("N", "S"), ("S", "N")):
            # heading south from N: right turn goes west; from S heading north: right goes east
            east_is_right = end == "S"
            routes = [([f"{end}{k}in", f"{other}{k}out"], 1.0 - SIDE_RIGHT - SIDE_LEFT)]
            for share, east in ((SIDE_RIGHT, east_is_right), (SIDE_LEFT, not east_is_right)):
                if east:
                    cont = main_routes(n, k + 1, True) if k < n else [([sn.edge_eb(n)], 1.0)]
                    first = sn.edge_eb(k)
                else:
                    cont = main_routes(n, k - 1, False) if k > 1 else [([sn.edge_wb(0)], 1.0)]
                    first = sn.edge_wb(k - 1)
                for edges, p in cont:
                    tail = edges[1:] if edges[0] == first else edges
                    routes.append(([f"{end}{k}in", first, *tail], share * p))
            entries.append((f"{end}{k}", vph, routes))
    for name, _, routes in entries:
        dist = ET.SubElement(root, "routeDistribution", id=f"rd_{name}")
        for j, (edges, p) in enumerate(routes):
            ET.SubElement(dist, "route", id=f"r_{name}_{j}", edges=" ".join(edges),
                          probability=f"{p:.6f}")
    for name, vph, _ in entries:
        ET.SubElement(root, "flow", id=f"f_{name}", type="car", route=f"rd_{name}", begin="0",
                      end="1e9", probability=f"{vph / S_PER_H:.6f}", departLane="random",
                      departSpeed="max", departPos="base")
    ET.indent(root)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="arcadia")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1]
                    / "src" / "ecoacc" / "data" / "sumo")
    args = ap.parse_args(argv)
    sc = load_scenario(args.scenario)
    stops = [sg.position_m for sg in sc.signals]
    xs = [s + INITIAL_JUNCTION_HALF_M for s in stops]
    exe = find_netconvert()
    args.out.mkdir(parents=True, exist_ok=True)
    net_path = args.out / sn.NET_FILE
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for it in range(MAX_ITER):
            write_plain(tmp, xs, sc.road.length_m, sc.road.speed_limit_mps)
            run_netconvert(exe, tmp, net_path)
            got = sn.load_corridor(net_path).stop_lines_m
            err = [g - s for g, s in zip(got, stops, strict=True)]
            print(f"iteration {it}: max stop-line error {max(map(abs, err)):.4f} m")
            if max(map(abs, err)) <= POSITION_TOL_M:
                break
            xs = [x - e for x, e in zip(xs, err, strict=True)]
        else:
            sys.exit("stop lines did not converge")
    write_demand(args.out / sn.ROUTE_FILE, len(stops))
    print(f"wrote {net_path} and {args.out / sn.ROUTE_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
