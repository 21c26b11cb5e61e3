"""Numba kernels of the eco-driving DP (Bellman recursion, eq. 12) and its policy queries.

Value function ``V[k, j, m]``: optimal cost-to-go from boundary ``k`` at grid speed ``v_j`` and
time ``t_m = m * dt``. Time is interpolated linearly; speed is on the grid because every move
ends at a grid speed, one stage ahead or, for the gentle moves, 2..M stages ahead (see
:mod:`ecoacc.planning.grid`).

Constraints on time are *exact penalties* of slope ``penalty`` per second of violation:
the arrival time at a stop line is computed exactly at every transition into it (``t_m + dt``
of the transition, not an interpolated value) and charged ``penalty * distance to the nearest
crossing window``; the deadline ``t_f`` is charged ``penalty * max(0, t - t_f)`` at the road
end. Because the penalty is linear in the violation, linear interpolation of ``V`` in time
cannot turn a feasible time into an infeasible one (no window erosion); see
:mod:`ecoacc.planning.dp` for the choice of the slope.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ecoacc.jit_cache import register_kernels

BIG = np.float32(1e30)  # value of cells that can never be entered
STANDSTILL_MPS = 0.05  # [m/s] a car at most this fast stands: its plan may begin with a wait


@njit(cache=True, nogil=True, fastmath=True, inline="always")
def window_distance(t, w_start, w_end, p0, p1):
    """Distance [s] from time ``t`` to the union of windows ``p0:p1`` (0 inside)."""
    best = 1e9
    for w in range(p0, p1):
        if t < w_start[w]:
            d = w_start[w] - t
        elif t > w_end[w]:
            d = t - w_end[w]
        else:
            return 0.0
        if d < best:
            best = d
    return best


@njit(cache=True, nogil=True, fastmath=True)
def move_profile(s_grid, k, s, v, tk, vj, params, grade, out_torque):
    """One constant-acceleration move from ``(s, v)`` in stage ``k`` to boundary ``tk`` at ``vj``.

    The move passes the stages ``k .. tk-1`` (the first from ``s``, which may lie inside it);
    each is charged as a stage of the grid (:mod:`ecoacc.planning.grid`): its speeds at both
    ends on the constant-acceleration profile (v^2 linear in s), resistance averaged over it
    at its midpoint grade, the torque and power limits at its higher speed. Writes the torque
    of each stage passed into ``out_torque[0 : tk - k]``.

    Returns ``(ok, accel, dt, torque_cost, dt_sq, energy_j)``: the sums over the stages passed
    of ``(T [kN m])^2 ds^2``, of ``dt^2`` and of the positive wheel work ``max(T, 0) / R_w ds``.
    ``params`` as :func:`lookahead`.
    """
    mass, rw, grav, cr1, cr2, kd, tmax, pmax, tmin, amin, amax = (
        params[0], params[1], params[2], params[3], params[4], params[5],
        params[6], params[7], params[8], params[9], params[10])
    dist = s_grid[tk] - s
    if dist <= 1e-9 or v + vj <= 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    a = (vj * vj - v * v) / (2.0 * dist)
    if a < amin - 1e-9 or a > amax + 1e-9:
        return False, a, 0.0, 0.0, 0.0, 0.0
    x0 = s
    v0 = v
    dt = 0.0
    tcost = 0.0
    dt_sq = 0.0
    energy = 0.0
    for b in range(k, tk):
        x1 = s_grid[b + 1]
        ds = x1 - x0
        if b + 1 == tk:
            v1 = vj
        else:
            v1 = np.sqrt(max(v * v + 2.0 * a * (x1 - s), 0.0))
        if v0 + v1 <= 0.0:
            return False, a, 0.0, 0.0, 0.0, 0.0
        th = grade[b]
        vm = 0.5 * (v0 + v1)
        fres = mass * grav * (np.cos(th) * (cr1 + cr2 * vm) + np.sin(th)) + kd * 0.5 * (v0 * v0 + v1 * v1)
        T = rw * (mass * a + fres)
        vhi = max(v0, v1, 1e-3)
        if T > min(tmax, pmax * rw / vhi) + 1e-6 or T < tmin - 1e-6:
            return False, a, 0.0, 0.0, 0.0, 0.0
        out_torque[b - k] = T
        dtb = 2.0 * ds / (v0 + v1)
        dt += dtb
        dt_sq += dtb * dtb
        tcost += (T / 1000.0) ** 2 * ds * ds
        if T > 0.0:
            energy += T / rw * ds
        x0 = x1
        v0 = v1
    return True, a, dt, tcost, dt_sq, energy


@njit(cache=True, nogil=True, fastmath=True)
def _within_limits(v_max_b, k, tk, v_hi):
    """Whether every boundary strictly between ``k`` and ``tk`` allows the speed ``v_hi``."""
    for b in range(k + 1, tk):
        if v_hi > v_max_b[b] + 1e-9:
            return False
    return True


@njit(cache=True, nogil=True, fastmath=True)
def multi_stage_tables(s_grid, v_grid, allowed, v_max_b, signal_at, params, grade, lam, m_max, dt_cap,
                       v_min, w_energy, ok_out, cost_out, dt_out):
    """Tables of the moves over ``m = 2 .. m_max`` stages from grid speed ``i`` at boundary ``k``
    to ``i - 1`` (side 0) or ``i + 1`` (side 1) at ``k + m``: ``ok_out[k, i, m - 2, side]``
    (admissible), ``cost_out`` (eq. 4 plus ``w_energy`` per J of positive wheel work,
    summed over the stages passed) and ``dt_out`` (both left
    as given where inadmissible).

    A move is admissible when both ends are admissible grid states, it passes no stop line
    (one may be at its end), every boundary it passes allows its higher speed, its lower speed
    is at least ``v_min``, every stage passed meets the torque and power limits, and it takes
    at most ``dt_cap`` (the slowest one-stage move, which bounds the value function's rows).
    """
    n = s_grid.shape[0] - 1
    n_v = v_grid.shape[0]
    trq = np.empty(m_max + 1)
    for k in range(n):
        for m in range(2, m_max + 1):
            tk = k + m
            if tk > n:
                break
            if signal_at[tk - 1] >= 0:
                break  # a stop line inside the move (and so inside every longer one)
            for i in range(n_v):
                if not allowed[k, i]:
                    continue
                for side in range(2):
                    j = i - 1 if side == 0 else i + 1
                    if j < 0 or j >= n_v or not allowed[tk, j]:
                        continue
                    if min(v_grid[i], v_grid[j]) < v_min - 1e-9:
                        continue
                    if not _within_limits(v_max_b, k, tk, max(v_grid[i], v_grid[j])):
                        continue
                    ok, a, dt, tc, dt2, e = move_profile(s_grid, k, s_grid[k], v_grid[i], tk, v_grid[j], params,
                                                         grade, trq)
                    if not ok or dt > dt_cap:
                        continue
                    ok_out[k, i, m - 2, side] = True
                    cost_out[k, i, m - 2, side] = tc + lam * dt2 + w_energy * e
                    dt_out[k, i, m - 2, side] = dt


# The relaxations write the minimum into another buffer than the one they read (the caller
# swaps the two after each call). ``buf[m] = min(buf[m], x)`` in place is compiled by LLVM as
# "store x where x < buf[m]", a masked vector store that costs about 3x the loop on AMD x86-64
# (vmaskmovps); out of place it is a plain vminps. The minima and their order are the same.
@njit(cache=True, nogil=True, fastmath=True, inline="never")
def _relax(dst, src, nxt, m0, m1, q, cf, g, f):
    """dst[m] = min(src[m], cf + g nxt[m+q] + f nxt[m+q+1]) for m0 <= m < m1 (SIMD loop)."""
    a = nxt[m0 + q:m1 + q]
    b = nxt[m0 + q + 1:m1 + q + 1]
    out = dst[m0:m1]
    inp = src[m0:m1]
    for m in range(m1 - m0):
        out[m] = min(inp[m], cf + g * a[m] + f * b[m])


@njit(cache=True, nogil=True, fastmath=True, inline="never")
def _relax_many(buf, other, nxt, m0, m1, offs, cfs, fs, nj):
    """:func:`_relax` for ``nj`` transitions of one row in one call (less per-call overhead),
    alternating between ``buf`` and ``other``; returns True when the result is in ``other``."""
    n = m1 - m0
    swapped = False
    for t in range(nj):
        q = offs[t]
        cf = cfs[t]
        f = fs[t]
        g = np.float32(1.0) - f
        a = nxt[m0 + q:m1 + q]
        b = nxt[m0 + q + 1:m1 + q + 1]
        inp = other[m0:m1] if swapped else buf[m0:m1]
        out = buf[m0:m1] if swapped else other[m0:m1]
        for m in range(n):
            out[m] = min(inp[m], cf + g * a[m] + f * b[m])
        swapped = not swapped
    return swapped


@njit(cache=True, nogil=True, fastmath=True, inline="never")
def _relax_pen(dst, src, pen, nxt, m0, m1, q, cf, g, f):
    """As :func:`_relax` with an added penalty row ``pen``."""
    a = nxt[m0 + q:m1 + q]
    b = nxt[m0 + q + 1:m1 + q + 1]
    out = dst[m0:m1]
    inp = src[m0:m1]
    p = pen[m0:m1]
    for m in range(m1 - m0):
        out[m] = min(inp[m], cf + p[m] + g * a[m] + f * b[m])


@njit(cache=True, nogil=True, fastmath=True)
def _first_cell(t, d, dt_grid, m0, m1):
    """Smallest m in [m0, m1] with m dt + d >= t."""
    x = np.ceil((t - d) / dt_grid)
    if x < m0:
        return m0
    if x > m1:
        return m1
    return int(x)


@njit(cache=True, nogil=True, fastmath=True)
def _fill_penalty(pbuf, m0, m1, d, dt_grid, w_start, w_end, p0, p1, penalty):
    """pbuf[m] = penalty * distance(m dt + d, windows p0:p1) for m0 <= m < m1, piecewise.

    The distance is piecewise linear in m with breakpoints at the window edges and the
    midpoints between windows, so each piece is a vectorisable ramp (exact, no interpolation).
    """
    if p1 <= p0:
        for m in range(m0, m1):
            pbuf[m] = np.float32(1e30)
        return
    m = m0
    # before the first window
    e = _first_cell(w_start[p0], d, dt_grid, m, m1)
    for mm in range(m, e):
        pbuf[mm] = np.float32(penalty * (w_start[p0] - (mm * dt_grid + d)))
    m = e
    for w in range(p0, p1):
        # inside window w (closed interval)
        e = _first_cell(w_end[w], d, dt_grid, m, m1)
        while e < m1 and e * dt_grid + d <= w_end[w]:
            e += 1
        for mm in range(m, e):
            pbuf[mm] = np.float32(0.0)
        m = e
        if w + 1 < p1:
            mid = 0.5 * (w_end[w] + w_start[w + 1])
            e = _first_cell(mid, d, dt_grid, m, m1)
            for mm in range(m, e):
                pbuf[mm] = np.float32(penalty * ((mm * dt_grid + d) - w_end[w]))
            m = e
            e = _first_cell(w_start[w + 1], d, dt_grid, m, m1)
            for mm in range(m, e):
                pbuf[mm] = np.float32(penalty * (w_start[w + 1] - (mm * dt_grid + d)))
            m = e
    for mm in range(m, m1):
        pbuf[mm] = np.float32(penalty * ((mm * dt_grid + d) - w_end[p1 - 1]))


@njit(cache=True, nogil=True, fastmath=True)
def backward_pass(V, base, k_first, k_last, j_lo, j_hi, cost, dts, m_ok, m_cost, m_dt, signal_at, w_start,
                  w_end, w_ptr, lo_idx, hi_idx, fill_lo, fill_hi, dt_grid, penalty):
    """Fill ``V[k]`` for k = k_last-1 down to k_first from ``V[k+1]`` (and ``V[k+2..k+M]`` for the
    moves over several stages, tables ``m_ok``/``m_cost``/``m_dt`` of :func:`multi_stage_tables`;
    admissibility is a mask, not ``isfinite``, which ``fastmath`` may fold to true).

    Rows are stored compactly: absolute time cell ``m`` of stage k lives at ``V[k, j, m - base[k]]``.
    ``lo_idx[k]..hi_idx[k]`` is the time-cell range computed at stage k; the row is then
    extended over ``fill_lo[k]..fill_hi[k]`` (constant below, slope ``penalty`` above) so that
    the interpolation of every stage that moves into it never reads an unset cell.
    """
    n_multi = m_cost.shape[2]
    n_v = V.shape[1]
    width = V.shape[2]
    n_t = int(hi_idx.max()) + 4
    buf_a = np.empty(n_t, dtype=np.float32)
    buf_b = np.empty(n_t, dtype=np.float32)
    pbuf = np.empty(n_t, dtype=np.float32)
    inv_dt = 1.0 / dt_grid
    n_w = cost.shape[2]
    offs = np.empty(n_w, dtype=np.int64)
    cfs = np.empty(n_w, dtype=np.float32)
    fs = np.empty(n_w, dtype=np.float32)
    for k in range(k_last - 1, k_first - 1, -1):
        lo = lo_idx[k]
        hi = hi_idx[k]
        b0 = base[k]
        b1 = base[k + 1]
        sig = signal_at[k + 1]
        v_next = V[k + 1].reshape(-1)  # one flat view per stage: rows j start at j * width
        for i in range(n_v):
            row = V[k, i]
            jl = j_lo[k, i]
            jh = j_hi[k, i]
            if jh < jl:
                for m in range(fill_lo[k], fill_hi[k] + 1):
                    row[m - b0] = BIG
                continue
            buf = buf_a  # holds the row so far; ``other`` receives the next relaxation
            other = buf_b
            for m in range(lo, hi + 1):
                buf[m] = BIG
            if sig >= 0:
                for j in range(jl, jh + 1):
                    w = j - jl
                    c = cost[k, i, w]
                    if not np.isfinite(c):
                        continue
                    d = dts[k, i, w]
                    sh = d * inv_dt
                    q = int(sh)
                    f = np.float32(sh - q)
                    _fill_penalty(pbuf, lo, hi + 1, d, dt_grid, w_start, w_end, w_ptr[sig], w_ptr[sig + 1], penalty)
                    _relax_pen(other, buf, pbuf, v_next, lo, hi + 1, j * width + q - b1, np.float32(c),
                               np.float32(1.0) - f, f)
                    buf, other = other, buf
            else:
                nj = 0
                for j in range(jl, jh + 1):
                    w = j - jl
                    c = cost[k, i, w]
                    if not np.isfinite(c):
                        continue
                    sh = dts[k, i, w] * inv_dt
                    q = int(sh)
                    offs[nj] = j * width + q - b1
                    fs[nj] = np.float32(sh - q)
                    cfs[nj] = np.float32(c)
                    nj += 1
                if _relax_many(buf, other, v_next, lo, hi + 1, offs, cfs, fs, nj):
                    buf, other = other, buf
            for mm in range(n_multi):
                tk = k + 2 + mm
                for side in range(2):
                    if not m_ok[k, i, mm, side]:
                        continue
                    c = m_cost[k, i, mm, side]
                    j = i - 1 if side == 0 else i + 1
                    d = m_dt[k, i, mm, side]
                    sh = d * inv_dt
                    q = int(sh)
                    f = np.float32(sh - q)
                    v_far = V[tk].reshape(-1)
                    sig_far = signal_at[tk]
                    if sig_far >= 0:
                        _fill_penalty(pbuf, lo, hi + 1, d, dt_grid, w_start, w_end, w_ptr[sig_far],
                                      w_ptr[sig_far + 1], penalty)
                        _relax_pen(other, buf, pbuf, v_far, lo, hi + 1, j * width + q - base[tk], np.float32(c),
                                   np.float32(1.0) - f, f)
                    else:
                        _relax(other, buf, v_far, lo, hi + 1, j * width + q - base[tk], np.float32(c),
                               np.float32(1.0) - f, f)
                    buf, other = other, buf
            for m in range(lo, hi + 1):
                row[m - b0] = buf[m]
            v_lo = buf[lo]
            for m in range(fill_lo[k], lo):
                row[m - b0] = v_lo
            v_hi = buf[hi]
            for m in range(hi + 1, fill_hi[k] + 1):
                row[m - b0] = v_hi + np.float32(penalty * (m - hi) * dt_grid)


@njit(cache=True, nogil=True, fastmath=True)
def terminal_row(V, base_n, n_stage, terminal_lo_j, terminal_j, fill_lo, fill_hi, dt_grid, t_f, penalty,
                 v_grid, shortfall_per_mps):
    """``V[N, j, t] = penalty * max(0, t - t_f) + shortfall_per_mps * (v_end - v_j)`` for the
    admitted terminal speeds ``terminal_lo_j <= j <= terminal_j`` (``v_end = v_grid[terminal_j]``;
    with the exact terminal the range is ``j_end`` alone); every other terminal speed is excluded."""
    for i in range(V.shape[1]):
        for m in range(fill_lo, fill_hi + 1):
            V[n_stage, i, m - base_n] = BIG
    for j in range(terminal_lo_j, terminal_j + 1):
        short = shortfall_per_mps * (v_grid[terminal_j] - v_grid[j])
        for m in range(fill_lo, fill_hi + 1):
            late = m * dt_grid - t_f
            V[n_stage, j, m - base_n] = np.float32(penalty * late + short) if late > 0.0 else np.float32(short)


@njit(cache=True, nogil=True, fastmath=True)
def _interp(row, b, t, dt_grid, lo_cell, hi_cell, penalty):
    """Linear interpolation of one compact value row (base cell ``b``) at time ``t``,
    with the same extrapolation rule as the backward pass."""
    x = t / dt_grid
    if x <= lo_cell:
        return row[lo_cell - b]
    if x >= hi_cell:
        return row[hi_cell - b] + penalty * (x - hi_cell) * dt_grid
    m = int(x)
    f = x - m
    return (1.0 - f) * row[m - b] + f * row[m + 1 - b]


@njit(cache=True, nogil=True, fastmath=True)
def lookahead(V, base, s_grid, v_grid, k, s, v, t, signal_at, w_start, w_end, w_ptr, lo_cell, hi_cell,
              dt_grid, penalty, lam, params, grade, v_min, v_max_b, terminal_lo_j, terminal_j, m_max, w_energy,
              wait_max):
    """Best admissible move from a continuous state (s, v, t) to a grid speed at a boundary.

    The nearest target boundary is ``k+1``, or ``k+2`` when less than half of stage ``k``
    remains (so the move is never degenerately short); it takes every grid speed. Moves over
    more stages, up to boundary ``k + m_max`` and passing no stop line, take the next grid
    speed down or up (those of :func:`multi_stage_tables`: the grid speeds either side of an
    off-grid ``v``). Every move has constant acceleration and is charged stage by stage
    (:func:`move_profile`); a stop line passed on the way is charged at its exact crossing time.

    The stage cost is eq. 4 plus ``w_energy`` per J of positive wheel work, as in the tables.

    Waiting at a standstill: from a car that stands (``v <= STANDSTILL_MPS``, at a red line or in
    a queue; every grid state is at least ``v_min``), whose moves start from rest (``v = 0``: a
    car creeping at 0.05 m/s is held, not planned to roll through its wait), the first move may
    also start
    ``w = m dt_grid`` later, ``0 < w <= wait_max``, within the target row's computed time range.
    The wait is charged as the time term of the first stage passed taking ``w`` longer,
    ``lam ((dt_1 + w)^2 - dt_1^2)`` (``dt_1``: the move's time to boundary ``k + 1``; the time
    term of a move is the sum of its stages' squared times, so a wait belongs to the stage the
    car stands in, also when the move goes on to ``k + 2``), and costs no torque (the brakes
    hold the car); its crossing times and the value it reaches are those of the move started at
    ``t + w``. A car already
    moving off does not wait: its move would start again from rest, not from its speed (a
    re-plan 0.6 s into a launch at 0.1 m/s stopped the car for 0.5 s).

    Returns ``(j, value, accel, dt, torque, target_k, torque_cost, dt_sq, energy_j, wait)``
    (torque: that of the first stage passed; ``dt`` the move's own time, ``dt_sq`` with the
    wait's term; ``wait`` 0 for a move at once); ``j = -1`` when no admissible move exists.

    ``params`` = (mass, R_w, g, C_r1, C_r2, drag_k, T_max, P_max, T_min, a_min, a_max).
    """
    n_stage = s_grid.shape[0] - 1
    n_v = v_grid.shape[0]
    ds_k = s_grid[k + 1] - s_grid[k]
    tk0 = k + 1
    if s_grid[k + 1] - s < 0.5 * ds_k and k + 2 <= n_stage:
        tk0 = k + 2
    tk_last = min(max(tk0, k + m_max), n_stage)
    dv = v_grid[1] - v_grid[0] if n_v > 1 else 1.0
    x = v / dv
    j_dn = int(np.floor(x + 1e-6))
    if abs(x - j_dn) < 1e-6:  # on the grid: one step down or up
        j_up = j_dn + 1
        j_dn = j_dn - 1
    else:
        j_up = j_dn + 1
    trq = np.empty(tk_last - k + 1)
    best_j = -1
    best_val = 1e38
    best = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    best_tk = tk0
    best_wait = 0.0
    can_wait = wait_max > 0.0 and v <= STANDSTILL_MPS
    if can_wait:
        v = 0.0  # a standing car's moves start from rest, at once or after its wait (the brakes hold it)
    m_wait = int(np.floor(wait_max / dt_grid + 1e-9)) if can_wait else 0
    for tk in range(tk0, tk_last + 1):
        if tk == tk0:
            j0, j1 = 0, n_v - 1
        else:
            if v < v_min - 1e-9 or signal_at[tk - 1] >= 0 or (tk0 == k + 2 and signal_at[k + 1] >= 0):
                break  # too slow, or a stop line inside the move
            j0, j1 = j_dn, j_up
        sig_t = signal_at[tk]
        for j in range(j0, j1 + 1):
            if j < 0 or j >= n_v or tk > tk0 and j != j_dn and j != j_up:
                continue
            vj = v_grid[j]
            if tk == n_stage:
                if j < terminal_lo_j or j > terminal_j:
                    continue
            elif vj < v_min - 1e-9 or vj > v_max_b[tk] + 1e-9:
                continue
            if tk > tk0 and not _within_limits(v_max_b, k, tk, max(v, vj)):
                continue
            ok, a, dt, tc, dt2, e = move_profile(s_grid, k, s, v, tk, vj, params, grade, trq)
            if not ok:
                continue
            val = tc + lam * dt2 + w_energy * e
            if sig_t >= 0:
                val += penalty * window_distance(t + dt, w_start, w_end, w_ptr[sig_t], w_ptr[sig_t + 1])
            t_in = 0.0  # the crossing time (after the move's start) of a stop line inside the move
            sig_in = -1
            for b in range(k + 1, tk):
                sig_b = signal_at[b]
                if sig_b < 0:
                    continue
                d_b = s_grid[b] - s
                if abs(a) < 1e-12:
                    t_b = d_b / v
                else:
                    t_b = (np.sqrt(max(v * v + 2.0 * a * d_b, 0.0)) - v) / a
                val += penalty * window_distance(t + t_b, w_start, w_end, w_ptr[sig_b], w_ptr[sig_b + 1])
                t_in = t_b
                sig_in = sig_b
            val += _interp(V[tk, j], base[tk], t + dt, dt_grid, lo_cell[tk], hi_cell[tk], penalty)
            if val < best_val:
                best_val = val
                best_j = j
                best_tk = tk
                best_wait = 0.0
                best = (a, dt, trq[0], tc, dt2, e)
            # the same move after a wait at a standstill (a move has at most one stop line
            # inside it: the longer moves end before one)
            t_end = hi_cell[tk] * dt_grid
            dt1 = dt  # the time of the first stage passed (the wait lengthens it)
            if m_wait > 0 and tk > k + 1:
                x1 = s_grid[k + 1] - s
                v1 = np.sqrt(max(v * v + 2.0 * a * x1, 0.0))
                dt1 = 2.0 * x1 / (v + v1) if v + v1 > 0.0 else dt
            for m in range(1, m_wait + 1):
                w = m * dt_grid
                if t + w + dt > t_end:
                    break  # past the row's range the value only grows by the deadline's slope
                val = tc + lam * (dt2 + w * w + 2.0 * w * dt1) + w_energy * e
                if sig_t >= 0:
                    val += penalty * window_distance(t + w + dt, w_start, w_end, w_ptr[sig_t], w_ptr[sig_t + 1])
                if sig_in >= 0:
                    val += penalty * window_distance(t + w + t_in, w_start, w_end, w_ptr[sig_in], w_ptr[sig_in + 1])
                val += _interp(V[tk, j], base[tk], t + w + dt, dt_grid, lo_cell[tk], hi_cell[tk], penalty)
                if val < best_val:
                    best_val = val
                    best_j = j
                    best_tk = tk
                    best_wait = w
                    best = (a, dt, trq[0], tc, dt2 + w * w + 2.0 * w * dt1, e)
    return best_j, best_val, best[0], best[1], best[2], best_tk, best[3], best[4], best[5], best_wait


@njit(cache=True, nogil=True, fastmath=True)
def rollout_time(V, base, s_grid, v_grid, s0, v0, t0, ctrl_dt, n_steps, signal_at, w_start, w_end, w_ptr,
                 lo_cell, hi_cell, dt_grid, penalty, lam, params, grade, v_min, v_max_b, terminal_lo_j, terminal_j,
                 m_max, w_energy, wait_max):
    """Forward-simulate the policy in time steps of ``ctrl_dt`` (the MPC reference, Fig. 1).

    A wait of the policy (:func:`lookahead`, from a standing car) holds it at rest: the steps
    within the wait are not looked up again (the wait from a later instant of it is the rest of
    the same wait), and the car moves off at the step nearest the wait's end.

    Returns speeds at the n_steps + 1 prediction instants (the first is v0).
    """
    out = np.empty(n_steps + 1)
    out[0] = v0
    s = s0
    v = v0
    t = t0
    length = s_grid[-1]
    n_stage = s_grid.shape[0] - 1
    hold_until = -1.0  # a wait of the policy holds the car at rest until then
    for n in range(n_steps):
        if s >= length - 1e-6:
            out[n + 1] = v
            continue
        if v <= 0.0 and t + 0.5 * ctrl_dt < hold_until:
            t += ctrl_dt
            out[n + 1] = 0.0
            continue
        k = np.searchsorted(s_grid, s, side="right") - 1
        if k > n_stage - 1:
            k = n_stage - 1
        if k < 0:
            k = 0
        j, val, a, dtm, T, tk, tc, dt2, e, wait = lookahead(V, base, s_grid, v_grid, k, s, v, t, signal_at, w_start,
                                                            w_end, w_ptr, lo_cell, hi_cell, dt_grid, penalty, lam,
                                                            params, grade, v_min, v_max_b, terminal_lo_j, terminal_j,
                                                            m_max, w_energy, wait_max)
        if j >= 0 and wait >= 0.5 * ctrl_dt:
            hold_until = t + wait
            a = params[9] if v > 0.0 else 0.0  # brake to rest, or stay there
        elif j < 0:
            if tk == n_stage:
                # too little road left to reach the terminal speed within the bounds (e.g. the
                # ego was held up just before the end): head for it as fast as allowed
                a = min(max((v_grid[terminal_j] ** 2 - v * v) / (2.0 * max(length - s, 1e-6)), params[9]),
                        params[10])
            else:
                a = params[9]  # no admissible move: comfort braking
        v_new = v + a * ctrl_dt
        if v_new < 0.0:
            v_new = 0.0
        s += 0.5 * (v + v_new) * ctrl_dt
        t += ctrl_dt
        v = v_new
        out[n + 1] = v
    return out


register_kernels(__name__)
