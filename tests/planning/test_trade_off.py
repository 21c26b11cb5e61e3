"""The time budget (eco.trade_off = "time-budget") and the usable yellow (eco.yellow_margin_s).

Facts checked: the fastest pass is no slower than any plan; the energy pass arrives within the
budget and is no worse on eq. 4 than the fastest plan (which is feasible for it); a small lambda
that picks a whole green window later in lambda mode is held to the budget; a re-solve behind
schedule moves the deadline and stays feasible, news that makes the trip faster moves it earlier;
a window ends ``yellow_margin_s`` before red.
"""

from __future__ import annotations

import pytest

from ecoacc.config.scenario import Pmf, RoadConfig, SignalConfig, load_scenario
from ecoacc.errors import ConfigError
from ecoacc.models.signals import SignalForecast, SignalTimeline
from ecoacc.planning.dp import BUDGET_TOL_S, EcoPlanner, PlannerState

DT_TOL_S = 0.5  # [s] two time-grid cells: the DP's arrival times are exact, its choices on a 0.25 s grid


@pytest.fixture(scope="module")
def arcadia():
    return load_scenario("arcadia")


def _cost(res, lam):
    return res.torque_cost + lam * res.time_cost_s2


def test_budget_holds_a_small_lambda_to_the_fastest_window(arcadia):
    """lambda = 0.1 crosses the last lines one green later (288 s) in lambda mode; with the
    3 % budget the plan arrives within 3 % of the fastest and beats the fastest plan on eq. 4."""
    slow = EcoPlanner(arcadia, lam=0.1, trade_off="lambda").solve()
    fast = EcoPlanner(arcadia, lam=1000.0, trade_off="lambda").solve()
    budget = EcoPlanner(arcadia, lam=0.1, trade_off="time-budget").solve()
    assert slow.feasible and fast.feasible and budget.feasible
    assert budget.trade_off == "time-budget"
    limit = budget.fastest_travel_time_s * (1.0 + arcadia.eco.max_delay_pct / 100.0)
    assert budget.fastest_travel_time_s == pytest.approx(fast.travel_time_s, abs=1e-6)
    assert budget.deadline_s == pytest.approx(limit, abs=1e-6)
    assert budget.travel_time_s <= limit + 1e-6
    assert slow.travel_time_s > limit + 10.0  # the budget binds: lambda mode is a window later
    # the fastest plan is a feasible plan of the energy pass: the optimum cannot be worse on eq. 4
    assert _cost(budget, 0.1) <= _cost(fast, 0.1) * (1.0 + 1e-3)
    assert budget.wheel_energy_kwh < fast.wheel_energy_kwh


@pytest.mark.parametrize("lam", [0.1, 10.0, 50.0])
def test_the_fastest_pass_is_no_slower_than_any_plan(arcadia, lam):
    res = EcoPlanner(arcadia, lam=lam, trade_off="lambda").solve()
    fast = EcoPlanner(arcadia, trade_off="time-budget").solve()
    assert fast.fastest_travel_time_s <= res.travel_time_s + DT_TOL_S


def test_a_resolve_behind_schedule_moves_the_deadline_and_stays_feasible(arcadia):
    planner = EcoPlanner(arcadia)
    first = planner.solve()
    assert first.feasible
    # 60 s late at 1 km, crawling: the first deadline cannot be met any more
    late = PlannerState(s_m=1000.0, v_mps=3.0, t_s=first.trajectory.t_s[100] + 60.0)
    res = planner.solve(late)
    assert res.feasible, res.message
    assert res.deadline_s > first.deadline_s
    arrival = late.t_s + res.travel_time_s
    assert arrival <= res.deadline_s + 1e-6
    assert res.deadline_s == pytest.approx(
        late.t_s + max(res.fastest_travel_time_s * (1 + arcadia.eco.max_delay_pct / 100),
                       res.fastest_travel_time_s + BUDGET_TOL_S), abs=1e-6)


QUEUED_SIGNAL = SignalConfig(  # green [20, 47), yellow [47, 50), red [50, 80); learned queue delay 25 s
    position_m=100.0, cycle_s=60.0, red_s=30.0, yellow_s=3.0, offset_s=20.0,
    queue_delay_s=Pmf(values=(25.0,), probs=(1.0,)))


def test_news_that_makes_the_trip_faster_sets_the_deadline_again(arcadia):
    """From rest 100 m before a line that turns green at 20 s, the learned queue delay (25 s)
    opens its window at 45 s; the radar then shows the lane empty (a seen queue delay of 0:
    the window opens at the ACC's hold). The fastest arrival moves about 20 s earlier, and the
    deadline with it, to the budget from there (not the first deadline, which would hand the
    energy pass those 20 s as slack); a re-solve without news from a state on that plan keeps
    it (the budget is not granted again)."""
    sc = arcadia.replace(road=RoadConfig(length_m=500.0, speed_limit_mps=15.0), signals=(QUEUED_SIGNAL,)).with_eco(
        max_travel_time_s=200.0)
    planner = EcoPlanner(sc)
    first = planner.solve(PlannerState(0.0, 0.0, 0.0), [SignalForecast(QUEUED_SIGNAL)])
    assert first.feasible and first.crossings[0].time_s >= 45.0 - 1e-6
    seen = [SignalForecast(QUEUED_SIGNAL, seen_queue_s=0.0, seen_at_s=0.2)]
    state = PlannerState(0.0, 0.0, 0.2)
    res = planner.solve(state, seen)
    assert res.feasible, res.message
    earliest = state.t_s + res.fastest_travel_time_s
    assert earliest < first.deadline_s - 15.0  # the news: about 20 s earlier
    budget = max(res.fastest_travel_time_s * sc.eco.max_delay_pct / 100.0, BUDGET_TOL_S)
    assert res.deadline_s == pytest.approx(earliest + budget, abs=1e-6)
    assert state.t_s + res.travel_time_s <= res.deadline_s + 1e-6
    assert res.crossings[0].time_s < 45.0
    # from the plan's own states the deadline stays where it is (then the budget's 1 s floor:
    # a plan that spends its slack early has less than a second of it left two thirds on)
    tr = res.trajectory
    for k in (2, 5):
        on_plan = PlannerState(float(tr.s_m[k]), float(tr.v_mps[k]), float(tr.t_s[k]))
        assert planner.solve(on_plan, seen).deadline_s == res.deadline_s


def test_a_bad_trade_off_names_the_field(arcadia):
    with pytest.raises(ConfigError, match="trade_off"):
        EcoPlanner(arcadia, trade_off="fastest")


# -- yellow -----------------------------------------------------------------------------------
YELLOW_SIGNAL = SignalConfig(  # green [0, 22.5), yellow [22.5, 26.5), red [26.5, 60)
    position_m=300.0, cycle_s=60.0, red_s=33.5, yellow_s=4.0, offset_s=0.0,
    queue_delay_s=Pmf(values=(0.0,), probs=(1.0,)))


def yellow_scenario(margin_s: float = 1.0):
    """From rest, the line at 300 m is reached at about 23.8 s at the earliest (2 m/s^2 to
    15 m/s): after the green, inside the yellow, before red less the margin."""
    base = load_scenario("arcadia")
    return base.replace(road=RoadConfig(length_m=600.0, speed_limit_mps=15.0), signals=(YELLOW_SIGNAL,)).with_eco(
        yellow_margin_s=margin_s, max_travel_time_s=150.0)


@pytest.mark.parametrize("margin", [0.0, 1.0, 2.5, 4.0, 6.0])
def test_a_window_ends_the_margin_before_red(margin):
    w = SignalForecast(YELLOW_SIGNAL).crossing_windows(0.0, 100.0, 0.0, margin)
    tl = SignalTimeline(YELLOW_SIGNAL)
    red_onset = tl.green_end_s(0) + YELLOW_SIGNAL.yellow_s
    assert w[0, 1] == pytest.approx(max(red_onset - margin, tl.green_end_s(0)), abs=1e-9)
    assert SignalForecast(YELLOW_SIGNAL).crossing_windows(0.0, 100.0, 0.0)[0, 1] == pytest.approx(22.5)


def test_the_plan_takes_the_yellow_it_can_reach():
    res = EcoPlanner(yellow_scenario(1.0)).solve()
    assert res.feasible, res.message
    (c,) = res.crossings
    assert 22.5 <= c.time_s <= 26.5 - 1.0 + 1e-6  # on yellow, at least the margin before red
    # without usable yellow the plan waits for the next green at 60 s
    (c0,) = EcoPlanner(yellow_scenario(4.0)).solve().crossings
    assert c0.time_s >= 60.0 - 1e-6
