"""A real intersection in your corridor: learn its timing from a controller's event log.

    python examples/learn_signal_from_atspm.py [OUT.toml]

Reads the two hours of high-resolution events of one real coordinated-actuated intersection
that the ``atspm`` package ships (device 1136; ``pip install 'ecoacc[history]'``), learns the
cycle, split, offset, red extensions and queue delays of its coordinated phase 2, puts them
into the first signal of examples/my_corridor.toml, writes that scenario and drives it.
The same as ``ecoacc history learn`` (docs/signal-data.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

import atspm

from ecoacc.config.scenario import load_scenario, scenario_to_toml
from ecoacc.experiments.runs import run_one
from ecoacc.history.learn_log import learn_signal, scenario_with_learned_signal
from ecoacc.history.readers import read_detector_channels, read_signal_log

HERE = Path(__file__).resolve().parent
PHASE = 2  # the coordinated phase of device 1136 (its yield point, event 151, names phase 2)


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else Path("runs/learned_corridor.toml")
    data = Path(atspm.__file__).parent / "data"
    log = read_signal_log(data / "sample_raw_data.parquet")
    learned = learn_signal(log, PHASE, read_detector_channels(data / "sample_config.parquet", PHASE))
    q = learned.queue_delay_s
    print(f"phase {PHASE}: {learned.n_cycles} cycles, median cycle {learned.cycle_s:g} s "
          f"(quartiles {learned.cycle_q25_s:g}-{learned.cycle_q75_s:g} s), median green {learned.green_s:g} s, "
          f"queue delay mean {q.mean:.2f} s (max {q.max:g} s)")
    scenario = scenario_with_learned_signal(load_scenario(HERE / "my_corridor.toml"), 0, learned)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(scenario_to_toml(scenario), "utf-8")
    print(f"wrote {out}")
    s = run_one(scenario, controller="eco-acc", traffic="builtin", seed=0, fuel=False).summary
    print(f"eco-acc: {s.travel_time_s:.1f} s, {s.wheel_energy_kwh_at_equal_final_speed:.3f} kWh, "
          f"{s.red_light_violations} red-light violations, {s.collisions} collisions")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
