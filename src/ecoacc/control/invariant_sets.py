"""Robust control-invariant terminal sets C_TL and C_f of the ACC MPC (paper eq. 17, last line).

Model (paper eq. 13-14, flat road, linear, uncertain)
-----------------------------------------------------
With the net controllable acceleration ``u = T_w / (m R_w) - g C_r`` and the aerodynamic drag
deceleration ``w = rho A C_d v^2 / (2 m)`` treated as an uncertainty (Lefevre, Carvalho and
Borrelli 2016), one sampling period ``t_s`` with ``u`` and ``w`` held constant gives

    v+ = v + t_s (u - w),        d+ = d - t_s (v + v+) / 2,

where ``d`` is the distance to an obstacle ahead. (Eq. 13 integrates the position with forward
Euler, ``d+ = d - t_s v``; we hold the acceleration over the step, which is just as linear and
matches the plant integrator :meth:`VehicleModel.step`, whose travelled distance is exactly
``t_s (v + v+) / 2``.)

The uncertainty bound. On ``0 <= v <= v_max`` the drag satisfies ``0 <= w <= w_max`` with
``w_max = rho A C_d v_max^2 / (2m)``. That *box* bound cannot make a standstill behind an obstacle
robustly invariant: keeping ``v+ >= 0`` for ``w = w_max`` needs ``u >= w_max > 0``, and then
``w = 0`` makes the car creep forward by ``t_s^2 w_max / 2`` every step. We therefore use the
sharper sector bound that the quadratic drag also satisfies, ``0 <= w <= c v`` with
``c = rho A C_d v_max / (2 m)`` (it equals the box bound at ``v_max`` and vanishes at rest), i.e.
``w = theta v`` with ``theta in [0, c]``: a linear model with a polytopic (two-vertex)
uncertainty. The input is bounded by ``u_min = a_dec^max`` (eq. 15) and a constant ``u_max``
(the tractive limit at ``v_max``: the power limit makes the true bound larger at lower speed).

Construction (inner approximation, then certificate)
----------------------------------------------------
1. Robust stopping distance with the design deceleration ``b`` (``AccConfig.terminal_decel_mps2``,
   below the brake limit): ``q(v) = v^2 / (2 b) + t_s v / 2``. The second term is the
   discrete-time overshoot: the held-acceleration model cannot stop *inside* a step, so the last
   step of a stop covers ``t_s v / 2``; ``{d >= q(v)}`` is invariant for braking at ``b``
   (the "energy" ``d - q(v)`` does not decrease, it even gains ``t_s^2 b / 2`` per step).
2. ``q`` is convex, so its piecewise-linear interpolant on ``n`` equal speed segments
   (``AccConfig.set_segments``) is the max of its chords, lies above ``q``, and its epigraph is
   a polytope inside ``{d >= q(v)}``:

       C = {(d, v) : d >= alpha_i v + beta_i (i = 1..n), 0 <= v <= v_max}  =  {H x <= h}.

3. Certificate: ``C`` is unbounded only along ``+d`` (which the dynamics map to itself), so it
   is robust control invariant iff every vertex ``(l(v_j), v_j)`` has one ``u in [u_min, u_max]``
   with ``H x+ <= h`` for both uncertainty vertices ``theta in {0, c}`` (a convex combination of
   states then uses the same combination of inputs; the successor is affine in ``theta``). Each
   row gives an interval for ``u``; we intersect them and raise if one is empty. The chord
   interpolation error ``h_seg^2 / (8 b)`` is covered by the ``t_s^2 b / 2`` gain and by the
   brake reserve ``|a_dec^max| - b``.

C_TL (red light ahead): ``d = d_TL``, the stop line is a stopped obstacle.

C_f (front vehicle, parametrised by the lead's speed ``v_L``): the lead's worst-case stopping
point, ``p_L + v_L^2 / (2 a_L)`` with the assumed maximum lead deceleration ``a_L``
(``AccConfig.lead_decel_max_mps2``), never moves backwards whatever the lead does (exactly, also
in discrete time with held acceleration). It is therefore a virtual *fixed* obstacle, and

    C_f(v_L) = {(d_f, v) : (d_f - d_min + v_L^2 / (2 a_L), v) in C_TL-form, d_f >= d_min},

i.e. ``H x <= h + H[:, 0] * (d_min - v_L^2 / (2 a_L))`` plus the row ``-d_f <= -d_min``. The
same braking that certifies C_TL certifies C_f against every lead behaviour with deceleration at
most ``a_L``; the extra row holds because, braking at ``b`` behind a lead braking harder, the gap
shrinks monotonically to its final value, which is at least ``d_min``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ecoacc.config.scenario import AccConfig, VehicleConfig
from ecoacc.errors import ConfigError
from ecoacc.models.vehicle import VehicleModel
from ecoacc.units import GRAVITY_MPS2

DERATE_STEP = 0.9  # [-] a downhill design deceleration that fails is multiplied by this ...
DERATE_FLOOR = 0.5  # [-] ... down to this fraction of acc.terminal_decel_mps2
CERTIFICATE_TOL = 1e-9  # [m or m/s] slack of the vertex certificate's interval intersection


@dataclass(frozen=True)
class Polytope:
    """``{x : H x <= h}`` in the plane ``x = (d [m], v [m/s])``."""

    H: np.ndarray
    h: np.ndarray

    def contains(self, x: np.ndarray, tol: float = 1e-9) -> np.ndarray | bool:
        """Membership of one point ``(2,)`` (a bool) or of points ``(n, 2)`` (a bool array)."""
        x = np.asarray(x, dtype=float)
        inside = np.all(x @ self.H.T <= self.h + tol, axis=-1)
        return bool(inside) if x.ndim == 1 else inside


@dataclass(frozen=True)
class UncertainLongitudinalModel:
    """The held-acceleration linear model with drag ``w = theta v``, ``theta in [0, c]``.

    Parameters
    ----------
    dt_s : float
        Sampling time ``t_s`` [s].
    u_min_mps2, u_max_mps2 : float
        Bounds of the net controllable acceleration ``u = T_w/(m R_w) - g C_r`` [m/s^2].
    v_max_mps : float
        Speed bound of the set [m/s].
    drag_sector_per_s : float
        ``c = rho A C_d v_max / (2 m)`` [1/s].
    """

    dt_s: float
    u_min_mps2: float
    u_max_mps2: float
    v_max_mps: float
    drag_sector_per_s: float

    @classmethod
    def from_config(cls, vehicle: VehicleConfig, acc: AccConfig, v_max_mps: float,
                    grade_range_rad: tuple[float, float] = (0.0, 0.0)) -> UncertainLongitudinalModel:
        """The model of a vehicle on a road whose grade lies in ``grade_range_rad``.

        The rolling and grade resistance ``g (cos(theta) C_r + sin(theta))`` is taken at its
        worst for each bound: the steepest downhill for the braking bound ``u_min`` (less
        deceleration is left), the steepest uphill for the tractive bound ``u_max``. On a flat
        road that is ``g C_r`` for both, eq. 15.
        """
        model = VehicleModel(vehicle)
        m_r = vehicle.mass_kg * vehicle.wheel_radius_m
        lo, hi = grade_range_rad
        resist_min = GRAVITY_MPS2 * (np.cos(lo) * vehicle.rolling_coef + np.sin(lo))
        resist_max = GRAVITY_MPS2 * (np.cos(hi) * vehicle.rolling_coef + np.sin(hi))
        u_max = float(model.torque_max_nm(v_max_mps)) / m_r - resist_max
        return cls(
            dt_s=acc.dt_s,
            u_min_mps2=float(vehicle.wheel_torque_min_nm / m_r - resist_min),
            u_max_mps2=float(u_max),
            v_max_mps=v_max_mps,
            drag_sector_per_s=model.drag_k * v_max_mps / vehicle.mass_kg,
        )

    @property
    def theta_vertices(self) -> tuple[float, float]:
        return (0.0, self.drag_sector_per_s)

    def successor(self, d_m, v_mps, u_mps2, theta_per_s):
        """``(d+, v+)`` of the linear model (array-friendly)."""
        ts = self.dt_s
        v_next = v_mps + ts * (u_mps2 - theta_per_s * v_mps)
        return d_m - 0.5 * ts * (v_mps + v_next), v_next

    def affine_in_u(self, d_m: float, v_mps: float, theta_per_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Successor as ``x0 + g u``: returns ``(x0, g)`` with ``x = (d, v)``."""
        ts = self.dt_s
        v0 = v_mps * (1.0 - ts * theta_per_s)
        x0 = np.array([d_m - 0.5 * ts * (v_mps + v0), v0])
        g = np.array([-0.5 * ts * ts, ts])
        return x0, g


@dataclass(frozen=True)
class StoppingSet:
    """``C_TL``: the epigraph of the piecewise-linear robust stopping distance ``l(v)``.

    ``slopes_spm`` [s] and ``intercepts_m`` [m] give the chords ``d >= alpha_i v + beta_i``;
    ``polytope`` is the set as ``H x <= h`` with ``x = (d, v)``.
    """

    model: UncertainLongitudinalModel
    decel_mps2: float
    nodes_mps: np.ndarray
    slopes_spm: np.ndarray
    intercepts_m: np.ndarray
    polytope: Polytope
    certified_inputs_mps2: np.ndarray  # one admissible u per vertex (the certificate)

    def stopping_distance_m(self, v_mps):
        """``l(v) = max_i (alpha_i v + beta_i)`` [m] (array-friendly)."""
        v = np.asarray(v_mps, dtype=float)
        return np.max(np.multiply.outer(v, self.slopes_spm) + self.intercepts_m, axis=-1)


def robust_stopping_distance_m(v_mps, decel_mps2: float, dt_s: float):
    """``q(v) = v^2 / (2 b) + t_s v / 2`` [m]: braking at ``b`` in the held-acceleration model."""
    v = np.asarray(v_mps, dtype=float)
    return v * v / (2.0 * decel_mps2) + 0.5 * dt_s * v


def _admissible_input_interval(
    H: np.ndarray, h: np.ndarray, model: UncertainLongitudinalModel, d_m: float, v_mps: float
) -> tuple[float, float]:
    """Interval of ``u`` keeping the successor in ``{H x <= h}`` for every uncertainty vertex."""
    lo, hi = model.u_min_mps2, model.u_max_mps2
    for theta in model.theta_vertices:
        x0, g = model.affine_in_u(d_m, v_mps, theta)
        a = H @ g
        b = h - H @ x0
        for ai, bi in zip(a, b, strict=True):
            if abs(ai) < 1e-15:
                if bi < -CERTIFICATE_TOL:
                    return 1.0, 0.0
            elif ai > 0:
                hi = min(hi, bi / ai)
            else:
                lo = max(lo, bi / ai)
    return lo, hi


def build_stop_set(model: UncertainLongitudinalModel, decel_mps2: float, segments: int) -> StoppingSet:
    """Build and certify ``C_TL`` (see the module docstring).

    Raises
    ------
    ConfigError
        If the design deceleration exceeds the brake limit or the certificate fails.
    """
    if decel_mps2 >= -model.u_min_mps2:
        raise ConfigError(
            "acc.terminal_decel_mps2", decel_mps2, f"a deceleration below the brake limit {-model.u_min_mps2:.3g} m/s^2"
        )
    nodes = np.linspace(0.0, model.v_max_mps, segments + 1)
    q = robust_stopping_distance_m(nodes, decel_mps2, model.dt_s)
    slopes = np.diff(q) / np.diff(nodes)
    intercepts = q[:-1] - slopes * nodes[:-1]
    H = np.vstack([np.column_stack([-np.ones(segments), slopes]), [[0.0, 1.0], [0.0, -1.0]]])
    h = np.concatenate([-intercepts, [model.v_max_mps, 0.0]])
    inputs = np.empty(len(nodes))
    for j, (vj, dj) in enumerate(zip(nodes, q, strict=True)):
        lo, hi = _admissible_input_interval(H, h, model, float(dj), float(vj))
        if lo > hi + CERTIFICATE_TOL:
            raise ConfigError(
                "acc.terminal_decel_mps2", decel_mps2,
                f"a design deceleration for which C_TL is robust invariant (vertex v = {vj:.3g} m/s fails;"
                " lower it or raise acc.set_segments)",
            )
        inputs[j] = lo  # the hardest admissible braking
    return StoppingSet(model, decel_mps2, nodes, slopes, intercepts, Polytope(H, h), inputs)


@dataclass(frozen=True)
class FrontVehicleSet:
    """``C_f(v_L)``: ``C_TL`` shifted to the lead's worst-case stopping point, plus ``d_f >= d_min``."""

    stop_set: StoppingSet
    d_min_m: float
    lead_decel_mps2: float

    def lead_stop_distance_m(self, v_lead_mps):
        """``v_L^2 / (2 a_L)`` [m]: the least distance the lead can still travel."""
        v = np.maximum(np.asarray(v_lead_mps, dtype=float), 0.0)
        return v * v / (2.0 * self.lead_decel_mps2)

    def offset_m(self, v_lead_mps) -> float:
        """``d_min - v_L^2 / (2 a_L)``: ``x in C_f(v_L)`` iff ``(d_f - offset, v) in C_TL`` and ``d_f >= d_min``."""
        return float(self.d_min_m - self.lead_stop_distance_m(v_lead_mps))

    def polytope(self, v_lead_mps: float) -> Polytope:
        base = self.stop_set.polytope
        h = base.h + base.H[:, 0] * self.offset_m(v_lead_mps)
        return Polytope(np.vstack([base.H, [[-1.0, 0.0]]]), np.concatenate([h, [-self.d_min_m]]))


def build_sets(vehicle: VehicleConfig, acc: AccConfig, v_max_mps: float,
               grade_range_rad: tuple[float, float] = (0.0, 0.0)) -> tuple[StoppingSet, FrontVehicleSet]:
    """``(C_TL, C_f)`` for a vehicle, the ACC settings, the speed bound ``v_max_mps`` and the
    road's grade range (the sets are certified for every grade in it).

    On a steep downhill the brake reserve below the design deceleration shrinks (gravity takes
    part of ``u_min``); where ``acc.terminal_decel_mps2`` cannot be certified there, the design
    deceleration is lowered in steps of ``DERATE_STEP`` (down to ``DERATE_FLOOR`` of it): the
    sets then ask for earlier, gentler braking. Raises the first certificate error if none works.
    """
    model = UncertainLongitudinalModel.from_config(vehicle, acc, v_max_mps, grade_range_rad)
    first_error = None
    decel = acc.terminal_decel_mps2
    while decel >= DERATE_FLOOR * acc.terminal_decel_mps2 - 1e-12:
        try:
            stop = build_stop_set(model, decel, acc.set_segments)
            return stop, FrontVehicleSet(stop, acc.d_min_m, acc.lead_decel_max_mps2)
        except ConfigError as exc:
            first_error = first_error or exc
            if grade_range_rad[0] >= 0.0:
                break  # no downhill: the configured deceleration itself is the problem
            decel *= DERATE_STEP
    raise first_error
