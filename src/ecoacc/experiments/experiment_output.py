"""What the paper's experiments share: the result record, the default scenario, the output files.

Each experiment writes ``<name>.json`` (the numbers, with the paper's for comparison),
``<name>.csv`` (the plotted data) and ``<name>.png`` into its folder, atomically.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

from ecoacc.config.scenario import Scenario, load_scenario
from ecoacc.io import atomic_write_text, to_json
from ecoacc.plotting.base import save_png

DEFAULT_SCENARIO = "arcadia"


@dataclass(frozen=True)
class ExperimentResult:
    """Files written by one experiment and its numbers (the JSON content)."""

    name: str
    files: list[Path]
    data: dict


def scenario_or_default(scenario: Scenario | str | None) -> Scenario:
    """The scenario given, a built-in name or path loaded, or the default ``arcadia``."""
    return (
        load_scenario(DEFAULT_SCENARIO)
        if scenario is None
        else (load_scenario(scenario) if isinstance(scenario, str | Path) else scenario)
    )


def write_experiment(out_dir: Path, name: str, data: dict, rows: list[dict], fig) -> ExperimentResult:
    """Write ``name``.json (``data``), .csv (``rows``) and .png (``fig``) into ``out_dir``."""
    out = Path(out_dir)
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    files = [out / f"{name}.json", out / f"{name}.csv", out / f"{name}.png"]
    atomic_write_text(files[0], to_json(data))
    atomic_write_text(files[1], buf.getvalue())
    save_png(fig, files[2])
    return ExperimentResult(name, files, data)


def pct_less(x: float | None, base: float | None) -> float | None:
    """How much less ``x`` is than ``base`` [%] (None when either is missing or base is 0)."""
    if x is None or base is None or base == 0:
        return None
    return (1.0 - x / base) * 100.0
