"""The SUMO corridor network and demand of any scenario: built with netconvert, cached.

:func:`corridor_files` gives the environment its network and demand files:

- the shipped ones (``ecoacc/data/sumo/``, built from ``arcadia``) when the scenario fits them:
  its stop lines within ``STOP_LINE_TOL_M`` of the shipped ones, its road no longer than the
  shipped route, and one speed limit equal to the shipped main road's;
- otherwise a network built for the scenario on first use (:func:`build_corridor`, needs
  ``netconvert``: ``pip install "ecoacc[sumo]"``) and cached in
  ``<cache>/sumo/<key>/`` (:func:`cache_root`), where ``<key>`` hashes exactly what determines
  the files (:func:`network_inputs`): the stop lines, the road length, the speed limits and
  zones, the layout and the demand constants, the generator's version and SUMO's version.
  A build runs in a temporary folder next to the cache entry and is renamed into place (the
  rename is atomic: a half-built entry never exists); worker processes building the same entry
  at once serialise on a file lock, and where none is available the first rename wins.

What the generated network is (the layout of :mod:`ecoacc.envs.sumo.network`): a straight
main road along the x axis, ``s = x``, two lanes per direction from ``ENTRY_LENGTH_M`` before the
ego's start to ``EXIT_EXTRA_M`` past the road end, one traffic light per signal with a one-lane
side street on each side (200 m, 40 km/h). Node positions are corrected until every eastbound
stop line lies within ``POSITION_TOL_M`` (0.01 m) of the scenario's ``position_m``. Speed limits:
the main road's lanes take the scenario's limit, and a speed-zone boundary splits the main road
with a plain node, so SUMO's traffic drives each zone at its limit; a boundary within
``ZONE_SNAP_M`` of an intersection moves to that intersection (SUMO's traffic only: the ego
follows the scenario's zones). Grades: the network is flat; the ego's plant applies the
scenario's grade, SUMO's traffic drives on the flat. The map's own geometry (curves, lane
counts, real side streets) is not reproduced: only positions along the route matter to the ego.

Demand (``corridor.rou.xml``): random (Bernoulli per second) arrivals on every entry, each entry
with a ``routeDistribution`` over its routes, whose probabilities follow the turn ratios below at
every intersection passed. Evening-peak volumes (plausible values, not counts; the paper's
detector data are not published):

- main road 900 veh/h eastbound and 800 veh/h westbound (two lanes): 400-450 veh/h/lane, the
  range of a 4-lane suburban signalised arterial at LOS C-D in the peak hour (HCM 6th ed.,
  urban street facilities, Exhibit 16-14 service volumes for a 4-lane arterial: ~1500-2000
  veh/h/direction at LOS E capacity with 0.45 g/C; FHWA Traffic Signal Timing Manual 2nd ed.,
  ch. 3: 400-600 veh/h/lane typical for peak arterial through lanes);
- side streets 150 veh/h per approach, 300 veh/h at signal 4 (the major cross street of
  arcadia): collector/local cross streets of 150-400 veh/h per approach (FHWA Signal Timing
  Manual, minor-street volumes at signalised arterial intersections);
- turns: from the main road 8 % right and 5 % left at every intersection; from a side street
  35 % right, 25 % left, 40 % through (typical peak-hour shares; HCM default left/right-turn
  percentages of 10 % on major approaches).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import shutil
import subprocess
import tempfile
import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

from ecoacc.config.scenario import Scenario
from ecoacc.envs.sumo import network as sn
from ecoacc.envs.sumo.backend import sumo_tool
from ecoacc.errors import ConfigError, SimulatorError

GENERATOR_VERSION = 2  # bump when the generated files change for the same inputs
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
ZONE_SNAP_M = 25.0  # [m] a zone boundary this close to an intersection moves to it
MAX_ITER = 6
S_PER_H = 3600.0  # [s/h]
NETCONVERT_TIMEOUT_S = 120.0
NETCONVERT_ARGS = ("--no-turnarounds", "true", "--tls.default-type", "static",
                   "--offset.disable-normalization", "true", "--junctions.corner-detail", "5",
                   "--no-warnings", "true", "--seed", "0")
INSTALL_HINT = "pip install \"ecoacc[sumo]\" (the eclipse-sumo wheel), or put SUMO's bin on PATH / set SUMO_HOME"
KEY_FILE = "inputs.json"

logger = logging.getLogger(__name__)
netconvert_runs = 0  # netconvert runs of this process (the cache tests read it)

# the vehicle type of the corridor's traffic (the shipped demand's too); US arterials: no
# keep-right rule, both lanes used. SUMO_DISCHARGE (ecoacc.envs.sumo.env) is measured on it.
TRAFFIC_VTYPE = {"id": "car", "vClass": "passenger", "length": "4.5", "minGap": "2.5", "accel": "2.6",
                 "decel": "4.5", "emergencyDecel": "9", "sigma": "0.5", "speedDev": "0.1", "lcKeepRight": "0"}


# -- where the files come from -------------------------------------------------------------------
def cache_root() -> Path:
    """``$ECOACC_CACHE_DIR/sumo``, else ``$XDG_CACHE_HOME/ecoacc/sumo``, else ``~/.cache/ecoacc/sumo``."""
    if os.environ.get("ECOACC_CACHE_DIR"):
        return Path(os.environ["ECOACC_CACHE_DIR"]) / "sumo"
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "ecoacc" / "sumo"


def sumo_version() -> str:
    from importlib import metadata

    try:
        return metadata.version("eclipse-sumo")
    except metadata.PackageNotFoundError:
        return "unknown"


def network_inputs(scenario: Scenario) -> dict:
    """Everything the generated network and demand depend on (the cache key hashes it)."""
    road = scenario.road
    return {
        "generator": GENERATOR_VERSION,
        "sumo": sumo_version(),
        "stop_lines_m": [round(sg.position_m, 3) for sg in scenario.signals],
        "length_m": round(road.length_m, 3),
        "speed_limit_mps": road.speed_limit_mps,
        "speed_zones": [[z.start_m, z.end_m, z.limit_mps] for z in road.speed_zones],
        "layout": [sn.ENTRY_LENGTH_M, sn.EXIT_EXTRA_M, sn.SIDE_LENGTH_M, sn.MAIN_LANES, sn.SIDE_LANES,
                   sn.SIDE_SPEED_MPS, ZONE_SNAP_M, POSITION_TOL_M, list(NETCONVERT_ARGS)],
        "demand": [MAIN_EB_VPH, MAIN_WB_VPH, SIDE_VPH, MAJOR_SIDE_VPH, MAJOR_SIDE_INDEX, MAIN_RIGHT,
                   MAIN_LEFT, SIDE_RIGHT, SIDE_LEFT],
    }


def network_key(scenario: Scenario) -> str:
    """The cache key of the scenario's network: 16 hex digits of a SHA-256 of its inputs."""
    text = json.dumps(network_inputs(scenario), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@lru_cache(maxsize=1)
def _shipped() -> tuple[sn.CorridorNet, frozenset[float]]:
    net = sn.load_corridor()
    root = ET.parse(net.path).getroot()
    speeds = frozenset(float(lane.get("speed")) for edge in root.iter("edge")
                       if edge.get("id", "").startswith("EB") for lane in edge.iter("lane"))
    return net, speeds


def fits_shipped(scenario: Scenario) -> bool:
    """Whether the shipped network serves the scenario (stop lines, length, one speed limit)."""
    net, speeds = _shipped()
    try:
        sn.check_scenario_fits(net, scenario)
    except ConfigError:
        return False
    limits = {scenario.road.speed_limit_mps, *(z.limit_mps for z in scenario.road.speed_zones)}
    return len(speeds) == 1 and limits == set(speeds)


def corridor_files(scenario: Scenario, net_file: Path | None = None,
                   route_file: Path | None = None) -> tuple[Path, Path]:
    """``(network, demand)`` files for the scenario (see the module docstring).

    An explicit ``net_file`` is used as given (with ``route_file``, default the shipped demand).
    """
    if net_file is not None:
        return Path(net_file), Path(route_file) if route_file is not None else sn.data_dir() / sn.ROUTE_FILE
    if fits_shipped(scenario):
        net, route = sn.data_dir() / sn.NET_FILE, sn.data_dir() / sn.ROUTE_FILE
    else:
        folder = cached_corridor(scenario)
        net, route = folder / sn.NET_FILE, folder / sn.ROUTE_FILE
    return net, Path(route_file) if route_file is not None else route


def cached_corridor(scenario: Scenario) -> Path:
    """The cache folder holding the scenario's network and demand (built on first use)."""
    if not scenario.signals:
        raise ConfigError("scenario.signals", 0, "at least one signal for a SUMO corridor")
    key = network_key(scenario)
    root = cache_root()
    final = root / key
    if (final / KEY_FILE).is_file():
        return final
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError("ECOACC_CACHE_DIR", str(root), f"a writable folder ({exc})") from None
    with _lock(root / f"{key}.lock"):
        if (final / KEY_FILE).is_file():  # another process built it meanwhile
            return final
        exe = find_netconvert(scenario)
        logger.warning("building the SUMO network of scenario %r with netconvert (once; cached in %s)",
                       scenario.name, final)
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}-", dir=root))
        try:
            build_corridor(scenario, tmp, exe)
            (tmp / KEY_FILE).write_text(json.dumps(network_inputs(scenario), indent=1, sort_keys=True) + "\n")
            try:
                os.rename(tmp, final)
            except OSError:
                if not (final / KEY_FILE).is_file():  # not a concurrent winner: a real failure
                    raise
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return final


@contextlib.contextmanager
def _lock(path: Path):
    """An exclusive file lock (POSIX ``flock``); without ``fcntl`` the first rename wins."""
    try:
        import fcntl
    except ImportError:  # Windows: concurrent builds are harmless, only one rename succeeds
        yield
        return
    with open(path, "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def find_netconvert(scenario: Scenario | None = None) -> str:
    """The ``netconvert`` executable, or a :class:`SimulatorError` saying how to install it."""
    exe = sumo_tool("netconvert")
    if exe is None:
        why = (f"scenario {scenario.name!r} needs its own SUMO network (it does not fit the shipped "
               "corridor), built with netconvert" if scenario is not None else "this needs netconvert")
        raise SimulatorError(f"{why}, which is not installed: {INSTALL_HINT}")
    return exe


def run_netconvert(exe: str, args: list[str]) -> subprocess.CompletedProcess:
    """Run netconvert with ``args`` (SUMO_HOME and PROJ's data set from its install)."""
    global netconvert_runs
    env = dict(os.environ)
    home = Path(exe).resolve().parents[1]
    if (home / "data").is_dir():
        env.setdefault("SUMO_HOME", str(home))
        if (home / "data" / "proj").is_dir():
            env.setdefault("PROJ_DATA", str(home / "data" / "proj"))
    netconvert_runs += 1
    try:
        res = subprocess.run([exe, *args], capture_output=True, text=True, timeout=NETCONVERT_TIMEOUT_S, env=env)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise SimulatorError(f"netconvert ({exe}) failed: {exc}") from None
    if res.returncode != 0:
        msg = " ".join((res.stderr or res.stdout).split())[-400:]
        raise SimulatorError(f"netconvert failed: {msg}")
    return res


# -- the generator -------------------------------------------------------------------------------
def zone_boundaries(scenario: Scenario) -> list[float]:
    """Where the main road is split for the speed zones [m] (see the module docstring)."""
    road = scenario.road
    stops = [sg.position_m for sg in scenario.signals]
    out: list[float] = []
    for b in road.speed_limit_changes():
        if b <= 0.0 or b >= road.length_m or any(abs(b - s) < ZONE_SNAP_M for s in stops):
            continue
        if out and b - out[-1] < ZONE_SNAP_M:
            continue
        out.append(b)
    return out


def _piece_speed(scenario: Scenario, a_m: float, b_m: float) -> float:
    """The limit of a main-road piece from ``a_m`` to ``b_m``: the scenario's at its middle."""
    road = scenario.road
    mid = min(max(0.5 * (a_m + b_m), 0.0), road.length_m)
    return road.speed_limit_at(mid)


def _pieces(xs: list[float], bounds: list[float], length_m: float) -> list[list[float]]:
    """Per main-road segment ``k`` (junction k to k+1), the x of its zone nodes."""
    seq = [-sn.ENTRY_LENGTH_M, *xs, length_m + sn.EXIT_EXTRA_M]
    return [[b for b in bounds if seq[k] < b < seq[k + 1]] for k in range(len(seq) - 1)]


def eb_edges(k: int, n_zone_nodes: int) -> list[str]:
    """Eastbound edges of segment ``k`` in travel order (the last one is ``EB{k}``)."""
    return [*(f"{sn.edge_eb(k)}z{j}" for j in range(n_zone_nodes)), sn.edge_eb(k)]


def wb_edges(k: int, n_zone_nodes: int) -> list[str]:
    """Westbound edges of segment ``k`` in travel order (the last one is ``WB{k}``)."""
    return [*(f"{sn.edge_wb(k)}z{j}" for j in range(n_zone_nodes)), sn.edge_wb(k)]


def write_plain(tmp: Path, xs: list[float], scenario: Scenario) -> None:
    """Plain node and edge files: junctions at ``xs``, zone nodes, side streets."""
    n, length_m = len(xs), scenario.road.length_m
    zones = _pieces(xs, zone_boundaries(scenario), length_m)
    nodes = ET.Element("nodes")
    ET.SubElement(nodes, "node", id="w", x=f"{-sn.ENTRY_LENGTH_M}", y="0", type="priority")
    for k, x in enumerate(xs, start=1):
        ET.SubElement(nodes, "node", id=f"J{k}", x=f"{x:.4f}", y="0", type="traffic_light")
        ET.SubElement(nodes, "node", id=f"N{k}", x=f"{x:.4f}", y=f"{sn.SIDE_LENGTH_M}", type="priority")
        ET.SubElement(nodes, "node", id=f"S{k}", x=f"{x:.4f}", y=f"{-sn.SIDE_LENGTH_M}", type="priority")
    ET.SubElement(nodes, "node", id="e", x=f"{length_m + sn.EXIT_EXTRA_M}", y="0", type="priority")
    for k, bs in enumerate(zones):
        for j, b in enumerate(bs):
            ET.SubElement(nodes, "node", id=f"Z{k}_{j}", x=f"{b:.4f}", y="0", type="priority")
    ET.ElementTree(nodes).write(tmp / "c.nod.xml")
    seq = ["w", *(f"J{k}" for k in range(1, n + 1)), "e"]
    xseq = [-sn.ENTRY_LENGTH_M, *xs, length_m + sn.EXIT_EXTRA_M]
    edges = ET.Element("edges")
    side = {"numLanes": str(sn.SIDE_LANES), "speed": f"{sn.SIDE_SPEED_MPS}", "priority": "1"}
    for k, bs in enumerate(zones):
        pts = [seq[k], *(f"Z{k}_{j}" for j in range(len(bs))), seq[k + 1]]
        px = [xseq[k], *bs, xseq[k + 1]]
        eb, wb = eb_edges(k, len(bs)), wb_edges(k, len(bs))
        for j in range(len(pts) - 1):
            main = {"numLanes": str(sn.MAIN_LANES), "speed": f"{_piece_speed(scenario, px[j], px[j + 1])}",
                    "priority": "3"}
            ET.SubElement(edges, "edge", id=eb[j], to=pts[j + 1], **{"from": pts[j]}, **main)
            # westbound pieces in travel order: from the east end of the segment
            i = len(pts) - 2 - j
            main_w = {**main, "speed": f"{_piece_speed(scenario, px[i], px[i + 1])}"}
            ET.SubElement(edges, "edge", id=wb[j], to=pts[i], **{"from": pts[i + 1]}, **main_w)
    for k in range(1, n + 1):
        for end in ("N", "S"):
            ET.SubElement(edges, "edge", id=f"{end}{k}in", to=f"J{k}", **{"from": f"{end}{k}"}, **side)
            ET.SubElement(edges, "edge", id=f"{end}{k}out", to=f"{end}{k}", **{"from": f"J{k}"}, **side)
    ET.ElementTree(edges).write(tmp / "c.edg.xml")


class _Demand:
    """Routes of the demand on a corridor with ``n`` intersections and the given zone splits."""

    def __init__(self, n: int, zones: list[int]) -> None:
        self.n = n
        self.eb = [eb_edges(k, m) for k, m in enumerate(zones)]
        self.wb = [wb_edges(k, m) for k, m in enumerate(zones)]

    def main_routes(self, start: int, eastbound: bool) -> list[tuple[list[str], float]]:
        """Routes on the main road entering before junction ``start`` (1-based), with probs."""
        n = self.n
        out, p_stay = [], 1.0
        ks = range(start, n + 1) if eastbound else range(start, 0, -1)
        edges: list[str] = []
        for k in ks:
            edges.extend(self.eb[k - 1] if eastbound else self.wb[k])
            right, left = (f"S{k}out", f"N{k}out") if eastbound else (f"N{k}out", f"S{k}out")
            out.append(([*edges, right], p_stay * MAIN_RIGHT))
            out.append(([*edges, left], p_stay * MAIN_LEFT))
            p_stay *= 1.0 - MAIN_RIGHT - MAIN_LEFT
        edges.extend(self.eb[n] if eastbound else self.wb[0])
        out.append((edges, p_stay))
        return out

    def write(self, path: Path) -> None:
        n = self.n
        root = ET.Element("routes")
        ET.SubElement(root, "vType", TRAFFIC_VTYPE)
        entries: list[tuple[str, float, list[tuple[list[str], float]]]] = [
            ("mainEB", MAIN_EB_VPH, self.main_routes(1, True)),
            ("mainWB", MAIN_WB_VPH, self.main_routes(n, False)),
        ]
        for k in range(1, n + 1):
            vph = MAJOR_SIDE_VPH if k - 1 == MAJOR_SIDE_INDEX else SIDE_VPH
            for end, other in (("N", "S"), ("S", "N")):
                # heading south from N: right turn goes west; from S heading north: right goes east
                east_is_right = end == "S"
                routes = [([f"{end}{k}in", f"{other}{k}out"], 1.0 - SIDE_RIGHT - SIDE_LEFT)]
                for share, east in ((SIDE_RIGHT, east_is_right), (SIDE_LEFT, not east_is_right)):
                    if east:
                        cont = self.main_routes(k + 1, True) if k < n else [(self.eb[n], 1.0)]
                    else:
                        cont = self.main_routes(k - 1, False) if k > 1 else [(self.wb[0], 1.0)]
                    routes.extend(([f"{end}{k}in", *edges], share * p) for edges, p in cont)
                entries.append((f"{end}{k}", vph, routes))
        for name, _, routes in entries:
            dist = ET.SubElement(root, "routeDistribution", id=f"rd_{name}")
            for j, (edges, p) in enumerate(routes):
                ET.SubElement(dist, "route", id=f"r_{name}_{j}", edges=" ".join(edges), probability=f"{p:.6f}")
        for name, vph, _ in entries:
            ET.SubElement(root, "flow", id=f"f_{name}", type="car", route=f"rd_{name}", begin="0",
                          end="1e9", probability=f"{vph / S_PER_H:.6f}", departLane="random",
                          departSpeed="max", departPos="base")
        ET.indent(root)
        ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def build_corridor(scenario: Scenario, out: Path, exe: str | None = None, *, verbose: bool = False) -> Path:
    """Write ``corridor.net.xml`` and ``corridor.rou.xml`` for the scenario into ``out``.

    Junction positions are corrected until every eastbound stop line is within
    ``POSITION_TOL_M`` of the scenario's (at most ``MAX_ITER`` netconvert runs).

    Raises
    ------
    SimulatorError
        If netconvert is missing or fails, or the stop lines do not converge.
    """
    if not scenario.signals:
        raise ConfigError("scenario.signals", 0, "at least one signal for a SUMO corridor")
    exe = exe or find_netconvert(scenario)
    stops = [sg.position_m for sg in scenario.signals]
    xs = [s + INITIAL_JUNCTION_HALF_M for s in stops]
    out.mkdir(parents=True, exist_ok=True)
    net_path = out / sn.NET_FILE
    with tempfile.TemporaryDirectory(prefix="ecoacc-netgen-") as d:
        tmp = Path(d)
        for it in range(MAX_ITER):
            write_plain(tmp, xs, scenario)
            run_netconvert(exe, ["-n", str(tmp / "c.nod.xml"), "-e", str(tmp / "c.edg.xml"),
                                 "-o", str(net_path), *NETCONVERT_ARGS])
            got = sn.load_corridor(net_path).stop_lines_m
            err = [g - s for g, s in zip(got, stops, strict=True)]
            if verbose:
                print(f"iteration {it}: max stop-line error {max(map(abs, err)):.4f} m")
            if max(map(abs, err)) <= POSITION_TOL_M:
                break
            xs = [x - e for x, e in zip(xs, err, strict=True)]
        else:
            raise SimulatorError(f"the stop lines of the SUMO network did not converge to within "
                                 f"{POSITION_TOL_M} m in {MAX_ITER} netconvert runs (max error "
                                 f"{max(map(abs, err)):.3f} m)")
    zones = [len(bs) for bs in _pieces(xs, zone_boundaries(scenario), scenario.road.length_m)]
    _Demand(len(stops), zones).write(out / sn.ROUTE_FILE)
    return net_path
