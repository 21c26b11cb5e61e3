"""The planner's edges (``ecoacc.planning.dp``), each checked against a value written here from
the problem, not from the planner's tables:

- the policy short of the road end with no admissible grid move heads for the terminal speed
  at the constant deceleration that reaches it, clipped to the vehicle's bound, with the torque
  of eq. 1 at the current speed;
- a moved deadline invalidates every stored value: the re-solve equals a fresh planner's;
- an infeasible plan whose crossing windows only the deadline rules out names the deadline, by
  how much, and the fastest compliant arrival;
- the reported wheel energy is the sum of the positive wheel work of the plan's stages.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from test_dp import tiny_scenario

from ecoacc.config.scenario import Pmf, SignalConfig, load_scenario
from ecoacc.errors import ConfigError
from ecoacc.models.signals import SignalForecast
from ecoacc.planning.dp import MAX_ESCALATIONS, PENALTY_ESCALATION, EcoPlanner, PlannerState

G_MPS2 = 9.81
J_PER_KWH = 3.6e6


@pytest.fixture(scope="module")
def tiny():
    # 60 m, one signal at 30 m green [0, 18) of every 30 s, terminal speed 4 m/s, limit 6 m/s
    return tiny_scenario(load_scenario("arcadia"), window_s=(30.0, 10.0, 0.0), dt_s=0.25)


def _torque_nm(sc, a_mps2, v_mps):
    """Eq. 1 inverted on a flat road: R_w (m a + m g (C_r1 + C_r2 v) + rho C_d A v^2 / 2)."""
    veh = sc.vehicle
    resist = veh.mass_kg * G_MPS2 * (veh.rolling_coef + veh.rolling_coef_speed_spm * v_mps) \
        + 0.5 * veh.air_density_kgpm3 * veh.drag_coef * veh.frontal_area_m2 * v_mps**2
    return veh.wheel_radius_m * (veh.mass_kg * a_mps2 + resist)


@pytest.mark.parametrize("s_m, v_mps", [(58.0, 6.0), (59.5, 5.0), (58.0, 0.5)])
def test_short_of_the_end_without_a_grid_move_the_policy_heads_for_the_terminal_speed(tiny, s_m, v_mps):
    """2 m or 0.5 m from the end at 6 or 5 m/s (terminal 4 m/s: -5 and -9 m/s^2 needed, the
    bound is -2.5), or at 0.5 m/s (+3.9 needed, the bound +2): the acceleration is the clipped
    (v_end^2 - v^2) / 2d, the torque that of eq. 1 at v."""
    pol = EcoPlanner(tiny).solve().policy
    veh, v_end = tiny.vehicle, tiny.final_speed_mps
    a = (v_end**2 - v_mps**2) / (2.0 * (tiny.road.length_m - s_m))
    a = min(max(a, veh.accel_min_mps2), veh.accel_max_mps2)
    assert a in (veh.accel_min_mps2, veh.accel_max_mps2)  # the case is one without a grid move
    target, accel, torque = pol.control(s_m, v_mps, 10.0)
    assert target == pytest.approx(v_end, abs=1e-12)
    assert accel == pytest.approx(a, abs=1e-12)
    assert torque == pytest.approx(_torque_nm(tiny, a, v_mps), rel=1e-9)


def test_a_moved_deadline_invalidates_every_stored_value(tiny):
    """Solved with 60 s, then told 12 s (the fastest grid trip arrives at 12.0 s, so it binds)
    or 11 s (infeasible): the re-solve equals a fresh planner's with that deadline, cost and
    plan. The time budget moves the deadline this way between re-solves."""
    for t_f in (12.0, 11.0):
        moved = EcoPlanner(tiny)
        first = moved.solve()
        moved._set_deadline(t_f)
        again = moved.solve()
        fresh = EcoPlanner(tiny.with_eco(max_travel_time_s=t_f)).solve()
        assert again.cost == pytest.approx(fresh.cost, rel=1e-12)
        assert again.feasible == fresh.feasible
        np.testing.assert_allclose(again.trajectory.v_mps, fresh.trajectory.v_mps, atol=1e-12)
        assert again.cost != pytest.approx(first.cost, rel=1e-3)  # the deadline did bind


def test_arriving_exactly_at_the_deadline_is_feasible(tiny):
    """The fastest grid trip arrives at 12.0 s: with the deadline 12.0 s the plan is feasible."""
    res = EcoPlanner(tiny.with_eco(max_travel_time_s=12.0)).solve()
    assert res.feasible, res.message
    assert res.travel_time_s == pytest.approx(12.0, abs=1e-9)


def test_a_replan_within_a_metre_of_the_end_still_reaches_it(tiny):
    """From 0.5 m short of the end at the terminal speed: one move to the end, at the end."""
    res = EcoPlanner(tiny).solve(PlannerState(s_m=59.5, v_mps=4.0, t_s=20.0))
    assert res.feasible, res.message
    assert res.trajectory.s_m[-1] == pytest.approx(60.0, abs=1e-9)
    assert res.travel_time_s == pytest.approx(0.5 / 4.0, rel=1e-6)


def test_no_admissible_control_is_the_only_finding_even_past_the_deadline(tiny):
    """At 30 m/s on a 6 m/s road at t = 100 s (past the 60 s deadline): no grid speed is
    reachable within the brake bound, so the plan stops there; it is reported as that alone,
    not also as a missed deadline (the state, not the plan, is late)."""
    res = EcoPlanner(tiny).solve(PlannerState(s_m=0.0, v_mps=30.0, t_s=100.0))
    assert not res.feasible
    assert [v.constraint for v in res.violations] == ["no_admissible_control"]


def test_windows_only_the_deadline_rules_out_are_reported_as_the_deadline(tiny):
    """The signal at 30 m red over [2, 40) s (green 20 s of a 60 s cycle from 40 s), deadline
    30 s: no plan crosses on green in time. The result is infeasible, its first violation is the
    deadline, by the fastest compliant arrival less 30 s; that arrival is at least 40 s (the
    green) + 30 m / 6 m/s = 45 s, and at most 90 s (across by the green's end at 60 s, then
    30 m at no less than the 1 m/s minimum speed); the message gives it to 0.1 s."""
    sig = SignalConfig(position_m=30.0, cycle_s=60.0, red_s=38.0, yellow_s=2.0, offset_s=40.0,
                       queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))
    sc = tiny.replace(signals=(sig,)).with_eco(max_travel_time_s=30.0)
    res = EcoPlanner(sc).solve()
    assert not res.feasible
    first = res.violations[0]
    assert first.constraint == "deadline"
    arrival = 30.0 + first.amount
    assert 45.0 - 1e-6 <= arrival <= 90.0
    m = re.match(r"infeasible: max_travel_time_s = 30\.0 s is earlier than the fastest arrival that respects "
                 r"every crossing window \((\d+\.\d) s\); ", res.message)
    assert m is not None, res.message
    assert float(m.group(1)) == pytest.approx(arrival, abs=0.05)
    windows = [v for v in res.violations[1:] if v.constraint == "window"]
    assert windows  # the original finding is kept, at the stop line, by the time outside the window
    for v in windows:
        assert v.position_m == pytest.approx(30.0, abs=1e-9)
        crossing = next(c for c in res.crossings if c.window is None)
        # the windows: each green and its yellow up to yellow_margin_s before the red, eta = 0
        end = 2.0 - sc.eco.yellow_margin_s
        outside = min(abs(crossing.time_s - w) for w in (end, 40.0, 60.0 + end))  # [-20, end), [40, 60 + end)
        assert v.amount == pytest.approx(outside, abs=1e-6) and v.amount > 0.0


def test_windows_the_deadline_does_not_rule_out_are_not_blamed_on_it(tiny):
    """The same signal, deadline 55 s (after the fastest compliant arrival): if the plan is
    feasible nothing is diagnosed; the diagnosis never adds a deadline violation whose arrival
    is within the deadline."""
    sig = SignalConfig(position_m=30.0, cycle_s=60.0, red_s=38.0, yellow_s=2.0, offset_s=40.0,
                       queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))
    res = EcoPlanner(tiny.replace(signals=(sig,)).with_eco(max_travel_time_s=55.0)).solve()
    assert res.feasible, res.message
    assert res.crossings[0].time_s >= 40.0 - 1e-6


@pytest.mark.parametrize("make", ["tiny", "arcadia"])
def test_reported_energy_is_the_sum_of_the_stages_positive_work(tiny, make):
    """sum over stages of max(T_k, 0) ds_k / R_w, from the plan's own stage torques, to 1e-9
    (the same numbers summed in another order): a constant offset or a lost stage shows."""
    sc = tiny if make == "tiny" else load_scenario("arcadia")
    plan = EcoPlanner(sc).solve()
    assert plan.feasible
    tr = plan.trajectory
    work_j = np.sum(np.maximum(tr.wheel_torque_nm[:-1], 0.0) * np.diff(tr.s_m)) / sc.vehicle.wheel_radius_m
    assert work_j > 0.0
    assert plan.wheel_energy_kwh * J_PER_KWH == pytest.approx(work_j, rel=1e-9)


@pytest.fixture(scope="module")
def arcadia():
    return load_scenario("arcadia")


def _same_plan(a, b, cost_rel=1e-9):
    assert a.feasible == b.feasible
    assert a.wheel_energy_kwh == pytest.approx(b.wheel_energy_kwh, rel=1e-12)
    assert a.cost == pytest.approx(b.cost, rel=cost_rel)
    np.testing.assert_allclose(a.trajectory.v_mps, b.trajectory.v_mps, atol=1e-9)
    np.testing.assert_allclose(a.trajectory.t_s, b.trajectory.t_s, atol=1e-6)


def test_a_changed_far_signal_is_seen_by_a_resolve_from_the_same_state(arcadia):
    """Re-solved from the start with the last signal's green onset moved to 5 s after the first
    plan crossed it (every time range still covered, so only the windows' signatures can tell):
    the plan equals a fresh planner's with that forecast, and differs from the first plan."""
    sc = arcadia.with_eco(trade_off="lambda")
    planner = EcoPlanner(sc)
    first = planner.solve()
    last = sc.signals[-1]
    cross = next(c for c in first.crossings if c.signal_index == len(sc.signals) - 1)
    n = math.floor((cross.time_s - last.offset_s) / last.cycle_s)
    fcs = [SignalForecast(s) for s in sc.signals]
    fcs[-1] = SignalForecast(last, known_onsets_s=((n, cross.time_s + 5.0),))
    again = planner.solve(None, fcs)
    fresh = EcoPlanner(sc).solve(None, fcs)
    _same_plan(again, fresh)
    assert again.cost != pytest.approx(first.cost, rel=1e-6)


def test_a_state_outside_the_stored_time_ranges_is_recomputed(arcadia):
    """Re-solved from 900 m at 30 s (earlier than any trip from the start can be there, so
    outside the time ranges the first solve stored and wider than its value rows: the rows are
    reallocated): the plan equals a fresh planner's from that state, and the reallocated value
    function is again the float32 array of (n_stages + 1) rows the memory budget counts."""
    sc = arcadia.with_eco(trade_off="lambda")
    planner = EcoPlanner(sc)
    planner.solve()
    width = planner._V.shape[2]
    early = PlannerState(900.0, 12.0, 30.0)
    again = planner.solve(early)
    _same_plan(again, EcoPlanner(sc).solve(early))
    V = planner._V
    assert V.shape[2] > width  # the path that reallocates was taken
    assert V.dtype == np.float32 and V.shape[:2] == (again.grid_info["n_stages"] + 1, again.grid_info["n_speeds"])


def test_an_earlier_state_than_the_stored_ranges_is_recomputed(arcadia):
    """Solved first from 900 m at 200 s, then from 900 m at 120 s: the second state's time
    ranges start before the stored ones (no row is reallocated: the rows are as wide as from the
    start of the road), so the stages must be recomputed; the plan equals a fresh planner's.
    Without branch and bound (``prune=False``): with it, a stale value also makes the pruned plan
    miss its bound, and the full re-solve that follows would hide a missed recomputation."""
    sc = arcadia.with_eco(trade_off="lambda")
    planner = EcoPlanner(sc, prune=False)
    width = planner._V.shape[2]
    planner.solve(PlannerState(900.0, 12.0, 200.0))
    early = PlannerState(900.0, 12.0, 120.0)
    again = planner.solve(early)
    assert planner._V.shape[2] == width and again.computed_stages > 1
    # the same plan; the DP value at the start to 1e-5 (measured 2e-6): the first solve raised
    # the penalty slope once (kept for re-solves), which enters the value through the
    # interpolation at window edges, not the plan
    _same_plan(again, EcoPlanner(sc, prune=False).solve(early), cost_rel=1e-5)


@pytest.mark.parametrize("lam", [0.01, 50.0])
def test_the_range_pruning_is_exact(arcadia, lam):
    """Branch and bound prunes time ranges with a coarse plan's cost: at a small and a large
    lambda the plan equals the unpruned planner's."""
    sc = arcadia.with_eco(trade_off="lambda")
    _same_plan(EcoPlanner(sc, lam=lam).solve(), EcoPlanner(sc, lam=lam, prune=False).solve())


@pytest.mark.parametrize("corridor, coarse_step", [(None, 0.6), (2, 13.6 / 23), (7, 16.6 / 28)])
def test_the_range_pruning_is_exact_for_the_fastest_pass(arcadia, corridor, coarse_step):
    """The pruning is tightest at lambda = 1000 (the time budget's fastest pass), where it counts
    what every stage still to go costs at least (``lambda dt_min^2`` each) against the bound: on
    arcadia and two graded corridors of the benchmark its plan equals the unpruned planner's,
    and it computes fewer cells than the Cauchy-Schwarz cap alone would. The corridors end at
    their limits, 13.6 and 16.6 m/s, not multiples of the coarse pre-solve's usual 0.6 m/s step:
    every speed grid ends on the road's highest limit, so the coarse grid's step is the largest
    at most 0.6 m/s that ends there (0.591 and 0.593 m/s) and its terminal speed is the fine
    grid's."""
    from ecoacc.experiments.corridors import corridor_set
    from ecoacc.planning.grid import speed_grid_step_mps

    sc = arcadia if corridor is None else corridor_set(arcadia, corridor + 1, 2019)[corridor]
    assert corridor is None or sc.road.grade is not None
    sc = sc.with_eco(trade_off="lambda")
    pruned = EcoPlanner(sc, lam=1000.0)
    plan = pruned.solve()
    _same_plan(plan, EcoPlanner(sc, lam=1000.0, prune=False).solve())
    assert pruned._coarse.scenario.eco.dv_mps == pytest.approx(3 * sc.eco.dv_mps, rel=1e-12)
    assert speed_grid_step_mps(pruned._coarse.scenario) == pytest.approx(coarse_step, rel=1e-12)
    # the cap without the stages to go: t0 + sqrt(bound k / lambda), the same bound
    bound = pruned._cost_bound(None, None)
    lo, hi, _, _ = pruned._ranges(0, 0.0, bound)
    lo_all, hi_all, _, _ = pruned._ranges(0, 0.0, None)
    k = np.arange(1, len(hi))
    cs_cells = np.ceil(np.sqrt(bound * k / 1000.0) / pruned.dt_grid) + 2
    assert np.all(hi[1:] <= np.maximum(np.minimum(cs_cells, hi_all[1:]), lo[1:] + 1))
    assert np.sum(hi[1:] < np.minimum(cs_cells, hi_all[1:])) > len(k) // 2
    assert np.sum(hi - lo) < 0.6 * np.sum(hi_all - lo_all)


def test_a_coarse_pre_solve_that_misses_a_window_escalates_its_slope_for_the_bound(arcadia):
    """Corridor 2 of the benchmark at lambda = 1000: the coarse pre-solve (1 s time cells) misses
    a window by 1.4 s with the slope it starts with. The bound escalates the coarse slope as a
    solve escalates the fine one, and still only prunes: the plan is the unpruned planner's and
    within the bound."""
    from ecoacc.experiments.corridors import corridor_set

    sc = corridor_set(arcadia, 3, 2019)[2].with_eco(trade_off="lambda", reliability=0.8)
    pruned = EcoPlanner(sc, lam=1000.0)
    coarse = pruned._coarse_planner()
    slope = coarse.penalty
    first = coarse._solve_once(None, None, None)
    assert not first.feasible and {v.constraint for v in first.violations} == {"window"}
    bound = pruned._cost_bound(None, None)
    assert bound is not None and coarse.penalty > slope
    plan = pruned.solve()
    assert plan.feasible and pruned._realised(plan) <= bound
    _same_plan(plan, EcoPlanner(sc, lam=1000.0, prune=False).solve())


def test_the_value_function_is_the_float32_array_the_memory_budget_counts(tiny):
    """(n_stages + 1) x n_speeds x width float32 cells (``planning.budget``: 4 bytes a cell),
    as grid_info reports it."""
    planner = EcoPlanner(tiny)
    gi = planner.solve().grid_info
    V = planner._V
    assert V.dtype == np.float32 and V.shape[:2] == (gi["n_stages"] + 1, gi["n_speeds"])
    assert gi["value_function_mb"] == pytest.approx(V.size * 4 / 1e6, rel=1e-12)


def test_a_policy_of_an_earlier_solve_refuses_to_answer(tiny):
    planner = EcoPlanner(tiny)
    old = planner.solve().policy
    planner.solve(PlannerState(s_m=10.0, v_mps=3.0, t_s=4.0))
    with pytest.raises(RuntimeError, match="stale Policy"):
        old.control(20.0, 3.0, 6.0)


@pytest.mark.parametrize("state, field, value, allowed", [
    (PlannerState(0.0, 1.0, math.inf), "state.t_s", math.inf, "a finite number"),
    (PlannerState(0.0, -1.0, 0.0), "state.v_mps", -1.0, "a speed >= 0"),
])
def test_a_bad_state_names_the_field_the_value_and_what_is_allowed(tiny, state, field, value, allowed):
    with pytest.raises(ConfigError) as e:
        EcoPlanner(tiny).solve(state)
    assert (e.value.field, e.value.value, e.value.allowed) == (field, value, allowed)


def test_a_wrong_number_of_forecasts_is_named(tiny):
    with pytest.raises(ConfigError) as e:
        EcoPlanner(tiny).solve(None, [])
    assert (e.value.field, e.value.value, e.value.allowed) == ("forecasts", 0, "one forecast per signal (1)")


def test_a_bad_trade_off_is_named(tiny):
    with pytest.raises(ConfigError) as e:
        EcoPlanner(tiny, trade_off="fastest")
    assert e.value.field == "trade_off" and e.value.value == "fastest" and "'time-budget'" in e.value.allowed


@pytest.mark.parametrize("kwargs, field, value, allowed", [
    ({"reliability": 1.5}, "reliability", 1.5, "a number in [0, 1]"),
    ({"dt_s": 0.0}, "dt_s", 0.0, "a number in (0, 10]"),
])
def test_a_bad_planner_option_names_the_field_the_value_and_what_is_allowed(tiny, kwargs, field, value, allowed):
    with pytest.raises(ConfigError) as e:
        EcoPlanner(tiny, **kwargs)
    assert (e.value.field, e.value.value, e.value.allowed) == (field, value, allowed)


def test_a_state_that_stays_infeasible_raises_the_window_slope_once_and_no_further(tiny):
    """At 25 m, 6 m/s, t = 19 s: the red from 18 s cannot be stopped for in 5 m (3.6 m/s^2
    needed, the brake bound 2.5), so every re-plan from there violates the window. The first
    solve escalates the slope PENALTY_ESCALATION ** MAX_ESCALATIONS-fold, and re-plans that stay
    infeasible raise it no further (it grew by that factor at every re-plan, to float32
    overflow, and every later plan carried its interpolation bias)."""
    planner = EcoPlanner(tiny)
    slope0 = planner.penalty
    state = PlannerState(s_m=25.0, v_mps=6.0, t_s=19.0)
    escalations = []
    for _ in range(3):
        res = planner.solve(state)
        assert not res.feasible
        assert [v.constraint for v in res.violations] == ["window"]
        escalations.append(res.grid_info["penalty_escalations"])
    assert escalations == [MAX_ESCALATIONS, 0, 0]
    assert planner.penalty == pytest.approx(slope0 * PENALTY_ESCALATION**MAX_ESCALATIONS, rel=1e-12)


def test_a_repeated_deadline_diagnosis_equals_a_fresh_planners(tiny):
    """The diagnosis's planner is built once per planner and re-solved: the same planner asked
    at 30 s, then at 20 s (moved deadline), then again at 30 s names the same fastest compliant
    arrival as a fresh planner at each deadline, to 1e-9 s."""
    sig = SignalConfig(position_m=30.0, cycle_s=60.0, red_s=38.0, yellow_s=2.0, offset_s=40.0,
                       queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))
    sc = tiny.replace(signals=(sig,)).with_eco(max_travel_time_s=30.0)
    kept = EcoPlanner(sc)
    for t_f in (30.0, 20.0, 30.0):
        kept._set_deadline(t_f)
        again = kept.solve()
        fresh = EcoPlanner(sc.with_eco(max_travel_time_s=t_f)).solve()
        assert again.violations[0].constraint == fresh.violations[0].constraint == "deadline"
        assert t_f + again.violations[0].amount == pytest.approx(t_f + fresh.violations[0].amount, abs=1e-9)


@pytest.mark.parametrize("n_moves", [0, 1, 2, 5])
def test_the_relaxation_of_a_row_is_the_minimum_over_its_moves(n_moves):
    """The backward pass's row relaxation (moves into one row of stage k + 1, each a time shift
    by q cells plus a fraction f and a cost c) alternates between two buffers: whichever holds
    the result, it is the elementwise minimum of the old row and every interpolated move, exactly
    (numpy in float32 as the oracle), for an even, an odd and no move at all."""
    from ecoacc.planning.kernel import _relax_many

    rng = np.random.default_rng(n_moves)
    nxt = rng.uniform(0.0, 100.0, 4000).astype(np.float32)
    m0, m1 = 7, 311
    buf = rng.uniform(0.0, 150.0, 400).astype(np.float32)
    other = np.full(400, np.nan, dtype=np.float32)
    offs = rng.integers(0, 3000, n_moves).astype(np.int64)
    cfs = rng.uniform(0.0, 50.0, n_moves).astype(np.float32)
    fs = rng.uniform(0.0, 1.0, n_moves).astype(np.float32)
    expected = buf[m0:m1].copy()
    m = np.arange(m0, m1)
    for q, c, f in zip(offs, cfs, fs, strict=True):
        g = np.float32(1.0) - f
        expected = np.minimum(expected, c + g * nxt[m + q] + f * nxt[m + q + 1])
    swapped = _relax_many(buf, other, nxt, m0, m1, offs, cfs, fs, n_moves)
    assert swapped == (n_moves % 2 == 1)
    np.testing.assert_allclose((other if swapped else buf)[m0:m1], expected, rtol=2e-7)
