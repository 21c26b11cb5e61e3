"""Reliability: fault injection, the scenario library, Monte Carlo campaigns.

Layers (imported downward only): :mod:`~ecoacc.reliability.faults` (fault models as wrappers
around an :class:`~ecoacc.envs.base.Environment` and :class:`~ecoacc.control.mpc.AccMpc`),
:mod:`~ecoacc.reliability.episode` (one faulty episode of the control stack users run, evaluated
on ground truth by :mod:`ecoacc.evaluation`), :mod:`~ecoacc.reliability.library` (declarative maneuvers as TOML
data files with pass criteria and verdicts) and :mod:`~ecoacc.reliability.campaign` (randomised
corridors x faults, per-run records, replay files).

What is under test is the control stack of :mod:`ecoacc.control` (the observation guard, the
ACC and its fallback chain), exactly as ``ecoacc run`` drives it; each link of the fallback
chain is tested under injected faults in ``tests/reliability/test_fallback_chain.py``.
"""
