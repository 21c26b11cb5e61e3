"""Signal history from SUMO: the corridor without the ego, its controllers' events recorded.

:func:`record_signal_events` runs SUMO (:mod:`ecoacc.envs.sumo.backend`) on the scenario's
corridor (shipped, or built for it and cached: :mod:`ecoacc.envs.sumo.build`) with the
scenario's programs (fixed-time or actuated) and stop-bar detectors, and records, per
intersection, what a signal controller's high-resolution log would hold: the phase events of the
main road (NEMA phase 2, the ego's direction) and the side street (phase 4), and the stop-bar
detector events of the two eastbound lanes, with the ATSPM event codes of
:mod:`ecoacc.history.atspm`.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from ecoacc.config.scenario import Scenario
from ecoacc.envs.sumo import network as sn
from ecoacc.envs.sumo.backend import SumoProcess, resolve_backend
from ecoacc.envs.sumo.corridor import link_phase
from ecoacc.errors import ConfigError
from ecoacc.history.atspm import (
    EVENT_BEGIN_GREEN,
    EVENT_BEGIN_RED_CLEARANCE,
    EVENT_BEGIN_YELLOW,
    EVENT_DETECTOR_OFF,
    EVENT_DETECTOR_ON,
    EVENT_END_RED_CLEARANCE,
    MAIN_PHASE,
    SIDE_PHASE,
)
from ecoacc.models.signals import Phase

HISTORY_STEP_S = 0.5  # [s] default SUMO step of the history runs (no ego to couple)
PROGRESS_EVERY_STEPS = 1000  # [-] steps between progress calls
_EVENT_OF_PHASE = {Phase.GREEN: EVENT_BEGIN_GREEN, Phase.YELLOW: EVENT_BEGIN_YELLOW}


def record_signal_events(
    scenario: Scenario,
    duration_s: float,
    seed: int,
    *,
    signals: str = "actuated",
    step_s: float = HISTORY_STEP_S,
    demand_scale: float = 1.0,
    progress: Callable[[float, float], None] | None = None,
) -> tuple[list[tuple[float, int, int]], ...]:
    """Run SUMO without the ego and record each intersection's controller events.

    Returns, per signal, ``(t_s, event_code, parameter)`` rows in time order with ATSPM codes
    (see :mod:`ecoacc.history.atspm`): phase events 1/8/10/11 for NEMA phase 2 (eastbound main
    road, the ego's direction) and 4 (side street), and detector events 82 (on) / 81 (off) of
    the stop-bar loops of the two eastbound lanes (channels 1 = right lane, 2 = left lane) at
    their interpolated entry/exit times. ``t_s`` is SUMO time; a change is stamped at the start
    of the step in which SUMO applies it.
    """
    if duration_s <= 0.0:
        raise ConfigError("duration_s", duration_s, "a duration > 0 [s]")
    if signals not in sn.SIGNAL_MODES:
        raise ConfigError("signals", signals, "one of " + ", ".join(map(repr, sn.SIGNAL_MODES)))
    from ecoacc.envs.sumo.build import corridor_files

    net_path, route_path = corridor_files(scenario)  # shipped, or built for the scenario (cached)
    net = sn.load_corridor(net_path)
    sn.check_scenario_fits(net, scenario)
    tmp = Path(tempfile.mkdtemp(prefix="ecoacc-history-"))
    try:
        tls_file, det_file = tmp / "signals.add.xml", tmp / "detectors.add.xml"
        sn.write_signal_programs(scenario, net, signals, 0.0, tls_file)
        det_ids = sn.write_stop_bar_detectors(net, det_file)
        cmd = [
            "-n", str(net.path), "-r", str(route_path),
            "-a", f"{tls_file},{det_file}", "--step-length", f"{step_s}", "--seed", str(seed),
            "--scale", f"{demand_scale}", "--time-to-teleport", "-1",
            "--collision.action", "warn", "--no-step-log", "true", "--no-warnings", "true",
            "--duration-log.disable", "true", "--xml-validation", "never",
            "--default.action-step-length", f"{step_s}",  # as the episodes: drivers act every step
        ]
        owner = object()
        sim = SumoProcess(resolve_backend("auto"), id(owner), cmd)
        try:
            return _record(sim, net, det_ids, duration_s, step_s, progress)
        finally:
            sim.close()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _record(sim: SumoProcess, net: sn.CorridorNet, det_ids, duration_s, step_s, progress):
    api = sim.api
    n = len(net.tls)
    logs: list[list[tuple[float, int, int]]] = [[] for _ in range(n)]
    side_link = [links.side[0] for links in net.tls]
    prev: list[dict[int, Phase]] = [{} for _ in range(n)]
    on: dict[str, set[str]] = {d: set() for d in det_ids}  # vehicles on the loop
    left: dict[str, set[str]] = {d: set() for d in det_ids}  # ... and those that just left
    n_steps = int(round(duration_s / step_s))
    for k in range(n_steps):
        sim.call(api.simulationStep)
        t_read = float(sim.call(api.simulation.getTime))
        t_switch = round(t_read - step_s, 3)
        for i, links in enumerate(net.tls):
            state = sim.call(api.trafficlight.getRedYellowGreenState, links.tls_id)
            for nema, other, idx in ((MAIN_PHASE, SIDE_PHASE, links.ego_link),
                                     (SIDE_PHASE, MAIN_PHASE, side_link[i])):
                ph = link_phase(state[idx])
                old = prev[i].get(nema)
                if old == ph:
                    continue
                prev[i][nema] = ph
                if old is None:
                    continue  # the first state is not a change
                if ph == Phase.GREEN:
                    logs[i].append((t_switch, EVENT_END_RED_CLEARANCE, other))
                if ph in _EVENT_OF_PHASE:
                    logs[i].append((t_switch, _EVENT_OF_PHASE[ph], nema))
                elif old == Phase.YELLOW:
                    logs[i].append((t_switch, EVENT_BEGIN_RED_CLEARANCE, nema))
        for det in det_ids:
            junction = int(det[1:].split("_")[0])
            channel = int(det.split("_")[1]) + 1
            seen = set()
            for vid, _len, t_in, t_out, _type in sim.call(api.inductionloop.getVehicleData, det):
                seen.add(vid)
                if vid in left[det]:
                    continue
                if vid not in on[det] and t_in >= 0.0:
                    on[det].add(vid)
                    logs[junction - 1].append((round(t_in, 3), EVENT_DETECTOR_ON, channel))
                if t_out >= 0.0 and vid in on[det]:
                    on[det].discard(vid)
                    left[det].add(vid)
                    logs[junction - 1].append((round(t_out, 3), EVENT_DETECTOR_OFF, channel))
            left[det] &= seen  # a vehicle is reported for a step after it left at most
        if progress is not None and k % PROGRESS_EVERY_STEPS == 0:
            progress(k * step_s, duration_s)
    return tuple(sorted(rows, key=lambda r: (r[0], r[1] != EVENT_DETECTOR_OFF)) for rows in logs)
