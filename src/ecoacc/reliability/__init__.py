"""Reliability: fault injection, the observation guard, the scenario library, Monte Carlo campaigns.

Layers (imported downward only): :mod:`~ecoacc.reliability.faults` (fault models as wrappers
around an :class:`~ecoacc.envs.base.Environment` and :class:`~ecoacc.control.mpc.AccMpc`, and
the :class:`~ecoacc.reliability.faults.ObservationGuard` in front of the ACC),
:mod:`~ecoacc.reliability.metrics` (ground-truth safety and ISO 15622 comfort metrics, kinematic
avoidability), :mod:`~ecoacc.reliability.library` (declarative maneuvers as TOML data files with
pass criteria and verdicts) and :mod:`~ecoacc.reliability.campaign` (randomised corridors x
faults, per-run records, replay files).

The ACC fallback chain under test (``ecoacc.control.controller`` / ``ecoacc.control.fallback``)
---------------------------------------------------------------------------------------------
Every 200 ms the ACC tries, in order:

1. **MPC** (``source="mpc"``): the QP of eq. 17 solved successfully; within the ISO 15622
   comfort limits (soft deceleration and negative-jerk constraints) unless the situation
   requires more (:meth:`ecoacc.control.controller.AccController.emergency_decel_mps2`: keeping
   ``d_min`` behind the lead, stopping behind a braking lead, stopping at a red line), when
   they are dropped for ``EMERGENCY_HOLD_S`` (``ControlResult.emergency``);
2. **shifted previous plan** (``source="shifted"``): when the solve failed (or was late), the
   last successful plan advanced by the steps since it was computed, if it still has steps left
   and is consistent with the measurement (same stop-line context and lead presence, speed within
   ``acc.plan_v_tol_mps``, gap and stop-line distance within ``acc.plan_gap_tol_m``);
3. **deterministic braking** (``source="braking"``): coast while nothing needs braking, brake at
   ``acc.brake_decel_mps2`` once the stop line or the lead's worst-case stopping point is within
   that deceleration's reach, harder (up to the brake limit) when more is required; with an
   invalid observation (NaN, inf, a negative speed or gap), a firm stop at
   ``acc.brake_decel_mps2`` ("blind").

Each link is tested under injected faults in ``tests/reliability/test_fallback_chain.py``.
"""
