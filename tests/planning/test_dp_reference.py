"""The eco-driving DP against an independent reference on a corridor with two signals and a
chance constraint (paper eq. 3-12 with eta > 0).

The reference enumerates every trip of constant-acceleration moves on the DP's space and speed
grid and writes everything else from the paper, not from the planner's code:

- the crossing windows of eq. 9-11 from the signal's program and its queue-delay PMF: a cycle
  ``n`` starts green at ``offset + n cycle``; green lasts ``cycle - red - yellow``; the usable
  yellow is ``yellow - yellow_margin``; the chance constraint ``P(t >= onset + alpha) >= eta``
  for the empirical PMF of ``alpha`` is ``t >= onset + q``, ``q`` the smallest value whose
  cumulative probability reaches ``eta`` (computed here by sorting, independently of
  ``pmf_quantile``), and no earlier than the ACC's hold after the onset (``acc.green_margin_s``
  plus one ACC step: the ACC holds a line it approached on red that long);
- the stage cost of eq. 4, ``T^2 ds^2 + lambda dt^2`` (torque in kN m), with the torque of eq. 1
  inverted for the move's acceleration at the stage's mean speed;
- the bounds of eq. 5-8 (torque, acceleration, speed) and the arrival bound;
- the trip starts at rest and may first wait any time ``w`` in ``[0, eco.max_wait_s]``
  (continuous), charged as a first stage ``w`` longer, ``lambda ((dt_1 + w)^2 - dt_1^2)``: every
  crossing moves ``w`` later, and for each trip the least ``w`` that puts every crossing inside
  a window and arrives by the deadline is taken (the wait cost grows with ``w``).

The DP's trip must be feasible for the reference, and its cost the reference's optimum to 0.1 %
(a 5 ms time grid).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ecoacc.config.scenario import EcoConfig, Pmf, RoadConfig, SignalConfig, load_scenario
from ecoacc.models.vehicle import VehicleModel
from ecoacc.planning.dp import LAMBDA_FLOOR, PENALTY_PER_LAMBDA, TERMINAL_SHORTFALL_S_PER_MPS, EcoPlanner
from ecoacc.units import NM_PER_KNM

QUEUE = Pmf(values=(0.0, 2.0, 4.0, 6.0), probs=(0.4, 0.3, 0.2, 0.1))


def quantile(pmf: Pmf, eta: float) -> float:
    """Smallest x with P(alpha <= x) >= eta (0 for eta = 0)."""
    if eta <= 0.0:
        return 0.0
    acc = 0.0
    for x, p in sorted(zip(pmf.values, pmf.probs, strict=True)):
        acc += p
        if acc >= eta - 1e-12:
            return x
    return max(pmf.values)


HOLD_S = load_scenario("arcadia").acc.green_margin_s + load_scenario("arcadia").acc.dt_s


def windows(sig: SignalConfig, eta: float, yellow_margin_s: float, t_max_s: float,
            hold_s: float = HOLD_S) -> list[tuple[float, float]]:
    green = sig.cycle_s - sig.red_s - sig.yellow_s
    usable_yellow = max(sig.yellow_s - yellow_margin_s, 0.0)
    q = max(quantile(sig.queue_delay_s, eta), hold_s)
    out = []
    for n in range(-2, int(t_max_s / sig.cycle_s) + 3):
        onset = sig.offset_s + n * sig.cycle_s
        start, end = onset + q, onset + green + usable_yellow
        if end > start:
            out.append((start, end))
    return out


def scenario(eta: float, offsets: tuple[float, float], hold_s: float | None = None, max_wait_s: float = 120.0):
    sigs = tuple(SignalConfig(position_m=p, cycle_s=24.0, red_s=12.0, yellow_s=2.0, offset_s=o, queue_delay_s=QUEUE)
                 for p, o in zip((20.0, 50.0), offsets, strict=True))
    eco = EcoConfig(lam=20.0, reliability=eta, ds_m=10.0, dv_mps=1.5, dt_s=0.005, trade_off="lambda",
                    max_travel_time_s=60.0, min_speed_mps=1.5, final_speed_mps=4.5, move_stages_max=1,
                    energy_weight=0.0, yellow_margin_s=1.0, crossing_hold_s=hold_s, max_wait_s=max_wait_s)
    return load_scenario("arcadia").replace(road=RoadConfig(length_m=70.0, speed_limit_mps=6.0), signals=sigs, eco=eco)


def reference(sc, shortfall_per_mps: float | None = None) -> tuple[float, tuple[float, ...] | None, list[float]]:
    """(least cost, speeds after each stage, crossing times) by enumeration.

    ``shortfall_per_mps`` (the relaxed terminal): the trip may end at any grid speed from
    ``min_speed_mps`` up to the terminal speed, and each m/s short of it costs this much;
    None: it ends at the terminal speed."""
    eco, veh = sc.eco, sc.vehicle
    model = VehicleModel(veh)
    v = np.arange(0, int(sc.road.speed_limit_mps / eco.dv_mps + 1e-9) + 1) * eco.dv_mps
    s = np.arange(0.0, sc.road.length_m + 1e-9, eco.ds_m)
    n = len(s) - 1
    hold = HOLD_S if eco.crossing_hold_s is None else eco.crossing_hold_s
    lines = {int(round(sig.position_m / eco.ds_m)): windows(sig, eco.reliability, eco.yellow_margin_s, 120.0, hold)
             for sig in sc.signals}
    j_end = int(round(sc.final_speed_mps / eco.dv_mps))
    choices = [j for j in range(len(v)) if v[j] >= eco.min_speed_mps - 1e-9]
    ends = [j_end] if shortfall_per_mps is None else [j for j in choices if j <= j_end]
    best: list = [math.inf, None, None]

    def stage(vi: float, vj: float):
        a = (vj**2 - vi**2) / (2 * eco.ds_m)
        if not (veh.accel_min_mps2 <= a <= veh.accel_max_mps2):
            return None
        vm = 0.5 * (vi + vj)
        # eq. 1: T = R (m a + F_res), drag at the mean of v^2 over the stage (constant a in space)
        f_res = model.resistance_force_n(vm) - model.drag_k * vm**2 + model.drag_k * 0.5 * (vi**2 + vj**2)
        torque = veh.wheel_radius_m * (veh.mass_kg * a + f_res)
        if not (veh.wheel_torque_min_nm <= torque <= float(model.torque_max_nm(max(vi, vj)))):
            return None
        dt = 2 * eco.ds_m / (vi + vj)
        return dt, (torque / NM_PER_KNM) ** 2 * eco.ds_m**2 + eco.lam * dt**2

    def least_wait(t_end: float, crossings: tuple[tuple[int, float], ...]) -> float | None:
        """The least start wait that puts every crossing in a window and arrives in time."""
        cands = sorted({0.0, *(a0 - t for k, t in crossings for a0, _ in lines[k] if 0.0 < a0 - t <= eco.max_wait_s)})
        for w in cands:
            if t_end + w <= eco.max_travel_time_s + 1e-12 and all(
                    any(a0 - 1e-12 <= t + w <= b0 + 1e-12 for a0, b0 in lines[k]) for k, t in crossings):
                return w
        return None

    def dfs(k, j, t, cost, speeds, crossings, dt_1):
        if cost >= best[0]:
            return  # a wait only adds cost
        if k == n:
            w = least_wait(t, crossings)
            if w is not None and cost + eco.lam * (w * w + 2.0 * w * dt_1) < best[0]:
                best[:] = [cost + eco.lam * (w * w + 2.0 * w * dt_1), speeds, tuple(c + w for _, c in crossings)]
            return
        for jj in (choices if k + 1 < n else ends):
            st = stage(v[j], v[jj])
            if st is None:
                continue
            dt, c = st
            if k + 1 == n and shortfall_per_mps is not None:
                c += shortfall_per_mps * (v[j_end] - v[jj])
            cr = crossings
            if k + 1 in lines:
                cr = (*crossings, (k + 1, t + dt))
            dfs(k + 1, jj, t + dt, cost + c, (*speeds, v[jj]), cr, dt if k == 0 else dt_1)

    dfs(0, 0, 0.0, 0.0, (), (), math.nan)
    return best[0], best[1], best[2]


@pytest.mark.parametrize("max_wait_s", [0.0, 120.0])
@pytest.mark.parametrize(("eta", "offsets"), [(0.0, (6.0, 2.0)), (0.75, (6.0, 2.0)), (0.75, (-4.0, 10.0))])
def test_dp_equals_the_reference_on_two_signals_with_a_chance_constraint(eta, offsets, max_wait_s):
    sc = scenario(eta, offsets, max_wait_s=max_wait_s)
    best, speeds, crossings = reference(sc)
    assert speeds is not None, "the reference problem must be feasible"
    res = EcoPlanner(sc).solve()
    assert res.feasible, res.message
    realised = res.torque_cost + sc.eco.lam * res.time_cost_s2
    assert realised >= best * (1 - 1e-9)  # a feasible trip cannot beat the enumeration
    assert realised == pytest.approx(best, rel=1e-3)
    # the optimum may be tied (a dip one stage earlier or later costs the same on a flat road):
    # the DP's trip must be one of the reference's feasible trips: every crossing in its window
    for c, sig in zip(res.crossings, sc.signals, strict=True):
        w = windows(sig, sc.eco.reliability, sc.eco.yellow_margin_s, 120.0)
        assert any(a - 1e-9 <= c.time_s <= b + 1e-9 for a, b in w), (c, w)
    assert len(res.crossings) == len(crossings) == 2


def test_the_chance_constraint_changes_the_optimum():
    """The case is built so that eta matters: with eta = 0.75 (q = 4 s) the reference trip of
    eta = 0 is no longer allowed, and both the reference and the DP pay for it (without the
    ACC's hold, which alone would already shut the first 2.2 s)."""
    free, _, cross0 = reference(scenario(0.0, (6.0, 2.0), 0.0))
    held, _, cross1 = reference(scenario(0.75, (6.0, 2.0), 0.0))
    assert held > free * (1 + 1e-6)
    w1 = windows(scenario(0.75, (6.0, 2.0)).signals[0], 0.75, 1.0, 120.0, hold_s=0.0)
    assert not all(any(a <= t <= b for a, b in w1) for t in cross0[:1])
    held_plan, free_plan = (EcoPlanner(scenario(eta, (6.0, 2.0), 0.0)).solve() for eta in (0.75, 0.0))
    assert held_plan.cost > free_plan.cost


@pytest.mark.parametrize(("eta", "offsets"), [(0.0, (6.0, 2.0)), (0.75, (6.0, 2.0))])
def test_an_unreachable_terminal_speed_gives_the_reference_optimum_of_the_relaxed_terminal(eta, offsets):
    """With the acceleration bound at 0.5 m/s^2 no trip of the grid gets from 3 to 4.5 m/s in a
    stage (0.56 needed): the terminal speed is out of reach and no exact trip exists (checked by
    the enumeration). The planner then returns the relaxed terminal's plan (module docstring of
    the planner: every speed from v_min to 4.5 m/s may end it, each m/s short costs
    ``TERMINAL_SHORTFALL_S_PER_MPS`` seconds at the initial window slope): feasible, and its
    cost, shortfall included, is the enumeration's optimum of that problem to 0.1 %."""
    sc = scenario(eta, offsets)
    sc = sc.replace(vehicle=dataclasses.replace(sc.vehicle, accel_max_mps2=0.5))
    assert reference(sc)[1] is None  # no trip ends at the terminal speed
    price = TERMINAL_SHORTFALL_S_PER_MPS * PENALTY_PER_LAMBDA * max(sc.eco.lam, LAMBDA_FLOOR)
    best, speeds, crossings = reference(sc, shortfall_per_mps=price)
    assert speeds is not None, "the relaxed reference problem must be feasible"
    res = EcoPlanner(sc).solve()
    assert res.feasible, res.message
    assert res.terminal == "relaxed"
    assert res.target_final_speed_mps == pytest.approx(sc.final_speed_mps)
    assert res.final_speed_mps == pytest.approx(speeds[-1], abs=1e-9)
    assert res.final_speed_mps < sc.final_speed_mps
    realised = res.torque_cost + sc.eco.lam * res.time_cost_s2 + price * (sc.final_speed_mps - res.final_speed_mps)
    assert realised >= best * (1 - 1e-9)
    assert realised == pytest.approx(best, rel=1e-3)
    for c, sig in zip(res.crossings, sc.signals, strict=True):
        w = windows(sig, sc.eco.reliability, sc.eco.yellow_margin_s, 120.0)
        assert any(a - 1e-9 <= c.time_s <= b + 1e-9 for a, b in w), (c, w)
    assert "short of the terminal speed" in res.message
