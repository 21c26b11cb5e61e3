"""ecoacc: Ecological Adaptive Cruise Control (Bae, Kim, Guanetti, Borrelli, Moura 2019).

The package follows the paper's block diagram, one room per role, imported downward only
(``tests/test_architecture.py`` checks it):

- ``config``: the scenario schema (frozen dataclasses, validated on load);
- ``models``: vehicle dynamics, signals and their forecasts, observations, kinematics, comfort;
- ``planning``: the chance-constrained eco-driving DP (paper §II-A);
- ``control``: the ACC (paper §II-B): observation guard, SPaT logic, MPC, invariant sets,
  fallbacks;
- ``envs``: the environments (built-in corridor with IDM traffic, SUMO) and the one ego plant;
- ``history``: signal history (ATSPM logs) and the queue-delay distributions learned from it;
- ``sim``: the closed loop, its controllers and the episode summary;
- ``baselines``: external drivers (SUMO's GLOSA);
- ``fuel``, ``plotting``, ``io``: equivalent fuel (FASTSim), figures, output files;
- ``experiments``: runs, comparisons, sweeps, the paper's figures; ``reliability``: faults,
  scenario library, campaigns; ``cli``: the ``ecoacc`` command.

Importing the package has no side effects; heavy modules are imported where they are used.
"""

__version__ = "0.3.0.dev0"  # the one version source (pyproject.toml reads it)
