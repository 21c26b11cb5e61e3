"""The clairvoyant energy bound: the least positive wheel energy of any trip over the road.

An oracle for the planner, written independently of it (it imports nothing of
:mod:`ecoacc.planning.grid`, ``kernel`` or ``dp``). With perfect knowledge of the signals and
no traffic, it solves

    E*(T) = min  sum_k max(F_k, 0) ds_k                               (positive wheel work)

over speed profiles from s = 0 at rest at t = 0 to the road end at ``scenario.final_speed_mps``,
arriving by T, crossing every stop line at a time its signal is not red (green and yellow are
both legal; exact programs, free flow, no queue delay), with ``accel_min <= a <= accel_max``,
``T_w^min <= F R_w <= T_w^max(v)`` (torque and power limit, paper eq. 1-2 and 6-8) and
``v <= `` the speed limit of every position.

Physics (the simulator's energy account: it integrates max(wheel power, 0) every step)
    The road is cut at every stop line and speed-limit change, then into equal space stages of
    at most ``ds_m``. The speed at each boundary a trip lands on is on a grid of step ``dv_mps``
    (plus the terminal speed and the speed limits, so that both are exact). A move has constant
    acceleration, over one stage to any grid speed, or over 2 to ``MOVE_STAGES_MAX`` stages to
    the next grid speed down or up (so that gentle accelerations and coasting, a few
    hundredths of m/s^2, are on the grid: one stage of 10 m at 0.2 m/s steps cannot do less
    than ``v dv / ds`` ~ 0.15-0.3 m/s^2); a move never passes through a stop line. Per stage
    passed (paper eq. 1-2; ``v_i, v_j`` the speeds at its ends):

        a  = (v_j^2 - v_i^2) / (2 ds),     dt = 2 ds / (v_i + v_j),
        F  = m a + F_res,                  F_res = exact space average over the stage of
                                           VehicleModel.resistance_force_n(v, grade(s_mid)),

    i.e. rolling at the space-mean speed ``2/3 (v_i^2 + v_i v_j + v_j^2) / (v_i + v_j)`` and
    aero at the space mean of v^2, ``(v_i^2 + v_j^2) / 2``; the grade is that of the stage
    midpoint. The stage's energy is ``max(F, 0) ds``; by convexity of max(., 0) it is never
    above the exact positive work of the same constant-acceleration stage, so the figure errs
    on the low side (equal wherever F keeps its sign within a stage). The torque and power
    limits (eq. 6-8) are checked on every stage, the power limit at its highest speed.

    Speeds after the start are at least the grid step ``dv_mps``: a car with perfect knowledge
    never needs to stop in free flow (it can always arrive later by going slower), so the
    bound leaves stopping out, which keeps every stage time finite.

Method: label setting over space stages with time buckets
    A label is a partial trip ending at boundary k with grid speed j: its exact arrival time
    and its energy. Each (k, j, bucket of width ``dt_s``) keeps the label of least energy (ties:
    the earlier) with its exact time, and where a run of occupied buckets starts also the
    earliest label (else the early end of every front, the fastest trips, would erode by up to
    a bucket per stage). Stop lines are checked against the exact time before a label enters
    its bucket (red is ``[onset, end)``, as ``SignalTimeline.phase_at`` reads it), so no red
    crossing is ever accepted. Labels dominated in time and energy at the same (k, j) are
    dropped only beyond the last stop line: before it, arriving earlier can hit a red that the
    later label avoids, so that dominance would not be exact. The labels at the road end at
    the terminal speed are the whole Pareto front E*(T), monotone non-increasing in T, in one
    pass. The only approximation besides the speed and space grid is the bucket (a label can
    be displaced by less than ``dt_s`` per stage), which vanishes as ``dt_s -> 0``.

    Pruning (exact): a first pass with buckets ``LEVEL_FACTORS[0]`` times wider finds known
    trips K; the second drops a label whose every continuation is matched by a known trip
    arriving no later with no more energy, by the lower bounds of :func:`_prune_table` (the
    kinetic, rolling and grade work still to do, the aero work ``k L_rem^3 / tau^2`` of the
    remaining time tau, and the earliest arrival at ``v_top`` with waits at reds). The curve is
    the Pareto front of both passes. Optimal trips are rebuilt on request by running the pass
    that found them again with back-pointers (the same labels, so the same figures).

Size: over 600 lines, kept in one module on purpose: the oracle shares no code with the
planner it checks (its own tables, kernels and results), and splitting it would only spread
one algorithm over several files.

Energies are in kWh; ``energy_kwh_at_equal_final_speed`` adds ``m/2 (v_limit_end^2 -
v_final^2)^+`` as :mod:`ecoacc.sim.summary` does, so the bound compares with the simulator's
``wheel_energy_kwh_at_equal_final_speed``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ecoacc.config.scenario import Scenario
from ecoacc.errors import ConfigError
from ecoacc.models.signals import SignalTimeline
from ecoacc.models.vehicle import VehicleModel
from ecoacc.units import J_PER_KWH

SPEED_TOL_MPS = 1e-9  # [m/s] tolerance of speed-limit comparisons and of merging grid speeds
ACCEL_TOL_MPS2 = 1e-9  # [m/s^2] tolerance of the acceleration bounds
TORQUE_TOL_NM = 1e-6  # [N m] tolerance of the torque bounds
HORIZON_MARGIN_S = 10.0  # [s] labels are kept up to max(eco.max_travel_time_s, T) + this
BUCKET_SLACK = 2  # [buckets] slack on the bucket ranges derived from time bounds (float safety)
PRUNE_TOL_J = 1e-6  # [J] a label is pruned only if it is worse than the known trips by more than this
LEVEL_FACTORS = (16.0, 1.0)  # [-] bucket widths of the passes in grid.dt_s: a coarse one prunes the fine one
MOVE_STAGES_MAX = 4  # [stages] longest constant-acceleration move (to the next grid speed down or up)
GIB = 2**30  # [bytes]


@dataclass(frozen=True)
class BoundGrid:
    """Discretisation of the bound.

    Attributes
    ----------
    ds_m : float
        Largest space stage [m] (stages also break at every stop line and limit change).
    dv_mps : float
        Speed grid step [m/s]; also the lowest speed after the start.
    dt_s : float
        Width of the time buckets of the labels [s].
    """

    ds_m: float = 10.0
    dv_mps: float = 0.2
    dt_s: float = 0.25

    def __post_init__(self) -> None:
        for name, hi, unit in (("ds_m", 100.0, "m"), ("dv_mps", 5.0, "m/s"), ("dt_s", 10.0, "s")):
            x = getattr(self, name)
            ok = isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) and 0.0 < x <= hi
            if not ok:
                raise ConfigError(name, x, f"a number in (0, {hi:g}] [{unit}]")

    def describe(self) -> str:
        return f"ds {self.ds_m:g} m, dv {self.dv_mps:g} m/s, dt {self.dt_s:g} s"


FINE_GRID = BoundGrid(ds_m=5.0, dv_mps=0.1, dt_s=0.125)  # arcadia in ~20 s on one core (coarse: ~3 s)
DEFAULT_GRIDS = (BoundGrid(), FINE_GRID)


@dataclass(frozen=True)
class BoundTrajectory:
    """An optimal trip at the stage boundaries (exact times, the energy summed along it)."""

    s_m: np.ndarray
    t_s: np.ndarray
    v_mps: np.ndarray
    energy_kwh: float

    @property
    def arrival_s(self) -> float:
        return float(self.t_s[-1])


@dataclass(frozen=True)
class _Problem:
    """The discretised problem: stage tables, stop lines and the bounds used for pruning."""

    s_m: np.ndarray  # (N+1,) boundaries
    v_mps: np.ndarray  # (J,) speed grid
    j_start: int
    j_end: int
    j_lo: np.ndarray  # (N, J) first next-speed index of each row
    j_hi: np.ndarray  # (N, J) last one (j_hi < j_lo: none)
    dt_tab: np.ndarray  # (N, J, W) stage time [s], inf where not admissible
    e_tab: np.ndarray  # (N, J, W) stage energy [J]
    mdt: np.ndarray  # (N, M-1, J, 2) time of the moves over m = 2..M stages to speed j -/+ 1 [s]
    me: np.ndarray  # (N, M-1, J, 2) their energy [J]
    t_rem_min: np.ndarray  # (N+1,) lower bound of the time from boundary k to the end [s]
    e_rem_c: np.ndarray  # (N+1, J) kinetic + rolling/grade part of the remaining-energy bound [J]
    aero_a: np.ndarray  # (N+1,) aero part: remaining aero work >= aero_a[k] / tau^2 [J s^2]
    red_ptr: np.ndarray  # (N+2,) red intervals of boundary k: red_ptr[k]:red_ptr[k+1]
    red_on: np.ndarray
    red_off: np.ndarray
    dominate: np.ndarray  # (N+1,) bool: dominance is exact at boundary k (no stop line ahead)
    horizon_s: float


@dataclass(frozen=True)
class _Rows:
    """The time buckets of one pass: boundary k's row covers buckets blo[k] .. blo[k] + width[k]."""

    h: float  # bucket width [s]
    blo: np.ndarray
    width: np.ndarray
    t_cut: np.ndarray  # (N+1,) latest useful time at boundary k [s]


def _rows(p: _Problem, h: float) -> _Rows:
    t_cut = p.horizon_s - p.t_rem_min + 1e-9
    v_top = float(p.v_mps[-1])
    blo = np.maximum(np.floor(p.s_m / v_top / h).astype(np.int64) - BUCKET_SLACK, 0)
    blo[0] = 0
    width = np.floor(t_cut / h).astype(np.int64) - blo + BUCKET_SLACK
    width[0] = 1  # only the start label, t = 0
    return _Rows(h=float(h), blo=blo, width=width, t_cut=t_cut)


def _stage_boundaries(length_m: float, knots_m: Sequence[float], ds_max_m: float) -> np.ndarray:
    """0, every knot (stop line, limit change) and the road end, equal steps <= ds_max_m between."""
    pts = sorted({0.0, length_m, *(x for x in knots_m if 0.0 < x < length_m)})
    out = [0.0]
    for a, b in zip(pts, pts[1:], strict=False):
        n = max(1, math.ceil((b - a) / ds_max_m - 1e-9))
        out.extend(a + (b - a) * np.arange(1, n) / n)
        out.append(b)  # the knot itself, exactly
    return np.asarray(out)


def _speed_grid(dv: float, v_top: float, extra: Sequence[float]) -> np.ndarray:
    """0, dv, 2 dv, ... up to v_top, plus the ``extra`` speeds (terminal speed, limits)."""
    base = np.arange(int(math.floor(v_top / dv + 1e-9)) + 1) * dv
    v = np.sort(np.concatenate([base, np.asarray(extra, dtype=float)]))
    keep = np.concatenate([[True], np.diff(v) > SPEED_TOL_MPS])
    return v[keep]


def _check_red_windows(scenario: Scenario, red_windows, horizon_s: float) -> list[np.ndarray]:
    if red_windows is None:
        return [SignalTimeline(sg).red_windows(0.0, horizon_s) for sg in scenario.signals]
    if len(red_windows) != len(scenario.signals):
        raise ConfigError("red_windows", f"{len(red_windows)} arrays",
                          f"one (n, 2) array of red intervals per signal ({len(scenario.signals)})")
    out = []
    for i, w in enumerate(red_windows):
        arr = np.asarray(w, dtype=float).reshape(-1, 2) if np.size(w) else np.zeros((0, 2))
        if np.isnan(arr).any() or (arr[:, 1] <= arr[:, 0]).any() or np.isinf(arr[:, 0]).any():
            raise ConfigError(f"red_windows[{i}]", arr.tolist(), "[onset, end) intervals [s], onset finite < end")
        out.append(arr[np.argsort(arr[:, 0], kind="stable")])  # the kernel walks them by onset
    return out


def _move_tables(model: VehicleModel, road, s: np.ndarray, k: int, m: int, vi, vj):
    """Constant acceleration from ``vi`` at boundary k to ``vj`` at boundary k+m (arrays that
    broadcast): admissible (acceleration, torque and power limits), time [s], positive work [J].

    Each stage passed is accounted with its own grade and exact space-mean resistance (see the
    module docstring), so a move over m stages costs what its m stages would at those speeds.
    """
    veh = model.config
    dist = s[k + m] - s[k]
    a = (vj * vj - vi * vi) / (2.0 * dist)
    ok = (a <= veh.accel_max_mps2 + ACCEL_TOL_MPS2) & (a >= veh.accel_min_mps2 - ACCEL_TOL_MPS2)
    energy = np.zeros(np.broadcast(vi, vj).shape)
    for q in range(k, k + m):
        u0 = np.sqrt(np.maximum(vi * vi + 2.0 * a * (s[q] - s[k]), 0.0))
        u1 = np.sqrt(np.maximum(vi * vi + 2.0 * a * (s[q + 1] - s[k]), 0.0))
        u_sum = np.where(u0 + u1 > 0.0, u0 + u1, 1.0)
        v_bar = (2.0 / 3.0) * (u0 * u0 + u0 * u1 + u1 * u1) / u_sum  # space mean of v
        v2_mean = 0.5 * (u0 * u0 + u1 * u1)  # space mean of v^2
        grade = road.grade_rad_at(0.5 * (s[q] + s[q + 1]))
        force = veh.mass_kg * a + model.resistance_force_n(v_bar, grade) + model.drag_k * (v2_mean - v_bar * v_bar)
        torque = force * veh.wheel_radius_m
        ok &= (torque <= model.torque_max_nm(np.maximum(u0, u1)) + TORQUE_TOL_NM)
        ok &= (torque >= veh.wheel_torque_min_nm - TORQUE_TOL_NM)
        energy = energy + np.maximum(force, 0.0) * (s[q + 1] - s[q])
    with np.errstate(divide="ignore"):
        dt = np.where(vi + vj > 0.0, 2.0 * dist / np.maximum(vi + vj, 1e-300), np.inf)
    return ok & np.isfinite(dt), dt, energy


def _build_problem(scenario: Scenario, grid: BoundGrid, red_windows, horizon_s: float) -> _Problem:
    """Stage tables of the bound (see the module docstring for the physics)."""
    road, veh = scenario.road, scenario.vehicle
    model = VehicleModel(veh)
    length = road.length_m
    stop_lines = [sg.position_m for sg in scenario.signals]
    s = _stage_boundaries(length, [*stop_lines, *road.speed_limit_changes()], grid.ds_m)
    n = len(s) - 1
    limits = [road.speed_limit_mps, *(z.limit_mps for z in road.speed_zones)]
    v_end = scenario.final_speed_mps
    v = _speed_grid(grid.dv_mps, max(limits), [v_end, *limits])
    n_v = len(v)
    j_end = int(np.argmin(np.abs(v - v_end)))
    line_at = {int(np.argmin(np.abs(s - x))): i for i, x in enumerate(stop_lines)}

    eps_m = 1e-6
    v_max = np.array([min(road.speed_limit_at(max(x - eps_m, 0.0)), road.speed_limit_at(min(x + eps_m, length)))
                      for x in s])
    allowed = (v[None, :] >= grid.dv_mps - SPEED_TOL_MPS) & (v[None, :] <= v_max[:, None] + SPEED_TOL_MPS)
    allowed[0, :] = False
    allowed[0, 0] = True  # the start, at rest
    allowed[-1, :] = False
    allowed[-1, j_end] = True

    # moves over one stage to any grid speed within the acceleration bounds: tables (N, J, W),
    # entry w is the move i -> j_lo[k, i] + w (inf where not admissible)
    bands = []
    for k in range(n):
        ds = s[k + 1] - s[k]
        lo = np.searchsorted(v, np.sqrt(np.maximum(v * v + 2.0 * ds * veh.accel_min_mps2, 0.0)) - SPEED_TOL_MPS)
        hi = np.searchsorted(v, np.sqrt(v * v + 2.0 * ds * veh.accel_max_mps2) + SPEED_TOL_MPS, side="right") - 1
        js = lo[:, None] + np.arange(int((hi - lo).max()) + 1)[None, :]
        inside = js <= hi[:, None]
        js = np.minimum(js, n_v - 1)
        ok, dt, e = _move_tables(model, road, s, k, 1, v[:, None], v[js])
        ok &= inside & allowed[k][:, None] & allowed[k + 1][js]
        bands.append((lo, ok, dt, e))
    w = max(1, max(ok.any(axis=0).nonzero()[0].max(initial=0) + 1 for _, ok, _, _ in bands))
    j_lo = np.zeros((n, n_v), dtype=np.int64)
    j_hi = np.full((n, n_v), -1, dtype=np.int64)
    dt_tab = np.full((n, n_v, w), np.inf)
    e_tab = np.zeros((n, n_v, w))
    for k, (lo, ok, dt, e) in enumerate(bands):
        ok = ok[:, :w]
        any_ok = ok.any(axis=1)
        j_lo[k] = lo
        j_hi[k] = np.where(any_ok, lo + ok.shape[1] - 1 - ok[:, ::-1].argmax(axis=1), -1)
        dt_tab[k, :, :ok.shape[1]] = np.where(ok, dt[:, :w], np.inf)
        e_tab[k, :, :ok.shape[1]] = np.where(ok, e[:, :w], 0.0)

    # moves over 2..MOVE_STAGES_MAX stages to the next grid speed down or up (gentle accelerations,
    # coasting), never through a stop line; (N, M-1, J, 2), index 0 down, 1 up
    n_multi = MOVE_STAGES_MAX - 1
    mdt = np.full((n, n_multi, n_v, 2), np.inf)
    me = np.zeros((n, n_multi, n_v, 2))
    i_all = np.arange(n_v)
    for k in range(n):
        for m in range(2, MOVE_STAGES_MAX + 1):
            if k + m > n or (k + m - 1) in line_at:
                break
            v_lim = v_max[k:k + m + 1].min()
            for d, step in enumerate((-1, 1)):
                j_all = np.clip(i_all + step, 0, n_v - 1)
                ok, dt, e = _move_tables(model, road, s, k, m, v[i_all], v[j_all])
                ok &= (i_all + step >= 0) & (i_all + step < n_v) & allowed[k] & allowed[k + m][j_all]
                ok &= np.maximum(v[i_all], v[j_all]) <= v_lim + SPEED_TOL_MPS
                mdt[k, m - 2, :, d] = np.where(ok, dt, np.inf)
                me[k, m - 2, :, d] = np.where(ok, e, 0.0)

    v_top = float(v[-1])
    t_rem_min = (length - s) / v_top
    # remaining energy >= sum F ds = m/2 (v_end^2 - v_j^2) + rolling/grade work + aero work, and the
    # aero work k sum ds^3/dt^2 >= k (L - s)^3 / tau^2 (Hoelder) within a remaining time tau
    mid = 0.5 * (s[1:] + s[:-1])
    w_rg = np.array([float(model.resistance_force_n(0.0, road.grade_rad_at(x))) for x in mid]) * np.diff(s)
    w_rg_rem = np.concatenate([np.cumsum(w_rg[::-1])[::-1], [0.0]])
    e_rem_c = 0.5 * veh.mass_kg * (v_end**2 - v[None, :] ** 2) + w_rg_rem[:, None]
    aero_a = model.drag_k * (length - s) ** 3
    reds = _check_red_windows(scenario, red_windows, horizon_s)
    red_ptr = np.zeros(n + 2, dtype=np.int64)
    on, off = [], []
    for k in range(n + 1):
        if k in line_at:
            r = reds[line_at[k]]
            on.extend(r[:, 0])  # red over [onset, end), as SignalTimeline.phase_at reads it
            off.extend(r[:, 1])
        red_ptr[k + 1] = len(on)
    last_line = max(line_at) if line_at else -1
    return _Problem(
        s_m=s, v_mps=v, j_start=0, j_end=j_end, j_lo=j_lo, j_hi=j_hi, dt_tab=dt_tab, e_tab=e_tab, mdt=mdt, me=me,
        t_rem_min=t_rem_min, e_rem_c=e_rem_c, aero_a=aero_a, red_ptr=red_ptr,
        red_on=np.asarray(on, dtype=float), red_off=np.asarray(off, dtype=float),
        dominate=np.arange(n + 1) >= last_line, horizon_s=float(horizon_s),
    )


@njit(cache=True, nogil=True)
def _relax(lab_t, lab_e, lab_p, n_lab, d, de, tag, j, cut, r0, r1, red_on, red_off, inv_h, b1, w1,
           te, tt, tp, tlo, thi):
    """Push the ``n_lab`` labels (in time order) along one move of time d, energy de, into
    speed j of the target row (te, tt, tp: (J, W, 2)); the two slots of each bucket are the
    least energy (ties: the earlier) and the earliest (ties: the cheaper)."""
    r = r0  # the labels come in time order: the red intervals are walked once
    b_min = w1
    b_max = -1
    for q in range(n_lab):
        tn = lab_t[q] + d
        if tn > cut:
            break  # later labels are later still
        while r < r1 and red_off[r] <= tn:
            r += 1
        if r < r1 and red_on[r] <= tn:
            continue  # red at the stop line
        bn = int(tn * inv_h) - b1
        if bn < 0 or bn >= w1:
            continue  # (outside the time bounds of the row: cannot happen)
        en = lab_e[q] + de
        old = te[j, bn, 0]
        if en < old or (en == old and tn < tt[j, bn, 0]):
            te[j, bn, 0] = en
            tt[j, bn, 0] = tn
            tp[j, bn, 0] = lab_p[q] + tag
        old = tt[j, bn, 1]
        if tn < old or (tn == old and en < te[j, bn, 1]):
            te[j, bn, 1] = en
            tt[j, bn, 1] = tn
            tp[j, bn, 1] = lab_p[q] + tag
        b_min = min(b_min, bn)
        b_max = max(b_max, bn)
    if b_max >= 0:
        tlo[j] = min(tlo[j], b_min)
        thi[j] = max(thi[j], b_max + 1)


@njit(cache=True, nogil=True)
def _label_pass(j_start, j_end, h, j_lo, j_hi, dt_tab, e_tab, mdt, me, t_cut, blo, width, red_ptr, red_on,
                red_off, dominate, e_rem_c, prune_m, keep_w, back_off, back):
    """The forward label pass; returns the energies and exact times of the end row, (W, 2).

    Rows of the boundaries k .. k + M (moves span up to M stages) live in a ring. Slot 1 of a
    bucket is kept only where a run of occupied buckets starts: it keeps the early end of every
    front (the fastest trips) from eroding by up to a bucket per stage. Boundary k+1 is complete
    once stage k is done: its labels are dropped when dominated (``dominate[k+1]``) or when
    ``e + e_rem_c[k+1, j] >= prune_m[k+1, b]`` (:func:`_prune_table`), and its back-pointers
    ``back[back_off[k] + (j keep_w[k] + b) 2 + slot] = ((i width[k-m] + b') 2 + slot') M + m-1``
    are written in its first ``keep_w[k]`` buckets.
    """
    n = j_lo.shape[0]
    n_v = j_lo.shape[1]
    n_moves = mdt.shape[1] + 1
    n_ring = n_moves + 1
    w_max = 1
    for k in range(n + 1):
        w_max = max(w_max, width[k])
    ring_e = np.full((n_ring, n_v, w_max, 2), np.inf)
    ring_t = np.full((n_ring, n_v, w_max, 2), np.inf)
    ring_p = np.full((n_ring, n_v, w_max, 2), -1, dtype=np.int64)
    ring_lo = np.full((n_ring, n_v), w_max, dtype=np.int64)  # occupied buckets of each row: [lo, hi)
    ring_hi = np.zeros((n_ring, n_v), dtype=np.int64)
    lab_t = np.zeros(2 * w_max)
    lab_e = np.zeros(2 * w_max)
    lab_p = np.zeros(2 * w_max, dtype=np.int64)
    ring_e[0, j_start, 0, 0] = 0.0
    ring_t[0, j_start, 0, 0] = 0.0
    ring_lo[0, j_start] = 0
    ring_hi[0, j_start] = 1
    for k in range(n):
        src = k % n_ring
        w0 = width[k]
        ce, ct = ring_e[src], ring_t[src]
        for i in range(n_v):
            n_lab = 0  # the labels of row i, in time order (slot 1 before slot 0 in a bucket)
            for b in range(ring_lo[src, i], ring_hi[src, i]):
                for slot in (1, 0):
                    if ce[i, b, slot] != np.inf:
                        lab_t[n_lab] = ct[i, b, slot]
                        lab_e[n_lab] = ce[i, b, slot]
                        lab_p[n_lab] = ((i * w0 + b) * 2 + slot) * n_moves
                        n_lab += 1
            if n_lab == 0:
                continue
            tgt = (k + 1) % n_ring
            for j in range(j_lo[k, i], j_hi[k, i] + 1):
                d = dt_tab[k, i, j - j_lo[k, i]]
                if d != np.inf:
                    _relax(lab_t, lab_e, lab_p, n_lab, d, e_tab[k, i, j - j_lo[k, i]], 0, j, t_cut[k + 1],
                           red_ptr[k + 1], red_ptr[k + 2], red_on, red_off, 1.0 / h, blo[k + 1], width[k + 1],
                           ring_e[tgt], ring_t[tgt], ring_p[tgt], ring_lo[tgt], ring_hi[tgt])
            for mm in range(n_moves - 1):
                kt = k + mm + 2
                if kt > n:
                    break
                tgt = kt % n_ring
                for dd in range(2):
                    d = mdt[k, mm, i, dd]
                    if d != np.inf:
                        _relax(lab_t, lab_e, lab_p, n_lab, d, me[k, mm, i, dd], mm + 1, i + 2 * dd - 1, t_cut[kt],
                               red_ptr[kt], red_ptr[kt + 1], red_on, red_off, 1.0 / h, blo[kt], width[kt],
                               ring_e[tgt], ring_t[tgt], ring_p[tgt], ring_lo[tgt], ring_hi[tgt])
        for i in range(n_v):  # the source row is reused for boundary k + n_ring
            for b in range(ring_lo[src, i], ring_hi[src, i]):
                for slot in range(2):
                    ce[i, b, slot] = np.inf
                    ct[i, b, slot] = np.inf
            ring_lo[src, i] = w_max
            ring_hi[src, i] = 0
        kb = k + 1
        r = kb % n_ring
        fe, ft, fp = ring_e[r], ring_t[r], ring_p[r]
        kw = keep_w[kb]
        base = back_off[kb]
        for j in range(n_v):
            best = np.inf
            prev_full = False
            for b in range(ring_lo[r, j], ring_hi[r, j]):
                if fe[j, b, 0] == np.inf:
                    prev_full = False
                    continue
                if prev_full or ft[j, b, 1] >= ft[j, b, 0]:
                    fe[j, b, 1] = np.inf  # slot 1 only where a run of buckets starts
                prev_full = True
                for slot in (1, 0):  # in time order
                    e = fe[j, b, slot]
                    if e == np.inf:
                        continue
                    if dominate[kb] and e >= best:
                        fe[j, b, slot] = np.inf
                        continue
                    best = min(best, e)
                    if e + e_rem_c[kb, j] >= prune_m[kb, b]:
                        fe[j, b, slot] = np.inf
                        continue
                    if b < kw:
                        back[base + (j * kw + b) * 2 + slot] = fp[j, b, slot]
    r = n % n_ring
    return ring_e[r, j_end, :width[n]].copy(), ring_t[r, j_end, :width[n]].copy()


@njit(cache=True, nogil=True)
def _earliest_end(k, t, s_m, v_top, red_ptr, red_on, red_off):
    """A lower bound of the arrival at the road end from boundary k at time t: at v_top all the
    way, crossing each stop line at the first time not red (waiting counts as allowed)."""
    n = len(s_m) - 1
    for q in range(k + 1, n + 1):
        if red_ptr[q + 1] == red_ptr[q]:
            continue
        t = t + (s_m[q] - s_m[k]) / v_top
        k = q
        moved = True
        while moved:  # the first time >= t outside every red interval of the line
            moved = False
            for r in range(red_ptr[q], red_ptr[q + 1]):
                if red_on[r] <= t < red_off[r]:
                    t = red_off[r]
                    moved = True
    return t + (s_m[n] - s_m[k]) / v_top


@njit(cache=True, nogil=True)
def _prune_table(blo, width, h, s_m, v_top, red_ptr, red_on, red_off, aero_a, horizon_s, inc_t, inc_e, out):
    """``out[k, b] = sup over T in [T_lb(k, t_b), H] of K(T) - aero_a[k] / (T - t_b)^2``.

    ``K(T)`` is the least energy of the known trips (``inc_t`` increasing, ``inc_e`` decreasing)
    arriving by T (inf before the first); ``t_b`` the start of bucket b of boundary k and
    ``T_lb`` the :func:`_earliest_end` from there. A label at (k, j, t >= t_b, e) can only
    become trips of energy ``>= e + e_rem_c[k, j] + aero_a[k] / (T - t)^2`` arriving at
    ``T >= T_lb(k, t)``; if ``e + e_rem_c >= out[k, b]``, a known trip arrives by every such T
    with no more energy, and the label is of no use to E*(T).
    """
    m = len(inc_t)
    for k in range(len(blo)):
        for b in range(width[k]):
            t_b = (blo[k] + b) * h
            if m == 0:
                out[k, b] = np.inf
                continue
            t0 = _earliest_end(k, t_b, s_m, v_top, red_ptr, red_on, red_off)
            if t0 > horizon_s:
                out[k, b] = -np.inf  # no trip from here arrives within the horizon
                continue
            if t0 < inc_t[0]:
                out[k, b] = np.inf
                continue
            i = np.searchsorted(inc_t, t0, side="right") - 1
            best = -np.inf
            while i < m and inc_t[i] <= horizon_s:
                if inc_e[i] <= best:
                    break  # the energies decrease and the aero term is <= 0: no later step beats best
                right = horizon_s if i == m - 1 else min(inc_t[i + 1], horizon_s)
                x = right - t_b
                val = inc_e[i] - aero_a[k] / (x * x) if aero_a[k] > 0.0 and x > 0.0 else inc_e[i]
                best = max(best, val)
                i += 1
            out[k, b] = best


def _pass(p: _Problem, rows: _Rows, prune_m: np.ndarray, keep_w: np.ndarray | None = None):
    """One label pass; the end row's labels in time order (energies [J], times [s]) and the
    back-pointers (when ``keep_w`` is given)."""
    n = len(p.s_m) - 1
    if keep_w is None:
        keep_w = np.zeros(n + 1, dtype=np.int64)
    n_v = len(p.v_mps)
    back_off = np.concatenate([[0], np.cumsum(keep_w * n_v * 2)]).astype(np.int64)
    big = 2 * n_v * int(rows.width.max()) * MOVE_STAGES_MAX >= 2**31
    back = np.full(int(back_off[-1]), -1, dtype=np.int64 if big else np.int32)
    e_row, t_row = _label_pass(p.j_start, p.j_end, rows.h, p.j_lo, p.j_hi, p.dt_tab, p.e_tab, p.mdt, p.me, rows.t_cut,
                               rows.blo, rows.width, p.red_ptr, p.red_on, p.red_off, p.dominate, p.e_rem_c,
                               prune_m, keep_w, back_off[:-1], back)
    return e_row, t_row, back, back_off


def _prune_for(p: _Problem, rows: _Rows, inc_t: np.ndarray, inc_e: np.ndarray) -> np.ndarray:
    out = np.full((len(rows.blo), int(rows.width.max())), np.inf)
    _prune_table(rows.blo, rows.width, rows.h, p.s_m, float(p.v_mps[-1]), p.red_ptr, p.red_on, p.red_off,
                 p.aero_a, p.horizon_s, inc_t, inc_e, out)
    return out - PRUNE_TOL_J


def _pareto(t: np.ndarray, e: np.ndarray, src: np.ndarray):
    """The points of (t, e) not dominated by an earlier-or-equal one of no more energy."""
    order = np.lexsort((e, t))
    t, e, src = t[order], e[order], src[order]
    prev = np.minimum.accumulate(np.concatenate([[np.inf], e[:-1]]))
    keep = e < prev
    return t[keep], e[keep], src[keep]


def _levels(h: float) -> tuple[float, ...]:
    """Bucket widths of the passes: coarse ones first, each pruned by the fronts found before."""
    return tuple(h * f for f in LEVEL_FACTORS)


def _solve(p: _Problem, h: float):
    """All passes; the Pareto front of their end rows (times, energies [J], pass index)."""
    inc_t, inc_e, inc_src = np.zeros(0), np.zeros(0), np.zeros(0, dtype=np.int64)
    fronts = []
    for level, h_level in enumerate(_levels(h)):
        rows = _rows(p, h_level)
        fronts.append((inc_t, inc_e))  # what this pass is pruned by (to run it again identically)
        e_row, t_row, _, _ = _pass(p, rows, _prune_for(p, rows, inc_t, inc_e))
        e_row, t_row = e_row[:, ::-1].ravel(), t_row[:, ::-1].ravel()  # time order: slot 1, then 0
        ok = np.isfinite(e_row)
        inc_t, inc_e, inc_src = _pareto(np.concatenate([inc_t, t_row[ok]]), np.concatenate([inc_e, e_row[ok]]),
                                        np.concatenate([inc_src, np.full(int(ok.sum()), level)]))
    return inc_t, inc_e, inc_src, tuple(fronts)


def _check_size(scenario: Scenario, p_bytes: float, what: str) -> None:
    limit = scenario.eco.memory_limit_gib
    if p_bytes > limit * GIB:
        raise ConfigError("grid", what, f"a bound that needs at most eco.memory_limit_gib = {limit:g} GiB "
                                        f"(this one: {p_bytes / GIB:.2f} GiB); a coarser grid")


def _check_time(field_name: str, x: object) -> float:
    ok = isinstance(x, int | float | np.floating | np.integer) and not isinstance(x, bool)
    if not ok or not math.isfinite(float(x)) or float(x) <= 0.0:
        raise ConfigError(field_name, x, "a finite time > 0 [s]")
    return float(x)


@dataclass(frozen=True, eq=False)
class BoundCurve:
    """The Pareto front E*(T) of one grid: arrival times (increasing) and least energies.

    ``energy_kwh`` is strictly decreasing along ``arrival_s``; E*(T) is the energy of the last
    point with ``arrival_s <= T`` (a step function, non-increasing in T), inf before the first.
    """

    scenario: Scenario = field(repr=False)
    grid: BoundGrid
    arrival_s: np.ndarray
    energy_kwh: np.ndarray
    final_speed_mps: float  # terminal speed reached (on the grid)
    missing_kinetic_kwh: float  # m/2 (v_limit_end^2 - v_final^2)^+
    horizon_s: float
    solve_time_s: float
    n_stages: int
    n_speeds: int
    table_mb: float  # the stage tables (the largest arrays of a pass)
    red_windows: tuple[np.ndarray, ...] | None = field(default=None, repr=False)
    _energy_j: np.ndarray = field(default=None, repr=False)
    _source: np.ndarray = field(default=None, repr=False)  # the pass that found each point
    _fronts: tuple = field(default=(), repr=False)  # what each pass was pruned by

    @property
    def fastest_arrival_s(self) -> float:
        """The earliest feasible arrival [s] (inf if none within the horizon)."""
        return float(self.arrival_s[0]) if len(self.arrival_s) else math.inf

    def _index(self, arrival_s: float) -> int:
        t = _check_time("arrival_s", arrival_s)
        if t > self.horizon_s:
            raise ConfigError("arrival_s", arrival_s, f"a time <= the curve's horizon_s = {self.horizon_s:g} s")
        return int(np.searchsorted(self.arrival_s, t, side="right")) - 1

    def energy_kwh_by(self, arrival_s: float) -> float:
        """E*(T) [kWh]: the least energy of a trip arriving by ``arrival_s`` (inf if none)."""
        i = self._index(arrival_s)
        return float(self.energy_kwh[i]) if i >= 0 else math.inf

    def energy_kwh_at_equal_final_speed_by(self, arrival_s: float) -> float:
        """E*(T) plus the kinetic energy missing at the end (the simulator's comparable figure)."""
        return self.energy_kwh_by(arrival_s) + self.missing_kinetic_kwh

    def trajectory_by(self, arrival_s: float) -> BoundTrajectory | None:
        """The optimal trip arriving by ``arrival_s`` (None if none).

        The pass that found it is run again with back-pointers, kept only where a trip can
        still arrive by then; it finds the same labels, so the trip has the curve's exact
        arrival time and energy.
        """
        i = self._index(arrival_s)
        if i < 0:
            return None
        p = _build_problem(self.scenario, self.grid, self.red_windows, self.horizon_s)
        level = int(self._source[i])
        rows = _rows(p, _levels(self.grid.dt_s)[level])
        t_target, e_target = float(self.arrival_s[i]), float(self._energy_j[i])
        last = np.floor((t_target - p.t_rem_min) / rows.h).astype(np.int64) - rows.blo + BUCKET_SLACK
        keep_w = np.clip(last, 0, rows.width).astype(np.int64)
        keep_w[0] = 0
        _check_size(self.scenario, float(keep_w.sum()) * len(p.v_mps) * 2 * 8, self.grid.describe())
        e_row, t_row, back, back_off = _pass(p, rows, _prune_for(p, rows, *self._fronts[level]), keep_w)
        b, slot = (int(x[0]) for x in np.nonzero((t_row == t_target) & (e_row == e_target)))
        n_moves = MOVE_STAGES_MAX
        moves = []  # (boundary, speed index) of every landing, from the end back to the start
        k, j = len(p.s_m) - 1, p.j_end
        while k > 0:
            ptr = int(back[back_off[k] + (j * keep_w[k] + b) * 2 + slot])
            ptr, m = divmod(ptr, n_moves)
            ptr, slot = divmod(ptr, 2)
            moves.append((k, j))
            k -= m + 1
            j, b = divmod(ptr, int(rows.width[k]))
        moves.append((0, p.j_start))
        moves.reverse()
        t, e, times = 0.0, 0.0, [0.0]
        for (k0, i), (k1, j) in zip(moves, moves[1:], strict=False):  # the kernel's order: bit-identical sums
            if k1 == k0 + 1:
                d, de = p.dt_tab[k0, i, j - p.j_lo[k0, i]], p.e_tab[k0, i, j - p.j_lo[k0, i]]
            else:
                d, de = p.mdt[k0, k1 - k0 - 2, i, (j - i + 1) // 2], p.me[k0, k1 - k0 - 2, i, (j - i + 1) // 2]
            t = t + d
            e = e + de
            times.append(t)
        ks, js = (np.array(x) for x in zip(*moves, strict=True))
        return BoundTrajectory(s_m=p.s_m[ks], t_s=np.asarray(times), v_mps=p.v_mps[js], energy_kwh=e / J_PER_KWH)


def clairvoyant_curve(scenario: Scenario, *, grid: BoundGrid = BoundGrid(), red_windows=None,
                      horizon_s: float | None = None) -> BoundCurve:
    """E*(T) for every arrival T up to the horizon (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
    grid : BoundGrid
    red_windows : sequence of (n, 2) arrays, optional
        Red intervals ``[onset, end)`` [s] of each signal (e.g. a realised timeline of an
        adaptive signal); default: each signal's program, ``SignalTimeline(cfg).red_windows``
        (an adaptive signal without extensions).
    horizon_s : float, optional
        Latest arrival kept [s]; default ``eco.max_travel_time_s`` + ``HORIZON_MARGIN_S``.

    Raises
    ------
    ConfigError
        A bad grid, horizon or red window array, or a grid too large for ``eco.memory_limit_gib``.
    """
    if not isinstance(grid, BoundGrid):
        raise ConfigError("grid", grid, "a BoundGrid")
    road = scenario.road
    v_top = max([road.speed_limit_mps, *(z.limit_mps for z in road.speed_zones)])
    if horizon_s is None:
        horizon_s = scenario.eco.max_travel_time_s + HORIZON_MARGIN_S
    horizon_s = _check_time("horizon_s", horizon_s)
    t0 = time.perf_counter()
    n_est = road.length_m / grid.ds_m + len(scenario.signals) + 2 * len(road.speed_zones) + 1
    v_est = v_top / grid.dv_mps + 2 + len(road.speed_zones)
    buckets = horizon_s / grid.dt_s
    _check_size(scenario, n_est * v_est * max(v_est, 8) * 16  # the one-stage move tables
                + (MOVE_STAGES_MAX + 1) * 2 * 3 * v_est * buckets * 8  # the ring of label rows
                + n_est * buckets * 8, grid.describe())  # the pruning table
    reds = None if red_windows is None else tuple(_check_red_windows(scenario, red_windows, horizon_s))
    p = _build_problem(scenario, grid, reds, horizon_s)
    t_end, e_end, src, fronts = _solve(p, grid.dt_s)
    v_final = float(p.v_mps[p.j_end])
    v_lim_end = road.speed_limit_at(road.length_m)
    missing_j = 0.5 * scenario.vehicle.mass_kg * max(v_lim_end**2 - v_final**2, 0.0)
    return BoundCurve(
        scenario=scenario, grid=grid, arrival_s=t_end, energy_kwh=e_end / J_PER_KWH,
        final_speed_mps=v_final, missing_kinetic_kwh=missing_j / J_PER_KWH, horizon_s=horizon_s,
        solve_time_s=time.perf_counter() - t0, n_stages=len(p.s_m) - 1, n_speeds=len(p.v_mps),
        table_mb=(p.dt_tab.nbytes + p.e_tab.nbytes) / 1e6, red_windows=reds,
        _energy_j=e_end, _source=src, _fronts=fronts,
    )


@dataclass(frozen=True, eq=False)
class BoundResult:
    """The bound at one arrival time on several grids; the last grid (the finest) is reported.

    ``status`` is ``"optimal"`` or ``"infeasible"`` (no trip arrives by ``arrival_s`` on the
    reported grid; ``message`` gives the fastest feasible arrival). ``grid_error`` is the
    relative difference of the last two grids' energies, ``|E_last - E_prev| / E_last`` (nan
    with one grid or when one of them is infeasible).
    """

    scenario_name: str
    arrival_s: float
    status: str
    message: str
    grids: tuple[BoundGrid, ...]
    energies_kwh: tuple[float, ...]
    fastest_arrivals_s: tuple[float, ...]
    solve_times_s: tuple[float, ...]
    grid_error: float
    missing_kinetic_kwh: float
    final_speed_mps: float
    curves: tuple[BoundCurve, ...] = field(repr=False)

    @property
    def success(self) -> bool:
        return self.status == "optimal"

    @property
    def reported_grid(self) -> BoundGrid:
        return self.grids[-1]

    @property
    def energy_kwh(self) -> float:
        """The bound [kWh] (reported grid; inf if infeasible)."""
        return self.energies_kwh[-1]

    @property
    def energy_kwh_at_equal_final_speed(self) -> float:
        """The bound plus ``m/2 (v_limit_end^2 - v_final^2)^+`` (the simulator's comparable figure)."""
        return self.energy_kwh + self.missing_kinetic_kwh

    @property
    def fastest_arrival_s(self) -> float:
        return self.fastest_arrivals_s[-1]


def clairvoyant_bound(scenario: Scenario, arrival_s: float, *, grids: Sequence[BoundGrid] = DEFAULT_GRIDS,
                      red_windows=None, progress: Callable[[int, int], None] | None = None) -> BoundResult:
    """The least positive wheel energy of a trip arriving by ``arrival_s``, on every grid.

    The horizon of each curve is ``max(eco.max_travel_time_s, arrival_s) + HORIZON_MARGIN_S``.
    An arrival earlier than the fastest feasible one is a result with status ``"infeasible"``,
    never an exception. ``progress(done, total)`` is called after each grid.

    Raises
    ------
    ConfigError
        ``arrival_s`` not a finite time > 0, no grid or a bad one, bad ``red_windows``.
    """
    t = _check_time("arrival_s", arrival_s)
    grids = tuple(grids)
    if not grids or not all(isinstance(g, BoundGrid) for g in grids):
        raise ConfigError("grids", grids, "one or more BoundGrid (the last, the finest, is reported)")
    horizon = max(scenario.eco.max_travel_time_s, t) + HORIZON_MARGIN_S
    curves = []
    for g in grids:
        curves.append(clairvoyant_curve(scenario, grid=g, red_windows=red_windows, horizon_s=horizon))
        if progress is not None:
            progress(len(curves), len(grids))
    curves = tuple(curves)
    energies = tuple(c.energy_kwh_by(t) for c in curves)
    fastest = tuple(c.fastest_arrival_s for c in curves)
    e_last = energies[-1]
    if len(energies) > 1 and math.isfinite(e_last) and math.isfinite(energies[-2]) and e_last > 0:
        grid_error = abs(e_last - energies[-2]) / e_last
    else:
        grid_error = math.nan
    if math.isfinite(e_last):
        status, message = "optimal", f"optimal: {e_last:.4f} kWh by {t:.1f} s ({grids[-1].describe()})"
    elif math.isfinite(fastest[-1]):
        status = "infeasible"
        message = (f"infeasible: no trip arrives by {t:.1f} s; the fastest feasible arrival is "
                   f"{fastest[-1]:.1f} s ({grids[-1].describe()})")
    else:
        status = "infeasible"
        message = f"infeasible: no trip arrives within the horizon of {horizon:.1f} s ({grids[-1].describe()})"
    return BoundResult(
        scenario_name=scenario.name, arrival_s=t, status=status, message=message, grids=grids,
        energies_kwh=energies, fastest_arrivals_s=fastest, solve_times_s=tuple(c.solve_time_s for c in curves),
        grid_error=grid_error, missing_kinetic_kwh=curves[-1].missing_kinetic_kwh,
        final_speed_mps=curves[-1].final_speed_mps, curves=curves,
    )
