"""Outputs of one eco-driving plan (paper §II-A): JSON record, CSV trajectory, PNG, summary.

``write_plan`` writes, into one directory,

- ``plan.json``: the outcome (feasibility, status, travel time, wheel energy, cost, solve time),
  the settings it ran with (lambda, eta, grid), the stop-line crossings with their windows,
  the violations, the package version and the resolved scenario as TOML text
  (``scenario_toml``; it loads back with :func:`ecoacc.config.scenario.load_scenario` and
  reproduces the plan: outputs record their inputs);
- ``plan.csv``: the trajectory at the stage boundaries, ``s_m,t_s,v_mps,wheel_torque_nm`` (a
  plan from a standing car that waits first has a second row at the start position, the wait
  later);
- ``plan.png``: the time-space diagram and the speed profile (:func:`ecoacc.plotting.plot_plan`).

Every file is first written to a temporary file in the same directory and then moved into
place with :func:`os.replace` (atomic on POSIX and Windows), so a reader never sees a
half-written file; if anything fails, the temporary files are removed and the files already
there are left as they were.

Signal indices are 0-based, as in :class:`~ecoacc.planning.dp.Crossing` and the planner's
messages (the scenario's signal names count from 1).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import IO, Any

from ecoacc.config.scenario import Scenario, scenario_to_toml
from ecoacc.errors import ConfigError
from ecoacc.io import atomic_write_files, json_number
from ecoacc.planning.dp import PlanResult
from ecoacc.units import MS_PER_S

PLAN_JSON = "plan.json"
PLAN_CSV = "plan.csv"
PLAN_PNG = "plan.png"
CSV_COLUMNS = ("s_m", "t_s", "v_mps", "wheel_torque_nm")


def _json_value(v: Any) -> Any:
    if isinstance(v, bool | str) or v is None:
        return v
    if isinstance(v, int):
        return v
    try:
        return json_number(v)
    except (TypeError, ValueError):
        return str(v)


def resolved_scenario(result: PlanResult, scenario: Scenario) -> Scenario:
    """``scenario`` with the planner settings the plan actually used (lambda, eta, dt)."""
    dt_s = result.grid_info.get("dt_s", scenario.eco.dt_s)
    return scenario.with_eco(
        lam=float(result.lam), reliability=float(result.reliability), dt_s=float(dt_s)
    )


def plan_to_dict(result: PlanResult, scenario: Scenario) -> dict[str, Any]:
    """The JSON record of a plan (see the module docstring); every value is JSON-serialisable.

    Non-finite numbers (e.g. the cost of a plan without admissible control) become ``null``.
    """
    from ecoacc import __version__

    return {
        "scenario": scenario.name,
        "feasible": bool(result.feasible),
        "status": result.status,
        "message": result.message,
        "travel_time_s": json_number(result.travel_time_s),
        "wheel_energy_kwh": json_number(result.wheel_energy_kwh),
        "cost": json_number(result.cost),
        "solve_time_ms": json_number(result.solve_time_s * MS_PER_S),
        "lambda": float(result.lam),
        "reliability": float(result.reliability),
        "trade_off": result.trade_off,
        "deadline_s": json_number(result.deadline_s),
        "fastest_travel_time_s": json_number(result.fastest_travel_time_s),
        "terminal": result.terminal,
        "final_speed_mps": json_number(result.final_speed_mps),
        "target_final_speed_mps": json_number(result.target_final_speed_mps),
        "grid": {str(k): _json_value(v) for k, v in result.grid_info.items()},
        "reused_stages": int(result.reused_stages),
        "computed_stages": int(result.computed_stages),
        "crossings": [
            {
                "signal_index": int(c.signal_index),
                "position_m": float(c.position_m),
                "time_s": json_number(c.time_s),
                "speed_mps": json_number(c.speed_mps),
                "window": None if c.window is None else [float(c.window[0]), float(c.window[1])],
            }
            for c in result.crossings
        ],
        "violations": [
            {
                "constraint": v.constraint,
                "position_m": float(v.position_m),
                "detail": v.detail,
                "amount": json_number(v.amount),
            }
            for v in result.violations
        ],
        "ecoacc_version": __version__,
        "scenario_toml": scenario_to_toml(resolved_scenario(result, scenario)),
    }


def _write_csv(result: PlanResult, f: IO[str]) -> None:
    tr = result.trajectory
    f.write(",".join(CSV_COLUMNS) + "\n")
    for row in zip(tr.s_m, tr.t_s, tr.v_mps, tr.wheel_torque_nm, strict=True):
        f.write(",".join(repr(float(x)) for x in row) + "\n")


def write_plan(result: PlanResult, scenario: Scenario, out_dir: str | Path) -> list[Path]:
    """Write ``plan.json``, ``plan.csv`` and ``plan.png`` into ``out_dir`` (created if needed).

    Returns the paths written. Atomic per file (temporary file + :func:`os.replace`).

    Raises
    ------
    ConfigError
        If ``out_dir`` exists and is not a directory.
    OSError
        If the directory cannot be created or written (no file is left half-written).
    """
    from ecoacc.plotting.timespace import plot_plan

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError("out_dir", str(out), "a directory (created if missing), not a file")
    out.mkdir(parents=True, exist_ok=True)
    record = plan_to_dict(result, scenario)

    def write_json(f: IO[bytes]) -> None:
        f.write((json.dumps(record, indent=2, allow_nan=False) + "\n").encode("utf-8"))

    def write_csv(f: IO[bytes]) -> None:
        import io

        text = io.StringIO()
        _write_csv(result, text)
        f.write(text.getvalue().encode("utf-8"))

    def write_png(f: IO[bytes]) -> None:
        plot_plan(result, scenario, f)

    return atomic_write_files(
        out, [(PLAN_JSON, write_json), (PLAN_CSV, write_csv), (PLAN_PNG, write_png)], fsync=True
    )


def format_plan_summary(result: PlanResult, *, scenario: Scenario | None = None) -> str:
    """A readable summary: outcome, travel time, energy, solve time, crossings, violations.

    With ``scenario`` the crossings table also names the signals.
    """
    head = "feasible" if result.feasible else "INFEASIBLE"
    grid, nan = result.grid_info, float("nan")
    lines = [
        f"plan{f' ({scenario.name})' if scenario else ''}: {head} (status: {result.status})",
        f"  travel time    {result.travel_time_s:8.1f} s",
        f"  wheel energy   {result.wheel_energy_kwh:8.4f} kWh",
        f"  cost           {result.cost:12.1f}",
        f"  solve time     {result.solve_time_s * MS_PER_S:8.1f} ms "
        f"({result.computed_stages} stages computed, {result.reused_stages} reused)",
        f"  lambda {result.lam:g}, reliability {result.reliability:g}, "
        f"grid ds {grid.get('ds_m', nan):g} m / dv {grid.get('dv_mps', nan):g} m/s / "
        f"dt {grid.get('dt_s', nan):g} s",
        _trade_off_line(result),
        "",
        f"crossings ({len(result.crossings)}):",
        f"  {'idx':>3}  {'position_m':>10}  {'time_s':>8}  {'speed_mps':>9}  {'window_s':>17}  "
        f"{'margin_s':>8}" + ("  name" if scenario else ""),
    ]
    for c in result.crossings:
        if c.window is None:
            window, margin = "none", "-"
        else:
            window = f"[{c.window[0]:.1f}, {c.window[1]:.1f}]"
            margin = f"{min(c.time_s - c.window[0], c.window[1] - c.time_s):.2f}"
        name = ""
        if scenario is not None and 0 <= c.signal_index < len(scenario.signals):
            name = "  " + scenario.signals[c.signal_index].name
        lines.append(
            f"  {c.signal_index:>3}  {c.position_m:>10.1f}  {c.time_s:>8.2f}  {c.speed_mps:>9.2f}  "
            f"{window:>17}  {margin:>8}{name}"
        )
    if result.violations:
        lines += ["", f"violations ({len(result.violations)}):"]
        for v in result.violations:
            lines.append(f"  - {v.constraint} at {v.position_m:.0f} m: {v.detail}")
    return "\n".join(lines) + "\n"


def _trade_off_line(result) -> str:
    if result.trade_off == "time-budget" and result.fastest_travel_time_s == result.fastest_travel_time_s:
        return (f"  trade-off time-budget: arrive by {result.deadline_s:.1f} s "
                f"(fastest plan {result.fastest_travel_time_s:.1f} s)")
    return f"  trade-off {result.trade_off}: deadline {result.deadline_s:.1f} s (eco.max_travel_time_s)"
