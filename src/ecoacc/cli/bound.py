"""``ecoacc bound``: the clairvoyant energy bound of a scenario (the best any controller could do).

The handler delegates to :func:`ecoacc.planning.bound.clairvoyant_bound` and writes its outcome:
``bound.json`` (scenario name and TOML, arrival, grids, energies, grid error, fastest arrival,
version, the curve of the reported grid) and ``bound.csv`` (that curve: ``arrival_s,energy_kwh``),
staged together by :func:`ecoacc.io.atomic_write_files` (nothing half-written on error).
"""

from __future__ import annotations

import argparse
import sys

from ecoacc.cli.logs import progress_bar
from ecoacc.cli.options import EXIT_OK, add_number_option, add_scenario_argument, load_scenario_arg, out_dir_arg
from ecoacc.errors import ConfigError

BOUND_JSON = "bound.json"
BOUND_CSV = "bound.csv"
ARRIVAL_MAX_S = 86_400.0  # [s] the longest arrival asked (eco.max_travel_time_s allows a day)
DEFAULT_ARRIVAL = "the travel time of the acc-only controller on the scenario without traffic (seed 0)"


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "bound",
        help="the clairvoyant energy bound: the least wheel energy of any trip arriving by T",
        description="The least positive wheel energy of any trip over the scenario's road, from rest "
        "to the terminal speed, crossing every stop line when it is not red (exact signal programs, "
        "free flow) and arriving by T, on two grids (the finer is reported; their relative "
        "difference is the grid error). Without --arrival-s, T is " + DEFAULT_ARRIVAL + ". With "
        "--out DIR, write DIR/bound.json and DIR/bound.csv (the curve E*(T) of the reported grid). "
        "An arrival earlier than the fastest feasible one is reported as infeasible, with the "
        "fastest feasible arrival, and exits 0.",
    )
    add_scenario_argument(p)
    add_number_option(
        p, "--arrival-s", dest="arrival_s", metavar="T", gt=0.0, le=ARRIVAL_MAX_S,
        help="arrive by T seconds (default: " + DEFAULT_ARRIVAL + ")",
    )
    p.add_argument(
        "--out", metavar="DIR", default=None,
        help="write bound.json and bound.csv into DIR (created if missing)",
    )
    p.set_defaults(func=_cmd_bound)


def _default_arrival_s(scenario) -> float:
    from ecoacc.experiments.runs import run_one

    summary = run_one(scenario, controller="acc-only", traffic="none", seed=0).summary
    if not summary.completed:
        raise ConfigError("--arrival-s", None, "a time: the acc-only trip without traffic that sets the "
                                               "default did not reach the road end")
    return float(summary.travel_time_s)


def _cmd_bound(args: argparse.Namespace) -> int:
    from ecoacc.planning.bound import clairvoyant_bound

    scenario = load_scenario_arg(args)
    out = out_dir_arg("--out", args.out)
    arrival, source = args.arrival_s, "--arrival-s"
    if arrival is None:
        print(f"bound ({scenario.name}): arrival from the acc-only trip without traffic ...", file=sys.stderr)
        arrival, source = _default_arrival_s(scenario), "acc-only travel time"

    with progress_bar(args, 1, desc=f"bound ({scenario.name})", unit="grids") as bar:
        result = clairvoyant_bound(scenario, arrival, progress=lambda done, total: bar.set(done, total=total))
    sys.stdout.write(format_bound(result, source))
    if out is None:
        return EXIT_OK
    try:
        paths = write_bound(result, scenario, source, out)
    except OSError as exc:
        raise ConfigError("--out", args.out, f"a writable directory ({exc.strerror or exc})") from None
    for path in paths:
        print(f"wrote {path}")
    return EXIT_OK


def format_bound(result, source: str) -> str:
    """The readable summary: the bound on every grid, the grid error, the fastest arrival."""
    lines = [f"bound ({result.scenario_name}) by {result.arrival_s:.1f} s ({source}): "
             + (f"{result.energy_kwh:.4f} kWh" if result.success else result.message)]
    last = len(result.grids) - 1
    for i, (grid, e, t_fast, t_solve) in enumerate(zip(result.grids, result.energies_kwh, result.fastest_arrivals_s,
                                                       result.solve_times_s, strict=True)):
        reported = " (reported)" if i == last else ""
        energy = f"{e:.5f} kWh" if e != float("inf") else "infeasible"
        lines.append(f"  {grid.describe()}: {energy}, fastest {t_fast:.1f} s, solved in {t_solve:.1f} s{reported}")
    if result.grid_error == result.grid_error:  # not nan
        lines.append(f"  grid error: {100 * result.grid_error:.2g} %")
    lines.append(f"  fastest feasible arrival: {result.fastest_arrival_s:.1f} s")
    if result.success and result.missing_kinetic_kwh > 0:
        lines.append(f"  terminal speed {result.final_speed_mps:g} m/s below the end limit: "
                     f"{result.energy_kwh_at_equal_final_speed:.4f} kWh at equal final speed")
    return "\n".join(lines) + "\n"


def bound_to_dict(result, scenario, source: str) -> dict:
    """The JSON record of ``bound.json`` (infinities become null)."""
    from ecoacc import __version__
    from ecoacc.config.scenario import scenario_to_toml
    from ecoacc.io import json_number

    curve = result.curves[-1]
    grids = []
    last = len(result.grids) - 1
    for i, (grid, c, e) in enumerate(zip(result.grids, result.curves, result.energies_kwh, strict=True)):
        grids.append({
            "ds_m": grid.ds_m, "dv_mps": grid.dv_mps, "dt_s": grid.dt_s, "energy_kwh": json_number(e),
            "fastest_arrival_s": json_number(c.fastest_arrival_s), "solve_time_s": c.solve_time_s,
            "n_stages": c.n_stages, "n_speeds": c.n_speeds, "reported": i == last,
        })
    return {
        "scenario": result.scenario_name,
        "arrival_s": result.arrival_s,
        "arrival_source": source,
        "status": result.status,
        "message": result.message,
        "energy_kwh": json_number(result.energy_kwh),
        "energy_kwh_at_equal_final_speed": json_number(result.energy_kwh_at_equal_final_speed),
        "final_speed_mps": result.final_speed_mps,
        "missing_kinetic_kwh": result.missing_kinetic_kwh,
        "grid_error": json_number(result.grid_error),
        "fastest_arrival_s": json_number(result.fastest_arrival_s),
        "grids": grids,
        "curve": {"arrival_s": curve.arrival_s.tolist(), "energy_kwh": curve.energy_kwh.tolist()},
        "horizon_s": curve.horizon_s,
        "ecoacc_version": __version__,
        "scenario_toml": scenario_to_toml(scenario),
    }


def write_bound(result, scenario, source: str, out_dir) -> list:
    """Write ``bound.json`` and ``bound.csv`` into ``out_dir``, staged together."""
    from ecoacc.io import atomic_write_files, to_json

    record = bound_to_dict(result, scenario, source)
    curve = result.curves[-1]
    csv_text = "arrival_s,energy_kwh\n" + "".join(
        f"{t!r},{e!r}\n" for t, e in zip(curve.arrival_s.tolist(), curve.energy_kwh.tolist(), strict=True))
    return atomic_write_files(out_dir, [
        (BOUND_JSON, lambda f: f.write((to_json(record) + "\n").encode("utf-8"))),
        (BOUND_CSV, lambda f: f.write(csv_text.encode("utf-8"))),
    ], fsync=True)
