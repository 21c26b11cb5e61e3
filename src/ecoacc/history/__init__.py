"""Historical signal data: ATSPM event logs, and the queue-delay / red-duration distributions
learned from them (paper §III-A, Fig. 5).

- :func:`run_history` runs the SUMO corridor without the ego and writes the logs;
- :func:`read_atspm` / :func:`write_atspm` read and write one intersection's log;
- :func:`estimate_distributions` builds each intersection's PMF and CDF;
- :func:`write_scenario_with_distributions` puts them into a scenario TOML for ``plan``/``run``;
- :func:`plot_distributions` draws them (Fig. 5; :mod:`ecoacc.plotting.history`);
- :func:`learn_history` does it all and writes the outputs (``ecoacc history``).
"""

from ecoacc.history.atspm import SignalLog, read_atspm, write_atspm
from ecoacc.history.estimate import (
    IntersectionDistributions,
    estimate_distributions,
    pmf_from_samples,
    scenario_with_distributions,
    write_scenario_with_distributions,
)
from ecoacc.history.learn import HistoryResult, learn_history
from ecoacc.history.run import read_history, run_history
from ecoacc.plotting.history import plot_distributions

__all__ = [
    "HistoryResult",
    "IntersectionDistributions",
    "SignalLog",
    "estimate_distributions",
    "learn_history",
    "plot_distributions",
    "pmf_from_samples",
    "read_atspm",
    "read_history",
    "run_history",
    "scenario_with_distributions",
    "write_atspm",
    "write_scenario_with_distributions",
]
