"""The ACC and its safety stack (paper §II-B): what turns an observation and a reference speed
into a wheel-torque command, every 200 ms.

The control stack, in order:

0. **observation guard** (:mod:`~ecoacc.control.guard`), in front of the planner and the ACC:
   stale or missing SPaT becomes a red of unknown end within stopping reach, invalid sensor
   values are held for a short while, a lost radar track is coasted;
1. **MPC** (:mod:`~ecoacc.control.mpc`, ``source="mpc"``): the QP of eq. 17 solved
   successfully, with the stop-line constraints of the SPaT logic
   (:mod:`~ecoacc.control.signal_logic`) and the robust invariant terminal sets
   (:mod:`~ecoacc.control.invariant_sets`); within the ISO 15622 comfort limits (soft
   deceleration and negative-jerk constraints) unless the situation requires more
   (:meth:`~ecoacc.control.controller.AccController.emergency_decel_mps2`: keeping ``d_min``
   behind the lead, stopping behind a braking lead, stopping at a red line), when they are
   dropped for ``EMERGENCY_HOLD_S`` (``ControlResult.emergency``);
2. **shifted previous plan** (:mod:`~ecoacc.control.fallback`, ``source="shifted"``): when the
   solve failed (or was late), the last successful plan advanced by the steps since it was
   computed, if it still has steps left and is consistent with the measurement (same stop-line
   context and lead presence, speed within ``acc.plan_v_tol_mps``, gap and stop-line distance
   within ``acc.plan_gap_tol_m``) and does not cross a red line;
3. **deterministic braking** (``source="braking"``): coast while nothing needs braking, brake at
   ``acc.brake_decel_mps2`` once the stop line or the lead's worst-case stopping point is within
   that deceleration's reach, harder (up to the brake limit) when more is required; with an
   invalid observation (NaN, inf, a negative speed or gap), a firm stop at
   ``acc.brake_decel_mps2`` ("blind").

:class:`~ecoacc.control.controller.AccController` runs 1-3 and never raises; the closed loop
(:func:`ecoacc.sim.loop.run_episode`) puts 0 in front of every controller.
:mod:`~ecoacc.control.reference` is the nonlinear (CasADi/IPOPT) twin of the QP, for tests.
"""
