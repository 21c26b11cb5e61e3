"""Numba kernels around the DP's backward pass (:mod:`ecoacc.planning.kernel`): the time-cell
ranges of a solve and the re-simulation of its plan.

Both replace Python loops of :class:`ecoacc.planning.dp.EcoPlanner` that ran on every solve
(``_ranges`` and ``_evaluate``); neither uses ``fastmath``, so each performs the same IEEE
operations in the same order as the loop it replaced (results are identical to the bit).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ecoacc.jit_cache import register_kernels
from ecoacc.planning.kernel import STANDSTILL_MPS, lookahead, move_profile, window_distance

# numba keys its on-disk cache of a kernel on the source of the kernel's own module only, and the
# kernels here compile in those of ecoacc.planning.kernel: a change there alone would leave them
# cached with the old ones (after an upgrade in place, or a checkout). The SHA-256 of that module's
# source makes this one change with it (tests/planning/test_kernel_cache.py checks it).
KERNEL_SOURCE_SHA256 = "618892a52f9e24ca692829a3b76fc15f32cf6b8bab582c058eeec5220132c2ad"


@njit(cache=True)
def time_ranges(k0, t0, t_hi0, dt_min, dt_max, rem_min, rem_sq_min, t_f, bound, lam, dtg, margin, top, reach,
                max_shift, n_t, lo, hi, fill_lo, fill_hi):
    """The planner's time-cell ranges (``EcoPlanner._ranges``) of stages ``k0..N`` into ``lo``,
    ``hi``, ``fill_lo``, ``fill_hi`` (``bound < 0``: no branch-and-bound cap). No ``fastmath``:
    the same IEEE operations, in the same order, as the loop it replaces."""
    n = lo.shape[0] - 1
    t_lo = t0
    t_hi = t_hi0
    for k in range(k0, n + 1):
        if k > k0:
            t_lo += dt_min[k - 1] if k - 1 > k0 else 0.0
            t_hi += dt_max[k - 1] if k - 1 >= k0 else 0.0
        cap = t_f - rem_min[k]
        if bound >= 0.0 and lam > 0.0 and k > k0:
            # what the stages from k on cost at least (each at its least time) is not left for k0..k
            room = max(bound / lam - rem_sq_min[k], 0.0)
            cap = min(cap, t0 + np.sqrt(room * (k - k0)))
        hi_t = max(min(t_hi, cap), t_lo)
        lo[k] = max(int(np.floor(t_lo / dtg)) - margin, 1)
        hi[k] = min(max(int(np.ceil(hi_t / dtg)) + margin, lo[k] + 1), top)
        lo[k] = min(lo[k], hi[k] - 1)
    for k in range(n + 1):
        fill_lo[k] = lo[k]
        fill_hi[k] = hi[k]
    for k in range(k0 + 1, n + 1):
        a = max(k - reach, k0)
        mn = lo[a]
        mx = hi[a]
        for b in range(a + 1, k):
            mn = min(mn, lo[b])
            mx = max(mx, hi[b])
        fill_lo[k] = max(min(lo[k], mn) - 1, 0)
        fill_hi[k] = min(max(hi[k], mx + max_shift + 2), n_t - 1)


@njit(cache=True)
def evaluate_plan(V, base, s_grid, v_grid, k, s, v, t, signal_at, w_start, w_end, w_ptr, lo_cell, hi_cell,
                  dt_grid, penalty, lam, params, grade, v_min, v_max_b, terminal_lo_j, terminal_j, m_max, w_energy,
                  wait_max, window_tol,
                  out_s, out_t, out_v, out_torque, cr_sig, cr_s, cr_t, cr_v, cr_win, cr_dist):
    """Re-simulate the policy from ``(s, v, t)`` in stage ``k`` to the road end (the loop of
    ``EcoPlanner._evaluate``): each move of :func:`lookahead`, the boundaries a move over
    several stages passes, and every stop line crossed with the window it falls in.

    Writes the trajectory into ``out_s``, ``out_t``, ``out_v`` (boundaries) and ``out_torque``
    (the torque of each stage), the crossings into ``cr_*`` (``cr_win``: index of the window
    within ``window_tol`` of the crossing time, -1 for none, then ``cr_dist`` its distance to
    the nearest window). A wait at a standstill adds a point at the same position, the wait
    later, with zero torque (the brakes hold the car). Returns ``(n_points, n_torques,
    n_crossings, stuck, cost, energy_j, torque_cost, time_sq, s, v, t)``; ``stuck``: no
    admissible move from the returned ``(s, v)``.
    """
    length = s_grid[-1]
    n_stage = s_grid.shape[0] - 1
    if wait_max > 0.0 and v <= STANDSTILL_MPS:
        v = 0.0  # as lookahead: a standing car is planned at rest (held by its brakes), not creeping
    out_s[0] = s
    out_t[0] = t
    out_v[0] = v
    n_pts = 1
    n_trq = 0
    n_cr = 0
    cost = np.nan
    energy = 0.0
    tcost = 0.0
    tsq = 0.0
    stuck = False
    stage_torque = np.empty(m_max + 1)
    while s < length - 1e-9:
        j, val, a, dt, T, tk, tc, dt2, e_j, wait = lookahead(V, base, s_grid, v_grid, k, s, v, t, signal_at,
                                                            w_start, w_end, w_ptr, lo_cell, hi_cell, dt_grid,
                                                            penalty, lam, params, grade, v_min, v_max_b,
                                                            terminal_lo_j, terminal_j, m_max, w_energy, wait_max)
        if j < 0:
            stuck = True
            break
        if np.isnan(cost):
            cost = val
        if wait > 0.0:
            t = t + wait
            out_s[n_pts] = s
            out_t[n_pts] = t
            out_v[n_pts] = v
            n_pts += 1
            out_torque[n_trq] = 0.0
            n_trq += 1
        v_next = v_grid[j]
        for b in range(k + 1, tk + 1):
            sig = signal_at[b]
            if sig < 0:
                continue
            d = s_grid[b] - s
            if abs(a) < 1e-12:
                t_c = t + d / max(v, 1e-12)
                v_c = v
            else:
                v_c = np.sqrt(max(v * v + 2.0 * a * d, 0.0))
                t_c = t + (v_c - v) / a
            win = -1
            for w in range(w_ptr[sig], w_ptr[sig + 1]):
                if w_start[w] - window_tol <= t_c <= w_end[w] + window_tol:
                    win = w
                    break
            cr_sig[n_cr] = sig
            cr_s[n_cr] = s_grid[b]
            cr_t[n_cr] = t_c
            cr_v[n_cr] = v_c
            cr_win[n_cr] = win
            cr_dist[n_cr] = window_distance(t_c, w_start, w_end, w_ptr[sig], w_ptr[sig + 1]) if win < 0 else 0.0
            n_cr += 1
        energy += e_j
        tcost += tc
        tsq += dt2
        out_torque[n_trq] = T
        n_trq += 1
        if tk > k + 1:
            move_profile(s_grid, k, s, v, tk, v_next, params, grade, stage_torque)
        for b in range(k + 1, tk):
            if s_grid[b] <= s + 1e-9:
                continue
            d = s_grid[b] - s
            v_b = np.sqrt(max(v * v + 2.0 * a * d, 0.0))
            if abs(a) < 1e-12:
                t_b = t + d / max(v, 1e-12)
            else:
                t_b = t + (v_b - v) / a
            out_s[n_pts] = s_grid[b]
            out_t[n_pts] = t_b
            out_v[n_pts] = v_b
            n_pts += 1
            out_torque[n_trq] = stage_torque[b - k]
            n_trq += 1
        s = s_grid[tk]
        v = v_next
        t = t + dt
        k = min(tk, n_stage - 1)
        out_s[n_pts] = s
        out_t[n_pts] = t
        out_v[n_pts] = v
        n_pts += 1
    return n_pts, n_trq, n_cr, stuck, cost, energy, tcost, tsq, s, v, t


register_kernels(__name__)
