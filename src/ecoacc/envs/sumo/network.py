"""The SUMO corridor network: layout, parsing of the shipped ``.net.xml`` and signal programs.

Layout (written by :mod:`ecoacc.envs.sumo.build`, shipped in ``ecoacc/data/sumo/``): a straight
main road along the x axis, two lanes per direction, the ego route eastbound. The ego's route
coordinate ``s`` *is* the x coordinate (the road is straight, so lane lengths equal their
geometric lengths): ``s = 0`` is the ego's start, the network begins ``ENTRY_LENGTH_M``
upstream of it so that background traffic streams in from behind. Intersection ``k`` (1-based)
has node ``J{k}``; its eastbound stop line (the end of lane ``EB{k-1}_0``) lies at the scenario's
``signals[k-1].position_m``. Side streets ``N{k}``/``S{k}`` have one lane per direction. A speed
zone boundary between junctions splits the main road with a plain node: segment ``k`` is then
``EB{k}z0, EB{k}z1, ..., EB{k}`` eastbound (``EB{k}`` still ends at junction ``k + 1``).

Signal programs (:func:`write_signal_programs`) follow the scenario's convention exactly for the
main road (green ``cycle - yellow - red``, then ``yellow``, then ``red``; green onset of cycle 0
at ``offset_s``), and share the red among an all-red clearance, the side-street green, its
yellow and a second all-red. The ``actuated`` variant extends the side-street green by up to
``ACTUATED_MAX_EXTENSION_S`` while SUMO's loop detectors on the side approaches see traffic
(gap-out at ``ACTUATED_MAX_GAP_S``), so the main-road red lasts ``red_s`` to
``red_s + ACTUATED_MAX_EXTENSION_S`` (the cycle stretches by the same amount: no coordination).

This module only reads and writes XML; the simulator itself is driven by
:mod:`ecoacc.envs.sumo.corridor`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ecoacc.choices import SUMO_SIGNAL_MODES
from ecoacc.config.scenario import Scenario, SignalConfig
from ecoacc.errors import ConfigError, SimulatorError

ENTRY_LENGTH_M = 300.0  # [m] main road upstream of the ego start (traffic arrives from behind)
EXIT_EXTRA_M = 150.0  # [m] main road beyond road.length_m (the ego leaves the corridor on it)
SIDE_LENGTH_M = 200.0  # [m] side-street length on each side
MAIN_LANES = 2  # lanes per direction on the main road
SIDE_LANES = 1  # lanes per direction on the side streets
SIDE_SPEED_MPS = 11.11  # [m/s] side-street speed limit (40 km/h)
ALL_RED_S = 2.0  # [s] all-red clearance after each yellow
SIDE_YELLOW_S = 4.0  # [s] side-street yellow
ACTUATED_MAX_EXTENSION_S = 15.0  # [s] max extension of the side-street green (actuated)
ACTUATED_MAX_GAP_S = 3.0  # [s] gap-out headway of SUMO's actuated controller
ACTUATED_DETECTOR_GAP_S = 2.0  # [s] detector distance from the stop line, in travel time
STOP_LINE_TOL_M = 0.5  # [m] the network's stop lines must match the scenario this closely
NET_FILE = "corridor.net.xml"
ROUTE_FILE = "corridor.rou.xml"
SIGNAL_MODES = SUMO_SIGNAL_MODES
PROGRAM_ID = "ecoacc"


def data_dir() -> Path:
    """Folder of the shipped network files (package data)."""
    return Path(str(resources.files("ecoacc.data").joinpath("sumo")))


def edge_eb(k: int) -> str:
    """Eastbound main-road edge from junction k to k+1 (0: the entry, n: the exit)."""
    return f"EB{k}"


def edge_wb(k: int) -> str:
    """Westbound main-road edge from junction k+1 to k."""
    return f"WB{k}"


@dataclass(frozen=True)
class LaneSpan:
    """A lane of the ego route: ``s`` from ``s_start_m`` to ``s_start_m + length_m``."""

    lane_id: str
    s_start_m: float
    length_m: float


@dataclass(frozen=True)
class TlsLinks:
    """Link indices of one traffic light, classified for the signal programs."""

    tls_id: str
    n_links: int
    main: tuple[int, ...]  # links from the main road
    main_left: tuple[int, ...]  # main-road left turns (permissive: 'g')
    side: tuple[int, ...]  # links from the side streets
    side_left: tuple[int, ...]  # side-street left turns (permissive: 'g')
    ego_link: int  # eastbound lane 0 straight through


@dataclass(frozen=True)
class CorridorNet:
    """What the environment needs from the network file."""

    path: Path
    stop_lines_m: tuple[float, ...]  # eastbound stop-line s of each intersection
    route_edges: tuple[str, ...]  # the ego route
    route_lanes: tuple[LaneSpan, ...]  # lane 0 of the route incl. internal lanes, in order
    tls: tuple[TlsLinks, ...]  # one per intersection, in order
    ego_start_pos_m: float  # lane position of s = 0 on the first route lane


def _parse_xml(path: Path) -> ET.Element:
    try:
        return ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise SimulatorError(f"cannot read the SUMO network {path}: {exc}") from None


def _shape_x(lane: ET.Element, path: Path) -> tuple[float, float]:
    try:
        pts = [tuple(map(float, p.split(","))) for p in lane.get("shape", "").split()]
        return pts[0][0], pts[-1][0]
    except (ValueError, IndexError):
        raise SimulatorError(
            f"{path}: lane {lane.get('id')!r} has no valid shape (not a corridor written by "
            "ecoacc.envs.sumo.build)"
        ) from None


def load_corridor(path: Path | None = None) -> CorridorNet:
    """Parse the corridor network (default: the shipped one).

    Raises
    ------
    SimulatorError
        If the file is unreadable or not a corridor network written by the generator.
    """
    path = Path(path) if path is not None else data_dir() / NET_FILE
    root = _parse_xml(path)
    if root.tag != "net":
        raise SimulatorError(f"{path}: not a SUMO network (root element <{root.tag}>)")
    lanes: dict[str, ET.Element] = {}
    for edge in root.iter("edge"):
        for lane in edge.iter("lane"):
            lanes[lane.get("id")] = lane
    n = 0
    while f"{edge_eb(n)}_0" in lanes:
        n += 1
    n_junctions = n - 1
    if n_junctions < 1:
        raise SimulatorError(f"{path}: no eastbound main road (edges EB0, EB1, ...) found")
    conns = {}
    for c in root.iter("connection"):
        conns.setdefault((c.get("from"), c.get("fromLane")), []).append(c)
    # ego route: per segment k its zone pieces EB{k}z0, EB{k}z1, ... (speed zones), then EB{k};
    # lane 0 of each and the internal lanes ("via") between them
    edges: list[str] = []
    for k in range(n):
        j = 0
        while f"{edge_eb(k)}z{j}_0" in lanes:
            edges.append(f"{edge_eb(k)}z{j}")
            j += 1
        edges.append(edge_eb(k))
    spans: list[LaneSpan] = []
    stops: list[float] = []
    x0_first, _ = _shape_x(lanes[f"{edges[0]}_0"], path)
    for i, edge in enumerate(edges):
        lane_id = f"{edge}_0"
        x_start, x_end = _shape_x(lanes[lane_id], path)
        spans.append(LaneSpan(lane_id, x_start, float(lanes[lane_id].get("length"))))
        if i == len(edges) - 1:
            break
        if edge == edge_eb(len(stops)):  # a segment's last edge ends at a stop line
            stops.append(x_end)
        via = None
        for c in conns.get((edge, "0"), []):
            if c.get("to") == edges[i + 1] and c.get("toLane") == "0":
                via = c.get("via")
        while via:  # follow the chain of internal lanes through the junction
            xs, _ = _shape_x(lanes[via], path)
            spans.append(LaneSpan(via, xs, float(lanes[via].get("length"))))
            internal_edge, lane_idx = via.rsplit("_", 1)
            nxt = [c.get("via") for c in conns.get((internal_edge, lane_idx), []) if c.get("via")]
            via = nxt[0] if nxt else None
    tls = tuple(_tls_links(root, k, path) for k in range(1, n_junctions + 1))
    return CorridorNet(
        path=path,
        stop_lines_m=tuple(stops),
        route_edges=tuple(edges),
        route_lanes=tuple(spans),
        tls=tls,
        ego_start_pos_m=-x0_first,
    )


def _tls_links(root: ET.Element, k: int, path: Path) -> TlsLinks:
    tls_id = f"J{k}"
    main, main_left, side, side_left = [], [], [], []
    ego = None
    n_links = 0
    for c in root.iter("connection"):
        if c.get("tl") != tls_id:
            continue
        idx = int(c.get("linkIndex"))
        n_links = max(n_links, idx + 1)
        is_main = c.get("from", "").startswith(("EB", "WB"))
        left = c.get("dir") in ("l", "L", "t")
        (main if is_main else side).append(idx)
        if left:
            (main_left if is_main else side_left).append(idx)
        if c.get("from") == edge_eb(k - 1) and c.get("fromLane") == "0" and c.get("dir") == "s":
            ego = idx
    if ego is None:
        raise SimulatorError(f"{path}: traffic light {tls_id} has no eastbound through link")
    return TlsLinks(tls_id, n_links, tuple(main), tuple(main_left), tuple(side),
                    tuple(side_left), ego)


def check_scenario_fits(net: CorridorNet, scenario: Scenario) -> None:
    """The network's stop lines must be the scenario's (within ``STOP_LINE_TOL_M``)."""
    want = [sg.position_m for sg in scenario.signals]
    if len(want) != len(net.stop_lines_m):
        raise ConfigError(
            "scenario.signals", len(want),
            f"{len(net.stop_lines_m)} signals, as in the SUMO network {net.path.name} "
            "(leave options.net_file unset: the SUMO environment builds the scenario's own)",
        )
    for i, (a, b) in enumerate(zip(want, net.stop_lines_m, strict=True)):
        if abs(a - b) > STOP_LINE_TOL_M:
            raise ConfigError(
                f"signals[{i}].position_m", a,
                f"the SUMO network's stop line {b:.2f} m within {STOP_LINE_TOL_M} m "
                "(leave options.net_file unset: the SUMO environment builds the scenario's own)",
            )
    last = net.route_lanes[-1]
    if last.s_start_m + last.length_m < scenario.road.length_m:
        raise ConfigError(
            "road.length_m", scenario.road.length_m,
            f"a length within the SUMO network's route ({last.s_start_m + last.length_m:.1f} m)",
        )


# -- signal programs ---------------------------------------------------------------------------
def _state(links: TlsLinks, main: str, side: str) -> str:
    """Signal state string: ``main``/``side`` in 'G' (green), 'y', 'r'."""
    out = ["r"] * links.n_links
    for idx in links.main:
        out[idx] = "g" if main == "G" and idx in links.main_left else main
    for idx in links.side:
        out[idx] = "g" if side == "G" and idx in links.side_left else side
    return "".join(out)


def side_green_s(sig: SignalConfig) -> float:
    """Nominal side-street green: the main red minus two all-reds and the side yellow [s]."""
    return sig.red_s - 2.0 * ALL_RED_S - SIDE_YELLOW_S


def program_phases(sig: SignalConfig, links: TlsLinks, mode: str) -> list[dict[str, str]]:
    """Phases (XML attributes) of one signal: main green/yellow, all-red, side, all-red."""
    g_side = side_green_s(sig)
    if g_side <= 0.0:
        raise ConfigError(
            "red_s", sig.red_s,
            f"a red > {2 * ALL_RED_S + SIDE_YELLOW_S} s (all-reds plus the side-street yellow)",
        )
    side_green = {"duration": f"{g_side:g}", "state": _state(links, "r", "G")}
    if mode == "actuated":
        side_green.update(minDur=f"{g_side:g}", maxDur=f"{g_side + ACTUATED_MAX_EXTENSION_S:g}")
    return [
        {"duration": f"{sig.green_s:g}", "state": _state(links, "G", "r")},
        {"duration": f"{sig.yellow_s:g}", "state": _state(links, "y", "r")},
        {"duration": f"{ALL_RED_S:g}", "state": _state(links, "r", "r")},
        side_green,
        {"duration": f"{SIDE_YELLOW_S:g}", "state": _state(links, "r", "y")},
        {"duration": f"{ALL_RED_S:g}", "state": _state(links, "r", "r")},
    ]


def sumo_offset_s(sig: SignalConfig, t0_sumo_s: float) -> float:
    """SUMO tlLogic ``offset`` putting the main green onset of cycle 0 at env time ``offset_s``.

    SUMO starts phase 0 of a program at simulation time ``offset`` (modulo the cycle), and the
    environment's time 0 is SUMO time ``t0_sumo_s`` (after the warm-up).
    """
    return math.fmod(sig.offset_s + t0_sumo_s, sig.cycle_s)


def realised_phases(sig: SignalConfig, links: TlsLinks, timeline, n0: int, n1: int
                    ) -> tuple[list[dict[str, str]], float]:
    """A fixed-time program that plays ``timeline``'s red extensions (an adaptive signal's
    realisation, :meth:`~ecoacc.models.signals.SignalTimeline.sample`): cycles ``n0`` to ``n1``
    one after the other, each from its main green onset, the side green lengthened by the next
    cycle's extension. Returns the phases and the env time of the program's start (cycle
    ``n0``'s green onset)."""
    base = program_phases(sig, links, "fixed")
    g_side = side_green_s(sig)
    phases = []
    for n in range(n0, n1 + 1):
        g_on, y_on, next_g = timeline.green_onset_s(n), timeline.green_end_s(n), timeline.green_onset_s(n + 1)
        r_on = y_on + sig.yellow_s
        cycle = [dict(ph) for ph in base]
        cycle[0]["duration"] = f"{y_on - g_on:.6g}"  # the main green (shortened by its extension)
        cycle[1]["duration"] = f"{r_on - y_on:.6g}"
        cycle[3]["duration"] = f"{g_side + (next_g - r_on - sig.red_s):.6g}"  # side green + next extension
        phases.extend(cycle)
    return phases, timeline.green_onset_s(n0)


def write_signal_programs(
    scenario: Scenario, net: CorridorNet, mode: str, t0_sumo_s: float, path: Path,
    timelines=None, horizon_s: float | None = None,
) -> None:
    """Write the scenario's programs as a SUMO additional file (``<tlLogic>`` per signal).

    With ``timelines`` (one :class:`~ecoacc.models.signals.SignalTimeline` per signal) a fixed-time
    program plays its timeline's red extensions up to ``horizon_s`` (:func:`realised_phases`);
    a signal without extensions keeps its one-cycle program.
    """
    if mode not in SIGNAL_MODES:
        raise ConfigError("signals", mode, "one of " + ", ".join(map(repr, SIGNAL_MODES)))
    root = ET.Element("additional")
    for k, (sig, links) in enumerate(zip(scenario.signals, net.tls, strict=True)):
        phases, offset = program_phases(sig, links, mode), sumo_offset_s(sig, t0_sumo_s)
        tline = timelines[k] if timelines is not None else None
        if mode == "fixed" and tline is not None and tline.extensions_s and horizon_s is not None:
            n0 = min(tline.extensions_s)
            n1 = tline.cycle_index(horizon_s) + 1
            phases, start_s = realised_phases(sig, links, tline, n0, n1)
            length = sum(float(ph["duration"]) for ph in phases)
            offset = math.fmod(start_s + t0_sumo_s, length)
        tl = ET.SubElement(
            root, "tlLogic", id=links.tls_id, programID=PROGRAM_ID,
            type="actuated" if mode == "actuated" else "static",
            offset=f"{offset:.6g}",
        )
        if mode == "actuated":
            ET.SubElement(tl, "param", key="max-gap", value=f"{ACTUATED_MAX_GAP_S:g}")
            ET.SubElement(tl, "param", key="detector-gap", value=f"{ACTUATED_DETECTOR_GAP_S:g}")
        for ph in phases:
            ET.SubElement(tl, "phase", **ph)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def write_stop_bar_detectors(net: CorridorNet, path: Path, setback_m: float = 1.0) -> list[str]:
    """Induction loops ``D{k}_{lane}`` just upstream of each eastbound stop line (signal logs).

    Returns the detector ids; channel ``lane + 1`` of intersection ``k``.
    """
    root = ET.Element("additional")
    ids = []
    for k in range(1, len(net.tls) + 1):
        for lane in range(MAIN_LANES):
            lane_id = f"{edge_eb(k - 1)}_{lane}"
            span = next(s for s in net.route_lanes if s.lane_id == f"{edge_eb(k - 1)}_0")
            det = f"D{k}_{lane}"
            ids.append(det)
            ET.SubElement(
                root, "inductionLoop", id=det, lane=lane_id,
                pos=f"{span.length_m - setback_m:.2f}", period="3600", file="NUL",
            )
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return ids
