"""Discretisation of the eco-driving problem (paper eq. 3-9) in the space domain.

Stages
    The road is cut at every stop line; each piece is split into equal steps no longer than
    ``eco.ds_m``. Stage ``k`` runs from ``s[k]`` to ``s[k+1]``, so every stop line is exactly a
    stage boundary and crossing times are evaluated at the true stop-line position.

Control parametrisation (documented equivalent of the paper's wheel-torque input)
    The control of stage ``k`` is the speed ``v_j`` on the grid at the next boundary. With
    constant acceleration over the stage (exact for constant net force per unit distance),

        a      = (v_j^2 - v_i^2) / (2 ds)          (eq. 3, first row, in its exact form)
        dt     = 2 ds / (v_i + v_j)                (eq. 3, second row)
        T_w    = R_w (m a + F_res)                 (eq. 1 inverted)

    with the resistance averaged over the stage: aerodynamic ``k (v_i^2 + v_j^2)/2`` (v^2 is
    linear in s under constant acceleration, so this is the exact space average), rolling at
    the mean speed, grade at the stage midpoint. Choosing ``v_j`` is therefore the same as
    choosing a constant wheel torque over the stage, restricted to the torques that land on the
    speed grid; the bounds of eq. 6-8 become bounds on ``v_j``.

Moves over several stages
    One stage of 10 m cannot change the speed by less than one grid step, 0.2 m/s, i.e. by
    less than ``v dv / ds`` ~ 0.2-0.4 m/s^2 at cruising speeds: coasting (a few hundredths of
    m/s^2 on the flat, a gentle gain of speed down a grade) is not on the grid, and a plan
    brakes to hold its speed down a grade or pushes where it could roll. So a move may also
    span 2 .. ``eco.move_stages_max`` stages to the next grid speed down or up with constant
    acceleration, charged stage by stage exactly as above with the off-grid speeds of the
    constant-acceleration profile at the boundaries it passes (``kernel.multi_stage_tables``).
    It passes no stop line, so every crossing is still checked at its exact time.

Stage cost (eq. 4)
    ``(T_w[kN m]^2 + lambda / v^2) ds^2`` with ``ds / v`` read as the stage time ``dt``:
    ``c = T_w[kN m]^2 ds^2 + lambda dt^2``. Units: T_w in kN m, ds in m, dt in s; so lambda is
    in kN^2 m^4 / s^2 ... i.e. the cost unit is (kN m^2)^2 and lambda converts s^2 into it.
    The ``dt`` form stays finite when the stage starts from rest (v_i = 0).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from ecoacc.config.scenario import Scenario, VehicleConfig
from ecoacc.models.vehicle import VehicleModel
from ecoacc.planning import kernel
from ecoacc.units import GRAVITY_MPS2, NM_PER_KNM

J_PER_KJ = 1000.0  # [J/kJ] the unit of eco.energy_weight

SPEED_EPS = 1e-9  # [m/s] tolerance on speed-limit comparisons


@dataclass(frozen=True)
class StageGrid:
    """Stages, speed grid and the transition tables of every stage.

    Attributes
    ----------
    s_m : (N+1,) stage boundaries [m]
    v_mps : (J,) speed grid [m/s]
    signal_at : (N+1,) index of the signal whose stop line is boundary k, else -1
    v_max_mps : (N+1,) speed limit at each boundary [m/s]
    j_lo, j_hi : (N, J) admissible next-speed index range (inclusive) from speed i at stage k;
        ``j_lo > j_hi`` when there is none
    cost : (N, J, W) stage cost of the transition ``i -> j_lo + w``
    dt_s : (N, J, W) stage time of that transition [s]
    torque_nm : (N, J, W) constant wheel torque of that transition [N m]
    m_ok : (N, J, M - 1, 2) whether the move from speed i at boundary k over ``2 + m`` stages
        to speed ``i - 1`` (last index 0) or ``i + 1`` (1) is admissible
    m_cost : (N, J, M - 1, 2) cost of the move from speed i at boundary k over ``2 + m`` stages
        to speed ``i - 1`` (last index 0) or ``i + 1`` (1); inf where inadmissible
    m_dt_s : (N, J, M - 1, 2) time of that move [s]
    grade_rad : (N + 1,) grade of every stage at its midpoint [rad] (0 after the last)
    move_stages_max : M, the longest move [stages]
    terminal_j : index of the terminal speed (the plan's target speed at the road end)
    terminal_lo_j : lowest terminal speed index admitted at the road end: ``terminal_j`` with
        the exact terminal (``terminal="exact"``), the lowest speed >= ``eco.min_speed_mps``
        with the relaxed one (``"relaxed"``, whose value function charges the shortfall)
    """

    s_m: np.ndarray
    v_mps: np.ndarray
    signal_at: np.ndarray
    v_max_mps: np.ndarray
    j_lo: np.ndarray
    j_hi: np.ndarray
    cost: np.ndarray
    dt_s: np.ndarray
    torque_nm: np.ndarray
    m_ok: np.ndarray
    m_cost: np.ndarray
    m_dt_s: np.ndarray
    grade_rad: np.ndarray
    move_stages_max: int
    terminal_j: int
    lam: float
    terminal_lo_j: int

    @property
    def n_stages(self) -> int:
        return len(self.s_m) - 1

    def stage_of(self, s_m: float) -> int:
        """Index k of the stage containing ``s_m`` (the last stage for s >= L)."""
        k = int(np.searchsorted(self.s_m, s_m, side="right")) - 1
        return min(max(k, 0), self.n_stages - 1)


def kernel_params(vehicle: VehicleConfig) -> np.ndarray:
    """The vehicle as the kernels take it (``params`` of :func:`kernel.lookahead`)."""
    return np.array([
        vehicle.mass_kg, vehicle.wheel_radius_m, GRAVITY_MPS2, vehicle.rolling_coef,
        vehicle.rolling_coef_speed_spm, VehicleModel(vehicle).drag_k, vehicle.wheel_torque_max_nm,
        vehicle.power_max_w, vehicle.wheel_torque_min_nm, vehicle.accel_min_mps2, vehicle.accel_max_mps2,
    ])


def stage_boundaries(length_m: float, stop_lines_m: list[float], ds_max_m: float) -> np.ndarray:
    """Boundaries that include 0, every stop line and the road end, steps <= ds_max_m."""
    knots = [0.0, *stop_lines_m, length_m]
    out = [0.0]
    for a, b in zip(knots, knots[1:], strict=False):
        n = max(1, math.ceil((b - a) / ds_max_m - 1e-9))
        out.extend(a + (b - a) * np.arange(1, n + 1) / n)
    return np.asarray(out)


def terminal_index(v_end_mps: float, v_max_end_mps: float, dv_mps: float) -> int:
    """Index of the terminal speed on a grid ``dv_mps`` apart: ``v_end_mps`` rounded to it, no
    higher than the limit at the road end allows."""
    return min(int(round(v_end_mps / dv_mps)), int(math.floor(v_max_end_mps / dv_mps + 1e-9)))


def speed_grid_top_mps(scenario: Scenario) -> float:
    """The highest speed of the DP grid: the highest limit of the road."""
    road = scenario.road
    return max([road.speed_limit_mps, *(z.limit_mps for z in road.speed_zones)])


def speed_grid_step_mps(scenario: Scenario) -> float:
    """Step of the DP speed grid: the largest at most ``eco.dv_mps`` that puts the road's highest
    limit on the grid (0, dv, ..., v_top). A grid of exactly ``eco.dv_mps`` would top out up to
    one step below a limit that is not a multiple of it, and a plan cruising 0.1-0.2 m/s under
    the limit reaches a stop line 1-2 % later than a driver at the limit: on a long block, a
    whole cycle later when the green ends between the two (a campaign draw at 9.16 m/s missed
    a green that ACC-only took 0.9 s before its end)."""
    dv, v_top = scenario.eco.dv_mps, speed_grid_top_mps(scenario)
    return v_top / max(math.ceil(v_top / dv - 1e-9), 1)


def speed_grid_count(scenario: Scenario) -> int:
    """Number of speeds of the DP grid: 0 to the highest limit of the road,
    :func:`speed_grid_step_mps` apart."""
    return int(round(speed_grid_top_mps(scenario) / speed_grid_step_mps(scenario))) + 1


GEOMETRY_MEMO_SIZE = 4  # [-] scenarios whose lambda-free tables are remembered (LRU)
_GEOMETRY_MEMO: OrderedDict[tuple, dict] = OrderedDict()
_GEOMETRY_LOCK = threading.Lock()
STAGE_CHUNK_CELLS = 2_000_000  # [-] (stage, speed, next speed) cells of the tables computed at once


class _StageTables:
    """The one-stage transitions ``i -> j`` of stages ``k0:k1`` at once (``compute``), in
    chunks of stages that bound the temporaries (``chunks``): admissibility, the torque term of
    eq. 4, the energy-weight term, time and torque, each ``(k1 - k0, J, J)`` (the time term
    ``lambda dt^2`` is added per lambda by :func:`build_grid`).

    Every element is computed by the same floating-point operations, in the same order, as the
    scalar formulas in the module docstring applied stage by stage."""

    def __init__(self, s, v, allowed, grade_rad, veh, model, energy_weight):
        self.n = len(s) - 1
        self.n_v = len(v)
        self.ds = (s[1:] - s[:-1])[:, None, None]
        self.cos = np.array([math.cos(g) for g in grade_rad[: self.n]])[:, None, None]
        self.sin = np.array([math.sin(g) for g in grade_rad[: self.n]])[:, None, None]
        self.vi = v[None, :, None]
        self.vj = v[None, None, :]
        self.allowed = allowed
        self.t_max = model.torque_max_nm(np.maximum(v[:, None], v[None, :]))[None]
        self.veh, self.drag_k, self.energy_weight = veh, model.drag_k, energy_weight
        self._last: tuple[tuple[int, int], tuple] | None = None  # a grid of one chunk is computed once

    def chunks(self):
        step = max(1, STAGE_CHUNK_CELLS // max(self.n_v * self.n_v, 1))
        return [(k0, min(k0 + step, self.n)) for k0 in range(0, self.n, step)]

    def compute(self, k0: int, k1: int):
        if self._last is not None and self._last[0] == (k0, k1):
            return self._last[1]
        out = self._compute(k0, k1)
        self._last = ((k0, k1), out)
        return out

    def _compute(self, k0: int, k1: int):
        veh, vi, vj = self.veh, self.vi, self.vj
        ds = self.ds[k0:k1]
        a = (vj * vj - vi * vi) / (2.0 * ds)
        with np.errstate(divide="ignore"):
            dt = np.where(vi + vj > 0, 2.0 * ds / np.maximum(vi + vj, 1e-12), np.inf)
        v_mean = 0.5 * (vi + vj)
        f_res = (
            veh.mass_kg * GRAVITY_MPS2
            * (self.cos[k0:k1] * (veh.rolling_coef + veh.rolling_coef_speed_spm * v_mean) + self.sin[k0:k1])
            + self.drag_k * 0.5 * (vi * vi + vj * vj)
        )
        torque = veh.wheel_radius_m * (veh.mass_kg * a + f_res)
        ok = (
            self.allowed[k0:k1][:, :, None]
            & self.allowed[k0 + 1:k1 + 1][:, None, :]
            & np.isfinite(dt)
            & (a <= veh.accel_max_mps2 + 1e-9)
            & (a >= veh.accel_min_mps2 - 1e-9)
            & (torque <= self.t_max + 1e-6)
            & (torque >= veh.wheel_torque_min_nm - 1e-6)
        )
        torque_part = (torque / NM_PER_KNM) ** 2 * ds * ds  # eq. 4's torque term; its time term is per lambda
        energy_part = self.energy_weight * np.maximum(torque, 0.0) / veh.wheel_radius_m * ds / J_PER_KJ
        return ok, torque_part, energy_part, dt, torque


TERMINALS = ("exact", "relaxed")  # the plan ends at the terminal speed / at most at it


def _geometry_key(scenario: Scenario, terminal: str) -> tuple:
    """What the lambda-free tables depend on (and nothing else)."""
    eco = scenario.eco
    return (scenario.road, scenario.vehicle, tuple(sg.position_m for sg in scenario.signals), eco.ds_m,
            eco.dv_mps, eco.min_speed_mps, eco.energy_weight, scenario.final_speed_mps, terminal)


def _stage_geometry(scenario: Scenario, terminal: str = "exact") -> dict:
    """The lambda-free part of the grid, remembered for the last ``GEOMETRY_MEMO_SIZE``
    scenarios: a planner, the fastest pass of its time budget and their coarse pre-solves
    differ only in lambda (or in the speed step), and every trip of a campaign on one corridor
    builds the same stages."""
    key = _geometry_key(scenario, terminal)
    with _GEOMETRY_LOCK:
        hit = _GEOMETRY_MEMO.get(key)
        if hit is not None:
            _GEOMETRY_MEMO.move_to_end(key)
            return hit
    geo = _build_geometry(scenario, terminal)
    with _GEOMETRY_LOCK:
        _GEOMETRY_MEMO[key] = geo
        while len(_GEOMETRY_MEMO) > GEOMETRY_MEMO_SIZE:
            _GEOMETRY_MEMO.popitem(last=False)
    return geo


def _build_geometry(scenario: Scenario, terminal: str = "exact") -> dict:
    eco, veh, road = scenario.eco, scenario.vehicle, scenario.road
    model = VehicleModel(veh)
    s = stage_boundaries(road.length_m, [sg.position_m for sg in scenario.signals], eco.ds_m)
    n = len(s) - 1
    n_v = speed_grid_count(scenario)
    dv = speed_grid_step_mps(scenario)
    v = np.arange(n_v) * dv

    signal_at = np.full(n + 1, -1, dtype=np.int64)
    for idx, sg in enumerate(scenario.signals):
        signal_at[int(np.argmin(np.abs(s - sg.position_m)))] = idx

    eps_m = 1e-6
    v_max = np.array(
        [min(road.speed_limit_at(max(x - eps_m, 0.0)), road.speed_limit_at(min(x + eps_m, road.length_m))) for x in s]
    )
    terminal_j = terminal_index(scenario.final_speed_mps, float(v_max[-1]), dv)

    # admissibility of a speed at boundary k (k >= 1): v_min <= v <= v_max(k)
    allowed = (v[None, :] >= eco.min_speed_mps - SPEED_EPS) & (v[None, :] <= v_max[:, None] + SPEED_EPS)
    allowed[0, :] = v <= v_max[0] + SPEED_EPS  # the start may be at rest
    allowed[-1, :] = False
    allowed[-1, terminal_j] = True
    terminal_lo_j = terminal_j
    if terminal == "relaxed":  # any speed from v_min up to the terminal speed may end the plan
        ends = np.flatnonzero((v >= eco.min_speed_mps - SPEED_EPS) & (np.arange(n_v) <= terminal_j))
        if len(ends):
            terminal_lo_j = int(ends[0])
            allowed[-1, terminal_lo_j:terminal_j + 1] = True

    grade_rad = np.array([road.grade_rad_at(0.5 * (s[k] + s[k + 1])) for k in range(n)] + [0.0])
    tables = _StageTables(s, v, allowed, grade_rad, veh, model, eco.energy_weight)
    lo = np.zeros((n, n_v), dtype=np.int64)
    hi = np.full((n, n_v), -1, dtype=np.int64)
    for k0, k1 in tables.chunks():  # pass 1: the admissible interval of next speeds of each row
        ok = tables.compute(k0, k1)[0]
        rows = ok.any(axis=2)
        first = ok.argmax(axis=2)
        last = n_v - 1 - ok[:, :, ::-1].argmax(axis=2)
        lo[k0:k1] = np.where(rows, first, 0)
        hi[k0:k1] = np.where(rows, last, -1)
        # the admissible set of next speeds is an interval in j (a, T monotone in v_j)
    width = max(1, int((hi - lo).max()) + 1)
    torque_t = np.full((n, n_v, width), np.inf, dtype=np.float64)
    energy_t = np.full((n, n_v, width), np.inf, dtype=np.float64)
    dt_t = np.full((n, n_v, width), np.inf, dtype=np.float64)
    trq_t = np.zeros((n, n_v, width), dtype=np.float64)
    offsets = np.arange(width)
    for k0, k1 in tables.chunks():  # pass 2: the transitions i -> j_lo + w, compacted
        ok, torque_part, energy_part, dt, torque = tables.compute(k0, k1)
        js = lo[k0:k1, :, None] + offsets[None, None, :]
        jc = np.minimum(js, n_v - 1)
        good = (js <= hi[k0:k1, :, None]) & np.take_along_axis(ok, jc, axis=2)
        torque_t[k0:k1] = np.where(good, np.take_along_axis(torque_part, jc, axis=2), np.inf)
        energy_t[k0:k1] = np.where(good, np.take_along_axis(energy_part, jc, axis=2), np.inf)
        dt_t[k0:k1] = np.where(good, np.take_along_axis(dt, jc, axis=2), np.inf)
        trq_t[k0:k1] = np.where(good, np.take_along_axis(torque, jc, axis=2), 0.0)
    return {"s": s, "v": v, "signal_at": signal_at, "v_max": v_max, "terminal_j": terminal_j,
            "terminal_lo_j": terminal_lo_j, "allowed": allowed,
            "grade_rad": grade_rad, "lo": lo, "hi": hi, "torque_cost": torque_t, "energy_cost": energy_t,
            "dt": dt_t, "torque": trq_t, "good": np.isfinite(dt_t)}


def build_grid(scenario: Scenario, lam: float | None = None, terminal: str = "exact") -> StageGrid:
    """Transition tables of the DP for ``scenario`` (``lam`` overrides ``eco.lambda``;
    ``terminal``: one of :data:`TERMINALS`)."""
    eco, veh = scenario.eco, scenario.vehicle
    lam = eco.lam if lam is None else lam
    geo = _stage_geometry(scenario, terminal)
    # copies: the grid's arrays are its own (the remembered tables are only read here)
    s, v, signal_at, v_max, allowed, grade_rad = (geo[k].copy() for k in ("s", "v", "signal_at", "v_max", "allowed",
                                                                          "grade_rad"))
    terminal_j = geo["terminal_j"]
    n, n_v = len(s) - 1, len(v)
    lo, hi = geo["lo"].copy(), geo["hi"].copy()
    dt_t, trq_t, good = geo["dt"].copy(), geo["torque"].copy(), geo["good"]
    cost_t = np.full(dt_t.shape, np.inf)
    d = dt_t[good]
    cost_t[good] = geo["torque_cost"][good] + lam * d * d
    cost_t[good] = cost_t[good] + geo["energy_cost"][good]
    n_multi = eco.move_stages_max - 1
    m_ok = np.zeros((n, n_v, n_multi, 2), dtype=np.bool_)
    m_cost = np.full((n, n_v, n_multi, 2), np.inf)
    m_dt = np.full((n, n_v, n_multi, 2), np.inf)
    finite = np.isfinite(dt_t) & np.isfinite(cost_t)
    if n_multi > 0 and finite.any():
        params = kernel_params(veh)
        dt_cap = float(dt_t[finite].max())  # the slowest one-stage move bounds a row's time shift
        kernel.multi_stage_tables(s, v, allowed, v_max, signal_at, params, grade_rad, float(lam),
                                  eco.move_stages_max, dt_cap, eco.min_speed_mps, eco.energy_weight / J_PER_KJ,
                                  m_ok, m_cost, m_dt)
    return StageGrid(
        s_m=s, v_mps=v, signal_at=signal_at, v_max_mps=v_max, j_lo=lo, j_hi=hi,
        cost=cost_t, dt_s=dt_t, torque_nm=trq_t, m_ok=m_ok, m_cost=m_cost, m_dt_s=m_dt, grade_rad=grade_rad,
        move_stages_max=int(eco.move_stages_max), terminal_j=terminal_j, lam=float(lam),
        terminal_lo_j=int(geo["terminal_lo_j"]),
    )
