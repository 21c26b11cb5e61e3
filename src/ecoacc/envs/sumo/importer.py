"""A scenario from a real map: a SUMO network (``from-sumo``) or an OpenStreetMap extract (``from-osm``).

:func:`scenario_from_net` reads a SUMO ``.net.xml`` with sumolib and follows a route (a list of
consecutive edge ids) on the rightmost lane that continues along it:

- ``road.length_m``: the sum of the route's lane lengths and of the internal (junction) lanes
  between them;
- ``signals[].position_m``: the end of the lane before each junction whose connection along the
  route is controlled by a traffic light (the stop line), from the route's start; a traffic
  light at the end of the last edge is not on the route;
- ``road.speed_limit_mps``: the speed limit over the longest total stretch of the route, and
  ``road.speed_zones`` where it differs (a junction's internal lane takes the limit of the edge
  before it); grades are not read (the route is flat unless the base scenario's file is edited);
- per signal, from the traffic light's first program (sorted by program id): ``cycle_s`` the sum
  of its phase durations, ``yellow_s`` and ``red_s`` the time the route's link shows yellow
  (``y``) and red (``r``, ``s``, ``u``), the rest green, and ``offset_s`` the start of the link's
  green in SUMO time (program offset plus the phases before the green). A program that is not
  one green, one yellow and one red block per cycle for that link, or a light without a program,
  gets the default program ``DEFAULT_CYCLE_S``/``DEFAULT_RED_S``/``DEFAULT_YELLOW_S``, offset 0
  (said in the signal's ``source``);
- ``queue_delay_s``: the base scenario's first signal's (learn real ones from signal history);
- the vehicle, the planner, the ACC, the traffic and the V2I settings: the base scenario's, with
  ``eco.max_travel_time_s`` the free-flow time plus every signal's red and yellow once plus
  ``TRAVEL_TIME_MARGIN_S`` (rounded up to 10 s).

:func:`osm_to_net` converts an OSM file with netconvert (``OSM_NETCONVERT_ARGS``: signals from
``highway=traffic_signals`` nodes, junction clusters joined, geometry simplified, UTM
projection); :func:`route_from_tokens` then also accepts OSM way ids: ``WAY`` stands for the
edges ``WAY#0, WAY#1, ...`` netconvert makes of the way (its direction of travel) and ``-WAY`` for
the opposite direction (``-WAY#n, ..., -WAY#0``). Lengths are those of the projected network
(UTM: within 0.1 % of the distances on the ellipsoid in a zone).

The SUMO comparison on such a scenario (``--traffic sumo``) runs on the straight corridor that
:mod:`ecoacc.envs.sumo.build` generates from it (same stop lines, length and limits), not on
the map's geometry.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tempfile
from collections import defaultdict
from pathlib import Path

from ecoacc.config.scenario import Pmf, RoadConfig, Scenario, SignalConfig, SpeedZone
from ecoacc.envs.sumo.build import find_netconvert, run_netconvert
from ecoacc.errors import ConfigError, SimulatorError

DEFAULT_CYCLE_S = 90.0  # [s] default program: cycle
DEFAULT_RED_S = 40.0  # [s] default program: red of the route's link
DEFAULT_YELLOW_S = 4.0  # [s] default program: yellow
TRAVEL_TIME_MARGIN_S = 30.0  # [s] eco.max_travel_time_s beyond free flow plus every red and yellow
SPEED_DECIMALS = 2  # speed limits rounded to 0.01 m/s (netconvert writes km/h limits so)
LENGTH_DECIMALS = 2  # positions and lengths rounded to 1 cm
OSM_NETCONVERT_ARGS = (
    "--geometry.remove", "true", "--junctions.join", "true", "--tls.guess-signals", "true",
    "--tls.discard-simple", "true", "--tls.join", "true", "--tls.default-type", "static",
    "--roundabouts.guess", "true", "--ramps.guess", "true", "--output.original-names", "true",
    "--output.street-names", "true", "--no-turnarounds", "true", "--no-warnings", "true", "--seed", "0",
)
_GREEN, _YELLOW, _RED = "green", "yellow", "red"
_LINK_CLASS = {"G": _GREEN, "g": _GREEN, "y": _YELLOW, "Y": _YELLOW, "r": _RED, "s": _RED, "u": _RED}


def read_net(path: str | Path):
    """The SUMO network at ``path`` (sumolib, with internal lanes and programs)."""
    try:
        import sumolib
    except ImportError as exc:
        raise SimulatorError(f"sumolib is not installed ({exc}); pip install \"ecoacc[sumo]\"") from None
    p = Path(path)
    if not p.is_file():
        raise ConfigError("NET", str(path), "the path of a SUMO .net.xml file")
    try:
        return sumolib.net.readNet(str(p), withInternal=True, withPrograms=True)
    except Exception as exc:  # noqa: BLE001 - sumolib raises SAX and value errors on bad files
        raise ConfigError("NET", str(path), f"a readable SUMO network ({type(exc).__name__}: {exc})") from None


def route_from_tokens(net, tokens: list[str], *, osm_ways: bool = False) -> list:
    """The route's edges (sumolib) from edge ids (and, with ``osm_ways``, OSM way ids)."""
    if not tokens:
        raise ConfigError("--route", "", "a comma-separated list of edge ids")
    by_id = {e.getID(): e for e in net.getEdges(withInternal=False)}
    edges = []
    for tok in tokens:
        if tok in by_id:
            edges.append(by_id[tok])
            continue
        m = re.fullmatch(r"(-?)(\d+)", tok) if osm_ways else None
        parts = []
        if m:
            pat = re.compile(re.escape(tok) + r"#(\d+)")
            parts = sorted(((int(mm.group(1)), e) for i, e in by_id.items() if (mm := pat.fullmatch(i))),
                           key=lambda t: t[0], reverse=bool(m.group(1)))
        if not parts:
            sample = ", ".join(sorted(by_id)[:6])
            what = "OSM way ids of the map or edge ids of its network" if osm_ways else "edge ids of the network"
            raise ConfigError("--route", tok, f"{what} (e.g. {sample}, ...)")
        edges.extend(e for _, e in parts)
    for a, b in zip(edges, edges[1:], strict=False):
        if b not in a.getOutgoing():
            nxt = ", ".join(sorted(e.getID() for e in a.getOutgoing())) or "none"
            raise ConfigError("--route", f"{a.getID()},{b.getID()}",
                              f"consecutive edges connected in the network (from {a.getID()}: {nxt})")
    return edges


def _via_length_m(net, conn) -> float:
    """Length of the chain of internal lanes of a connection [m]."""
    total, via, seen = 0.0, conn.getViaLaneID(), set()
    while via and via not in seen:
        seen.add(via)
        lane = net.getLane(via)
        total += lane.getLength()
        nxt = [c.getViaLaneID() for c in lane.getOutgoing() if c.getViaLaneID()]
        via = nxt[0] if nxt else None
    return total


def _link_program(net, tls_id: str, link: int) -> tuple[float, float, float, float, str] | None:
    """``(cycle, red, yellow, offset, program id)`` of one link of a traffic light, or None."""
    tls = net.getTLS(tls_id)
    programs = tls.getPrograms() if tls is not None else {}
    if not programs:
        return None
    pid = sorted(programs)[0]
    prog = programs[pid]
    phases = [(float(ph.duration), _LINK_CLASS.get(ph.state[link]) if link < len(ph.state) else None)
              for ph in prog.getPhases()]
    if not phases or any(c is None or d < 0.0 for d, c in phases):
        return None
    cycle = sum(d for d, _ in phases)
    # rotate to the start of a green block; then it must read green+, yellow+, red+
    starts = [i for i, (_, c) in enumerate(phases) if c == _GREEN and phases[i - 1][1] != _GREEN]
    if cycle <= 0.0 or len(starts) != 1:
        return None
    i0 = starts[0]
    seq = phases[i0:] + phases[:i0]
    blocks = [c for j, (_, c) in enumerate(seq) if j == 0 or c != seq[j - 1][1]]
    if blocks != [_GREEN, _YELLOW, _RED]:
        return None
    red = sum(d for d, c in seq if c == _RED)
    yellow = sum(d for d, c in seq if c == _YELLOW)
    offset = math.fmod(float(prog.getOffset()) + sum(d for d, _ in phases[:i0]), cycle)
    return cycle, red, yellow, offset, pid


def scenario_from_net(net_path: str | Path, route: list[str], base: Scenario, *, name: str,
                      osm_ways: bool = False, source: str | None = None) -> Scenario:
    """The scenario of ``route`` on the SUMO network ``net_path`` (see the module docstring)."""
    net = read_net(net_path)
    edges = route_from_tokens(net, route, osm_ways=osm_ways)
    src = source or f"SUMO network {Path(net_path).name}"
    s = 0.0
    pieces: list[tuple[float, float]] = []  # (length, speed limit) along the route
    stops: list[tuple[float, str, int]] = []  # (position, traffic light, link index)
    for i, edge in enumerate(edges):
        nxt = edges[i + 1] if i + 1 < len(edges) else None
        conns = sorted(edge.getOutgoing()[nxt], key=lambda c: c.getFromLane().getIndex()) if nxt else []
        lane = conns[0].getFromLane() if conns else edge.getLanes()[0]
        speed = round(lane.getSpeed(), SPEED_DECIMALS)
        s += lane.getLength()
        pieces.append((lane.getLength(), speed))
        if not conns:
            continue
        if conns[0].getTLSID():
            stops.append((s, conns[0].getTLSID(), conns[0].getTLLinkIndex()))
        via = _via_length_m(net, conns[0])
        s += via
        pieces.append((via, speed))
    length = round(s, LENGTH_DECIMALS)
    if not stops:
        raise ConfigError("--route", ",".join(e.getID() for e in edges),
                          "a route through at least one junction with a traffic light (before its last edge)")
    road = _road(pieces, length)
    first = base.signals[0].queue_delay_s if base.signals else Pmf()
    signals = []
    for k, (pos, tls_id, link) in enumerate(stops):
        timing = _link_program(net, tls_id, link)
        if timing is None:
            cycle, red, yellow, offset = DEFAULT_CYCLE_S, DEFAULT_RED_S, DEFAULT_YELLOW_S, 0.0
            how = f"traffic light {tls_id!r}: default program (none usable for link {link} in the network)"
        else:
            cycle, red, yellow, offset, pid = timing
            how = f"traffic light {tls_id!r}, program {pid!r}, link {link}"
        signals.append(SignalConfig(
            position_m=round(pos, LENGTH_DECIMALS), cycle_s=cycle, red_s=red, yellow_s=yellow,
            offset_s=round(offset, 3), queue_delay_s=first, name=f"Signal {k + 1} ({tls_id})",
            source=f"{src}: {how}; queue delay of the base scenario {base.name!r}"))
    t_max = road.free_flow_time_s() + sum(sg.red_s + sg.yellow_s for sg in signals) + TRAVEL_TIME_MARGIN_S
    eco = dataclasses.replace(base.eco, max_travel_time_s=math.ceil(t_max / 10.0) * 10.0)
    if eco.final_speed_mps is not None and eco.final_speed_mps > road.speed_limit_at(road.length_m):
        eco = dataclasses.replace(eco, final_speed_mps=None)
    route_text = ",".join(e.getID() for e in edges)
    return base.replace(
        name=name, road=road, signals=tuple(signals), eco=eco,
        description=f"{src}, route {route_text}: {length:g} m, {len(signals)} signals "
        f"(vehicle and controller settings of {base.name!r})",
    )


def _road(pieces: list[tuple[float, float]], length_m: float) -> RoadConfig:
    """Speed limit (the longest-driven one) and zones from ``(length, limit)`` pieces."""
    total: dict[float, float] = defaultdict(float)
    for d, v in pieces:
        total[v] += d
    default = max(total, key=lambda v: (total[v], v))
    zones: list[list[float]] = []
    s = 0.0
    for d, v in pieces:
        a, s = s, s + d
        if v == default or d < 10.0**-LENGTH_DECIMALS:
            continue
        if zones and zones[-1][2] == v and abs(zones[-1][1] - round(a, LENGTH_DECIMALS)) < 1e-9:
            zones[-1][1] = round(s, LENGTH_DECIMALS)
        else:
            zones.append([round(a, LENGTH_DECIMALS), round(s, LENGTH_DECIMALS), v])
    return RoadConfig(
        length_m=length_m, speed_limit_mps=default,
        speed_zones=tuple(SpeedZone(start_m=a, end_m=min(b, length_m), limit_mps=v) for a, b, v in zones),
    )


def osm_to_net(osm_path: str | Path, net_out: Path) -> Path:
    """Convert an OSM file to a SUMO network with netconvert (``OSM_NETCONVERT_ARGS``)."""
    p = Path(osm_path)
    if not p.is_file():
        raise ConfigError("OSM", str(osm_path), "the path of an OpenStreetMap .osm file")
    exe = find_netconvert()
    run_netconvert(exe, ["--osm-files", str(p), "-o", str(net_out), *OSM_NETCONVERT_ARGS])
    return net_out


def scenario_from_osm(osm_path: str | Path, route: list[str], base: Scenario, *, name: str,
                      net_out: Path | None = None) -> Scenario:
    """The scenario of ``route`` (OSM way ids or edge ids) on the OSM map ``osm_path``."""
    src = f"OSM {Path(osm_path).name} (netconvert)"
    if net_out is not None:
        osm_to_net(osm_path, net_out)
        return scenario_from_net(net_out, route, base, name=name, osm_ways=True, source=src)
    with tempfile.TemporaryDirectory(prefix="ecoacc-osm-") as d:
        net = osm_to_net(osm_path, Path(d) / "map.net.xml")
        return scenario_from_net(net, route, base, name=name, osm_ways=True, source=src)
