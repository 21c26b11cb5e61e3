"""ECO-ACC against ACC-only on the same traffic and seeds, from Python.

    python examples/compare_controllers.py [SCENARIO] [--seeds N]

Prints one line per run and the mean difference of ECO-ACC against ACC-only. SCENARIO is a
built-in name or a TOML path (default: examples/my_corridor.toml, next to this script).
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from ecoacc.config.scenario import load_scenario
from ecoacc.experiments.runs import run_one

HERE = Path(__file__).resolve().parent


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario", nargs="?", default=str(HERE / "my_corridor.toml"))
    p.add_argument("--seeds", type=int, default=2)
    args = p.parse_args(argv)
    scenario = load_scenario(args.scenario)
    energy: dict[str, list[float]] = {"eco-acc": [], "acc-only": []}
    for seed in range(args.seeds):
        for controller in energy:
            s = run_one(scenario, controller=controller, traffic="builtin", seed=seed, fuel=False).summary
            energy[controller].append(s.wheel_energy_kwh_at_equal_final_speed)
            print(f"{controller:<8} seed {seed}: {s.wheel_energy_kwh_at_equal_final_speed:.3f} kWh, "
                  f"{s.travel_time_s:.1f} s, {s.stops} stops, {s.red_light_violations} red-light violations, "
                  f"{s.collisions} collisions")
    saving = statistics.mean(100.0 * (e - a) / a for e, a in zip(energy["eco-acc"], energy["acc-only"], strict=True))
    print(f"ECO-ACC vs ACC-only: {saving:+.1f} % wheel energy (mean over {args.seeds} seeds)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
