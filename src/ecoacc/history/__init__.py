"""Historical signal data: ATSPM event logs, and the queue-delay / red-duration distributions
learned from them (paper §III-A, Fig. 5).

- :func:`run_history` runs the SUMO corridor without the ego and writes the logs;
- :func:`read_atspm` / :func:`write_atspm` read and write one intersection's log;
- :func:`estimate_distributions` builds each intersection's PMF and CDF;
- :func:`write_scenario_with_distributions` puts them into a scenario TOML for ``plan``/``run``;
- :func:`plot_distributions` draws them (Fig. 5; :mod:`ecoacc.plotting.history`);
- :func:`learn_history` does it all and writes the outputs (``ecoacc history simulate``);
- :func:`read_signal_log` reads a real controller log (Indiana CSV or ``atspm`` parquet) and
  :func:`learn_signal` learns one signal's cycle, split, offset and distributions from it,
  :func:`write_learned_scenario` puts them into a scenario (``ecoacc history learn``).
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
from ecoacc.history.learn_log import LearnedSignal, learn_signal, write_learned_scenario
from ecoacc.history.readers import read_detector_channels, read_signal_log
from ecoacc.history.run import read_history, run_history
from ecoacc.plotting.history import plot_distributions

__all__ = [
    "HistoryResult",
    "IntersectionDistributions",
    "LearnedSignal",
    "SignalLog",
    "estimate_distributions",
    "learn_history",
    "learn_signal",
    "plot_distributions",
    "pmf_from_samples",
    "read_atspm",
    "read_detector_channels",
    "read_history",
    "read_signal_log",
    "run_history",
    "scenario_with_distributions",
    "write_atspm",
    "write_learned_scenario",
    "write_scenario_with_distributions",
]
