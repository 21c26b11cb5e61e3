"""Ground-truth evaluation of an episode: the one definition of every count and figure the
project reports (red-light violations, collisions, speeding, d_min and comfort exceedances,
stops, wheel energy), computed from the environment's true-state log.

:mod:`~ecoacc.evaluation.metrics` holds the building blocks (swept gaps, ISO 15622 comfort,
kinematic avoidability); :mod:`~ecoacc.evaluation.truth` the log and the evaluator. The package
depends on the scenario and the models only, so every layer above it (the closed loop, the
baselines, the experiments, the reliability campaigns) uses the same evaluator.
"""

from ecoacc.evaluation.truth import GroundTruth, RedLightCrossing, TruthLog, evaluate_truth

__all__ = ["GroundTruth", "RedLightCrossing", "TruthLog", "evaluate_truth"]
