"""Historical signal data from SUMO: the corridor without the ego for H hours (paper §III-A).

The paper learns each intersection's queue-delay distribution from a month of historical SPaT
and detector data; here SUMO's corridor of the scenario (the shipped one, or the one built for
the scenario: :mod:`ecoacc.envs.sumo.build`, with its evening-peak demand) plays the field, and
its controller events are written in the ATSPM high-resolution format, so that real exports can
be used in their place.
"""

from __future__ import annotations

from pathlib import Path

from ecoacc.choices import HISTORY_MAX_HOURS
from ecoacc.config.scenario import Scenario
from ecoacc.errors import ConfigError
from ecoacc.history.atspm import DEFAULT_START, SignalLog, write_atspm
from ecoacc.units import S_PER_H


def log_file_name(signal_index: int) -> str:
    """File name of intersection ``signal_index`` (0-based) in a history folder."""
    return f"signal_{signal_index + 1}.csv"


def run_history(
    scenario: Scenario,
    hours: float,
    seed: int,
    out_dir: Path | str,
    *,
    signals: str = "actuated",
    demand_scale: float = 1.0,
    progress=None,
) -> tuple[Path, ...]:
    """Run SUMO for ``hours`` simulated hours and write one ATSPM log per intersection.

    Returns the paths ``out_dir/signal_{k}.csv`` (k = 1..n, in the scenario's order).
    """
    if not 0.0 < hours <= HISTORY_MAX_HOURS:
        raise ConfigError("hours", hours, f"a duration in (0, {HISTORY_MAX_HOURS:g}] h")
    from ecoacc.history.sumo_recorder import record_signal_events  # SUMO: imported on use

    rows = record_signal_events(scenario, hours * S_PER_H, seed, signals=signals,
                                demand_scale=demand_scale, progress=progress)
    out = Path(out_dir)
    return tuple(
        write_atspm(out / log_file_name(i), SignalLog.from_rows(r, start=DEFAULT_START))
        for i, r in enumerate(rows)
    )


def read_history(out_dir: Path | str, n_signals: int) -> tuple[SignalLog, ...]:
    """Read the logs :func:`run_history` wrote (or real exports named the same way)."""
    from ecoacc.history.atspm import read_atspm

    return tuple(read_atspm(Path(out_dir) / log_file_name(i)) for i in range(n_signals))
