"""``ecoacc sil``: the controller as separate real-time processes over Zenoh and CAN.

The handler parses and delegates to :func:`ecoacc.sil.launcher.run_sil`; the outputs are those
of ``ecoacc run`` (:func:`ecoacc.experiments.runs.write_run`) with the SIL figures in the
``sil`` section of ``summary.json``, plus ``recording.mcap`` (every topic) and ``can.log`` (the
CAN frames, candump format).
"""

from __future__ import annotations

import argparse
import dataclasses

from ecoacc.cli.logs import progress_bar
from ecoacc.cli.options import (
    EXIT_OK,
    SEED_MAX,
    add_number_option,
    add_scenario_argument,
    load_scenario_arg,
    out_dir_arg,
)
from ecoacc.errors import ConfigError

EXIT_TRIP_FAILED = 1  # [-] a node failed (not as a fault made it) or the trip gave no result
SIL_CONTROLLERS = ("eco-acc", "acc-only")


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "sil", help="run a trip as separate real-time processes (software in the loop)",
        description="Drive the corridor with traffic, planner, ACC and vehicle interface as four processes that talk "
        "only over Eclipse Zenoh (the command as CAN frames of ecoacc.dbc), paced to the wall clock. Prints the "
        "trip's summary and the SIL figures (jitter of the 200 ms task, deadline misses, SPaT-to-command latency, "
        "dropped messages, degradations); with --out DIR writes what `ecoacc run --out` writes, summary.json with a "
        "`sil` section, DIR/recording.mcap (every topic; opens in Foxglove) and DIR/can.log (candump). Exit status "
        "1 when a node failed unexpectedly or the trip gave no result.")
    add_scenario_argument(p)
    p.add_argument("--traffic", default="builtin", choices=("builtin", "sumo", "none"),
                   help="the traffic node's environment (default builtin)")
    p.add_argument("--controller", default="eco-acc", choices=SIL_CONTROLLERS,
                   help="eco-acc (the planner node re-plans online) or acc-only (cruise reference) (default eco-acc)")
    add_number_option(p, "--seed", default=0, ge=0, le=SEED_MAX, integer=True, metavar="N",
                      help="seed of traffic, adaptive signals and the faults' losses (default 0)")
    add_number_option(p, "--time-scale", dest="time_scale", default=1.0, gt=0.0, le=100.0, metavar="K",
                      help="simulated seconds per wall-clock second (default 1: real time)")
    p.add_argument("--clock", default="realtime", choices=("realtime", "lockstep"),
                   help="realtime: the simulation runs at the time scale whatever the nodes do, a late command is a "
                   "deadline miss (default); lockstep: each step waits for its actuation (at most --step-timeout), "
                   "so that the trip does not depend on the machine's load: the planner re-plans in line and the "
                   "ACC has no solve deadline, as in `ecoacc run`")
    add_number_option(p, "--step-timeout", dest="step_timeout_s", default=2.0, ge=0.05, le=600.0, metavar="S",
                      help="lockstep: seconds of wall time a step waits for its actuation before it goes on "
                      "without (a deadline miss) (default 2)")
    p.add_argument("--fault", dest="faults", action="append", default=[], metavar="SPEC",
                   help="inject a fault (repeatable): kill:NODE@T, restart:NODE@T (NODE planner or acc; "
                   "T seconds of simulation after the start), delay:TOPIC=150ms (spat, radar, "
                   "reference), drop:TOPIC=30%% (spat, radar, reference, can), bus-off@T")
    add_number_option(p, "--max-time", dest="max_time_s", default=None, gt=0.0, le=36000.0, metavar="S",
                      help="end the trip after S simulated seconds (default the scenario's eco.max_travel_time_s)")
    p.add_argument("--can-interface", default="virtual", choices=("virtual", "socketcan"),
                   help="virtual: python-can's in-process bus carried between the nodes over Zenoh (default); "
                   "socketcan: a real or vcan interface of this Linux machine (--can-channel), no gateway")
    p.add_argument("--can-channel", default="vcan0", metavar="NAME", help="the CAN channel (default vcan0)")
    p.add_argument("--out", metavar="DIR", default=None, help="write the outputs into DIR (created if missing)")
    p.add_argument("--no-figures", dest="figures", action="store_false", help="with --out: skip the figures")
    p.set_defaults(func=_cmd_sil)


# faults that silence the ACC's commands at the vehicle interface: its watchdog's stop is theirs
COMMAND_FAULTS = (("kill", "acc"), ("restart", "acc"), ("bus-off", "acc"), ("drop", "can"))


def timing_note(sil: dict) -> str | None:
    """What a user should know when a real-time trip did not keep its time scale, or None.

    A realtime-clock trip whose commands reached the plant after their tick (deadline misses)
    ran slower than ``--time-scale`` allowed on this machine at that moment; when the vehicle
    interface's watchdog stopped the car and no injected fault silenced the ACC's commands
    (``COMMAND_FAULTS``), the late commands are what stopped it, not the controller."""
    misses = int(sil.get("deadline_misses") or 0)
    if sil.get("clock", "realtime") != "realtime" or misses <= 0:
        return None
    scale, step_ms = sil.get("time_scale"), sil.get("step_wall_ms")
    deg = sil.get("degradation") or {}
    silenced = any((f.get("kind"), f.get("target")) in COMMAND_FAULTS for f in sil.get("faults") or ())
    budget = f"at time scale {scale:g} a step has {step_ms:.0f} ms of wall time" if scale and step_ms else ""
    if deg.get("safe_stop_at_s") is not None and not silenced:
        return (f"the vehicle interface's watchdog stopped the car with no injected fault silencing the "
                f"ACC: {misses} commands came after their tick ({budget}); this machine did not keep the "
                "time scale: run with a lower --time-scale, or --clock lockstep for a trip that does not "
                "depend on the load")
    return (f"{misses} commands came after their tick and the previous one was held ({budget}); a lower "
            "--time-scale leaves more")


def format_sil(sil: dict) -> str:
    """The SIL figures of one trip, for stdout."""

    def ms(d: dict | None, key: str) -> str:
        return "-" if not d or d.get(key) is None else f"{d[key]:.1f} ms"

    lat, jit = sil.get("spat_to_command_ms"), sil.get("acc_period_jitter_ms")
    deg = sil.get("degradation") or {}
    dropped = {k: v for k, v in (sil.get("dropped_messages") or {}).items() if v}
    lines = [
        f"  SIL              {sil.get('clock', 'realtime')} clock, time scale {sil['time_scale']:g} "
        f"({sil['step_wall_ms']:.0f} ms of wall time per step{' at least' if sil.get('clock') == 'lockstep' else ''}), "
        f"outcome {sil.get('outcome')}",
        f"  200 ms task      jitter p99 {ms(jit, 'p99')}, max {ms(jit, 'max')}; deadline misses "
        f"{sil.get('deadline_misses')}",
        f"  SPaT->command    median {ms(lat, 'median')}, p99 {ms(lat, 'p99')}, max {ms(lat, 'max')}",
        f"  dropped          {dropped or 'none'}",
        f"  references       {deg.get('reference_sources')}",
    ]
    if deg.get("safe_stop_at_s") is not None:
        still = deg.get("standstill_at_s")
        lines.append(f"  safe stop        from {deg['safe_stop_at_s']:.1f} s, standstill "
                     f"{'never' if still is None else f'at {still:.1f} s'}, max deceleration "
                     f"{deg.get('safe_stop_max_decel_mps2') or 0.0:.2f} m/s^2")
    for f in sil.get("faults") or ():
        at = f.get("injected_at_s")
        if at is not None:
            when = f"injected at {at:.1f} s"
        elif f["kind"] in ("delay", "drop"):
            when = "the whole trip"
        else:
            when = f"not injected ({f.get('note', 'never reached')})"
        lines.append(f"  fault            {f['spec']}: {when}")
    note = timing_note(sil)
    if note is not None:
        lines.append(f"  note             {note}")
    if sil.get("failure"):
        lines.append(f"  FAILED           {sil['failure']}")
    return "\n".join(lines)


def _check_socketcan(channel: str) -> None:
    """Open and close the SocketCAN channel once; a machine without it is a ``--can-channel`` error."""
    from ecoacc.errors import SimulatorError
    from ecoacc.sil.can import CanLinkConfig

    try:
        CanLinkConfig(channel=channel, interface="socketcan").open_bus().shutdown()
    except ConfigError as exc:
        raise ConfigError("--can-channel", channel, exc.allowed) from None
    except SimulatorError as exc:
        raise ConfigError("--can-channel", channel, "a SocketCAN interface of this machine "
                          f"(ip link add dev {channel} type vcan; {exc})") from None


def _cmd_sil(args: argparse.Namespace) -> int:
    from ecoacc.experiments.runs import format_summary, with_fuel, write_run
    from ecoacc.sil.launcher import SilOptions, run_sil

    if args.can_interface == "socketcan":  # the nodes would each fail to open it: one line, before they start
        _check_socketcan(args.can_channel)
    out = out_dir_arg("--out", args.out)
    scenario = load_scenario_arg(args)
    options = SilOptions(controller=args.controller, traffic=args.traffic, seed=int(args.seed),
                         time_scale=float(args.time_scale), clock=args.clock,
                         step_timeout_s=float(args.step_timeout_s), faults=tuple(args.faults),
                         max_time_s=None if args.max_time_s is None else float(args.max_time_s),
                         can_interface=args.can_interface, can_channel=args.can_channel)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    with progress_bar(args, scenario.road.length_m, desc=f"sil {args.controller} on {scenario.name}",
                      unit="m") as bar:
        result = run_sil(scenario, options, out_dir=out, progress=lambda s_m, _l: bar.set(round(s_m)))
    if result.episode is not None:
        print(format_summary(result.episode.summary.to_dict()))
    print(format_sil(result.sil))
    if out is not None and result.episode is not None:
        try:
            episode = with_fuel(result.episode, scenario)
            sil = {k: v for k, v in result.sil.items() if k != "logs"}
            paths = write_run(episode, scenario, out, figures=args.figures,
                              summary_extra={"sil": sil, "sil_options": dataclasses.asdict(options)})
        except OSError as exc:
            raise ConfigError("--out", args.out, f"a writable directory ({exc.strerror or exc})") from None
        for path in paths:
            print(f"wrote {path}")
    if not result.ok:
        for name, text in (result.sil.get("logs") or {}).items():
            if text.strip():
                print(f"--- {name} (last lines)\n{text.strip()[-1500:]}")
        return EXIT_TRIP_FAILED
    return EXIT_OK

