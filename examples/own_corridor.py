"""A corridor of your own: plan it, drive it, write the outputs ``ecoacc run --out`` writes.

    python examples/own_corridor.py [OUT_DIR]

The corridor is examples/my_corridor.toml: it extends the built-in ``arcadia`` (car, planner,
ACC) and brings its own road and three signals.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ecoacc.config.scenario import load_scenario
from ecoacc.experiments.runs import run_one, write_run
from ecoacc.planning.dp import EcoPlanner

HERE = Path(__file__).resolve().parent


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else Path("runs/own-corridor")
    scenario = load_scenario(HERE / "my_corridor.toml")
    plan = EcoPlanner(scenario).solve()
    print(f"plan: {plan.status}, arrives at {plan.travel_time_s:.1f} s")
    for c in plan.crossings:
        print(f"  stop line {c.position_m:g} m at {c.time_s:.1f} s, {c.speed_mps:.1f} m/s "
              f"(window {c.window[0]:g}-{c.window[1]:g} s)")
    trip = run_one(scenario, controller="eco-acc", traffic="builtin", seed=0, fuel=False)
    s = trip.summary
    print(f"trip: {s.travel_time_s:.1f} s, {s.wheel_energy_kwh_at_equal_final_speed:.3f} kWh, "
          f"{s.stops} stops, {s.red_light_violations} red-light violations, {s.collisions} collisions")
    for path in write_run(trip, scenario, out, figures=True):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
