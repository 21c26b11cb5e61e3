"""The built-in actuated signal controller (``ecoacc.models.actuated``), checked against its
rules written here from the actuation data, not from the controller's code:

- gap-out against a scan of a 1 ms grid;
- every realised cycle of a fully actuated and of a coordinated-actuated signal obeys the
  rules (minimum and maximum greens, gap-out only after a gap of the passage time, max timer
  from the call, rest in green without a call; yield point, force-off, early return), on
  random actuation streams of several flows;
- the broadcast timing brackets the true change at every 0.1 s (min <= true <= max, likely
  within), exact in the yellow and the clearance;
- the expected gap-out time matches the mean of 4,000 side greens to 3 standard errors;
- bad actuation settings name the field; the same seed gives the same timing.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ecoacc.config.scenario import ActuationConfig, SignalConfig, load_scenario
from ecoacc.errors import ConfigError
from ecoacc.models.actuated import ActuatedTimeline, expected_gap_out_s, gap_out_s
from ecoacc.models.signals import Phase

SHEET = dict(position_m=100.0, cycle_s=90.0, red_s=38.0, yellow_s=4.0, offset_s=7.0)  # green 48 s
TOL = 1e-9


def _signal(control, **act):
    return SignalConfig(**SHEET, control=control, actuation=ActuationConfig(**act))


def _streams(seed, main_vph, side_vph, t0=-600.0, t1=4000.0):
    rng = np.random.default_rng(seed)
    out = []
    for f in (main_vph, side_vph):
        out.append(np.sort(rng.uniform(t0, t1, size=rng.poisson(f / 3600.0 * (t1 - t0)))))
    return out


def _any_in(stream, a, b):
    """An actuation in the open interval (a, b)."""
    return bool(np.any((stream > a + TOL) & (stream < b - TOL)))


@pytest.mark.parametrize("seed", range(4))
def test_gap_out_is_the_first_time_with_a_gap_of_the_passage_time(seed):
    rng = np.random.default_rng(seed)
    acts = np.sort(rng.uniform(0.0, 60.0, size=40))
    for earliest in (0.0, 5.0, 17.3, 30.0):
        got = gap_out_s(acts, earliest, 2.0)
        grid = np.arange(earliest, 200.0, 0.001)
        inside = np.searchsorted(acts, grid, side="left") - np.searchsorted(acts, grid - 2.0, side="right")
        first = grid[np.flatnonzero(inside == 0)[0]]  # no actuation in (t - 2, t)
        assert got == pytest.approx(first, abs=0.0011)


FLOWS = [(600.0, 300.0), (1500.0, 100.0), (200.0, 900.0), (0.0, 0.0)]


@pytest.mark.parametrize("main_vph, side_vph", FLOWS)
@pytest.mark.parametrize("seed", range(3))
def test_fully_actuated_cycles_obey_the_rules(seed, main_vph, side_vph):
    sig = _signal("actuated", passage_s=2.5)
    a = sig.actuated_times()
    main, side = _streams(seed, main_vph, side_vph)
    tl = ActuatedTimeline(sig, main, side, -600.0, 3000.0)
    Y, clr, p = sig.yellow_s, a["side_clearance_s"], a["passage_s"]
    last_side_end = -600.0
    for c in tl.cycles:
        calls = side[side >= last_side_end - TOL]
        if not math.isfinite(c.g_end):  # resting: no side call before the horizon
            assert calls.size == 0 or calls[0] > 3000.0 - 1.0 or side_vph == 0.0
            break
        call = calls[0]
        assert c.g_end - c.g_on >= a["min_green_s"] - TOL
        assert c.g_end >= call - TOL  # never ends before a conflicting call
        max_out = max(c.g_on, call) + a["max_green_s"]
        assert c.g_end <= max_out + TOL
        if c.g_end < max_out - TOL:  # gapped out: a gap of p, the last actuation p before it
            assert not _any_in(main, c.g_end - p, c.g_end)
        s_on = c.g_end + Y
        side_len = c.s_end - s_on
        assert a["side_min_green_s"] - TOL <= side_len <= a["side_max_green_s"] + TOL
        if side_len < a["side_max_green_s"] - TOL:
            assert not _any_in(side, c.s_end - p, c.s_end)
        if side_len > a["side_min_green_s"] + TOL and c.s_end < s_on + a["side_max_green_s"] - TOL:
            assert np.any(np.abs(side - (c.s_end - p)) < 1e-9)  # extended by that actuation
        assert c.next_g_on == pytest.approx(c.s_end + clr, abs=TOL)
        assert tl.phase_at(c.g_on) == Phase.GREEN and tl.phase_at(c.g_end) == Phase.YELLOW
        assert tl.phase_at(s_on) == Phase.RED and tl.phase_at(c.next_g_on - 1e-6) == Phase.RED
        last_side_end = c.s_end
    if side_vph == 0.0:
        assert len(tl.cycles) == 1 and tl.phase_at(2500.0) == Phase.GREEN  # rests in green


@pytest.mark.parametrize("main_vph, side_vph", FLOWS)
@pytest.mark.parametrize("seed", range(3))
def test_coordinated_cycles_keep_the_sheet_schedule_as_their_latest(seed, main_vph, side_vph):
    sig = _signal("coordinated")
    a = sig.actuated_times()
    main, side = _streams(seed, main_vph, side_vph)
    tl = ActuatedTimeline(sig, main, side, -600.0, 3000.0)
    C, G, Y, clr, p = sig.cycle_s, sig.green_s, sig.yellow_s, a["side_clearance_s"], a["passage_s"]
    served = 0
    for c in tl.cycles[1:]:
        if not math.isfinite(c.g_end):
            break
        # the cycle of this green: the first sheet onset T_n at or after its onset
        n = math.ceil((c.g_on - SHEET["offset_s"]) / C - 1e-9)
        t_n = SHEET["offset_s"] + n * C
        assert c.g_on <= t_n + TOL  # early return or on schedule, never late
        k = math.floor((c.g_end - SHEET["offset_s"]) / C + 1e-9)  # the cycle whose yield ends it
        t_k = SHEET["offset_s"] + k * C
        assert c.g_end >= t_k + G - TOL  # not before the yield point
        force_off = t_k + C - clr
        assert c.g_end + Y + a["side_min_green_s"] <= force_off + TOL  # room for the side minimum
        assert c.s_end <= force_off + TOL and c.next_g_on <= t_k + C + TOL
        side_len = c.s_end - (c.g_end + Y)
        assert side_len >= a["side_min_green_s"] - TOL
        if c.s_end < force_off - TOL and side_len < a["side_max_green_s"] - TOL:
            assert not _any_in(side, c.s_end - p, c.s_end)  # early return only by a gap-out
        served += 1
    if side_vph > 0.0:
        assert served > 20
    if side_vph == 0.0:
        assert tl.phase_at(2500.0) == Phase.GREEN


@pytest.mark.parametrize("control", ["actuated", "coordinated"])
@pytest.mark.parametrize("seed", range(3))
def test_the_broadcast_timing_brackets_the_true_change(control, seed):
    sig = _signal(control)
    tl = ActuatedTimeline.sample(sig, np.random.default_rng(seed), 0.0, 2000.0)
    checked = wide = 0
    for t in np.arange(0.0, 1800.0, 0.1):
        true = tl.time_to_change_s(t)
        lo, hi, likely = tl.spat_timing(t)
        assert lo >= 0.0
        if not math.isfinite(true):
            assert math.isnan(hi)
            continue
        assert lo <= true + 1e-6, (t, lo, true)
        if not math.isnan(hi):
            assert true <= hi + 1e-6, (t, hi, true)
            wide += hi > lo + 1.0
        if not math.isnan(likely):
            assert lo - 1e-9 <= likely <= (hi if not math.isnan(hi) else math.inf) + 1e-9
        phase = tl.phase_at(t)
        if phase == Phase.YELLOW:
            assert lo == hi == likely == pytest.approx(true, abs=1e-6)
        checked += 1
    assert checked > 15_000 and wide > 1000  # the bracket is used, not collapsed


def test_the_expected_gap_out_is_the_mean_side_extension():
    """Side maximum 200 s (never reached), side flow 600 veh/h, passage 3 s: at the end of each
    side minimum the likely time is min + E[gap-out | elapsed since the last actuation]; over
    4,000 side greens its mean error is within 3 standard errors of 0."""
    sig = SignalConfig(position_m=100.0, cycle_s=400.0, red_s=210.0, yellow_s=4.0, control="actuated",
                       actuation=ActuationConfig(side_max_green_s=200.0, side_flow_vph=600.0, main_flow_vph=0.0,
                                                 max_green_s=5.0, min_green_s=5.0))
    tl = ActuatedTimeline.sample(sig, np.random.default_rng(7), 0.0, 100_000.0)
    a = sig.actuated_times()
    errs = []
    for c in tl.cycles[:-1]:
        u = c.g_end + sig.yellow_s + a["side_min_green_s"]
        if c.s_end >= c.s_max_end - 1e-9:
            continue
        _, _, likely = tl.spat_timing(u)
        errs.append((u + likely) - c.next_g_on)
    errs = np.asarray(errs)
    assert len(errs) > 4000
    assert abs(errs.mean()) < 3.0 * errs.std(ddof=1) / math.sqrt(len(errs))
    # and the closed form at the two ends: no wait once a passage time has gone by; a fresh timer
    assert expected_gap_out_s(0.2, 3.0, 3.0) == 0.0
    assert expected_gap_out_s(0.2, 3.0, 0.0) == pytest.approx((math.exp(0.6) - 1.0) / 0.2 * (1 - math.exp(-0.6))
                                                              + (1 - math.exp(-0.6)) / 0.2, rel=1e-12)


def test_the_same_seed_gives_the_same_timing_and_another_seed_another():
    sig = _signal("actuated")
    a = ActuatedTimeline.sample(sig, np.random.default_rng(3), 0.0, 1000.0).red_windows(0.0, 1000.0)
    b = ActuatedTimeline.sample(sig, np.random.default_rng(3), 0.0, 1000.0).red_windows(0.0, 1000.0)
    c = ActuatedTimeline.sample(sig, np.random.default_rng(4), 0.0, 1000.0).red_windows(0.0, 1000.0)
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.allclose(a, c)


@pytest.mark.parametrize("control, act, field", [
    ("actuated", dict(side_clearance_s=38.0), "actuation.side_clearance_s"),
    ("actuated", dict(min_green_s=50.0), "actuation.min_green_s"),
    ("actuated", dict(side_min_green_s=40.0, side_max_green_s=20.0), "actuation.side_min_green_s"),
    ("coordinated", dict(side_max_green_s=36.0), "actuation.side_max_green_s"),
])
def test_bad_actuation_names_the_field(control, act, field):
    with pytest.raises(ConfigError) as e:
        _signal(control, **act)
    assert e.value.field.endswith(field)


def test_a_scenario_file_selects_the_control_and_bad_values_are_named():
    from ecoacc.config.scenario import scenario_from_mapping, scenario_to_mapping

    raw = scenario_to_mapping(load_scenario("arcadia"))
    raw["signals"][0]["control"] = "coordinated"
    raw["signals"][0]["actuation"] = {"passage_s": 2.0}
    sc = scenario_from_mapping(raw)
    assert sc.signals[0].control == "coordinated" and sc.signals[0].actuation.passage_s == 2.0
    raw["signals"][0]["control"] = "smart"
    with pytest.raises(ConfigError) as e:
        scenario_from_mapping(raw)
    assert "signals[0].control" in str(e.value) and "'coordinated'" in str(e.value)


def test_fixed_signals_are_unchanged_by_the_new_fields():
    sig = SignalConfig(**SHEET)
    assert sig.control == "fixed" and dataclasses.replace(sig) == sig


@pytest.mark.parametrize("control", ["actuated", "coordinated"])
@pytest.mark.parametrize("seed", range(2))
def test_min_and_max_are_the_ends_of_the_quietest_and_the_busiest_future(control, seed):
    """The broadcast min is the end the controller reaches if no further actuation comes (with
    one side call right away where none is waiting: the earliest a resting green can end), the
    max the end it reaches if both detectors are occupied from now on: the controller rebuilt
    from the actuations up to ``t`` plus each future must end the phase exactly there."""
    sig = _signal(control)
    main, side = _streams(seed, 600.0, 300.0)
    tl = ActuatedTimeline(sig, main, side, -600.0, 3000.0)
    dense = np.arange(0.0, 400.0, 1.0)  # an actuation every second: shorter than the passage time
    tight_lo = tight_hi = 0
    for t in np.arange(3.1, 1500.0, 7.3):
        lo, hi, _ = tl.spat_timing(t)
        phase = tl.phase_at(t)
        past_main, past_side = main[main <= t], side[side <= t]
        call_now = np.array([t + 1e-7]) if phase == Phase.GREEN and math.isnan(hi) else np.zeros(0)
        # the rebuilt controllers run to 400 s past t: every phase running at t ends before that
        quiet = ActuatedTimeline(sig, past_main, np.concatenate([past_side, call_now]), -600.0, t + 400.0)
        assert quiet.time_to_change_s(t) == pytest.approx(lo, abs=1e-6), (t, phase)
        tight_lo += 1
        if not math.isnan(hi):
            busy = ActuatedTimeline(sig, np.concatenate([past_main, t + 1e-7 + dense]),
                                    np.concatenate([past_side, t + 1e-7 + dense]), -600.0, t + 400.0)
            assert busy.time_to_change_s(t) == pytest.approx(hi, abs=1e-6), (t, phase)
            tight_hi += 1
    assert tight_lo > 150 and tight_hi > 50


def test_a_late_side_call_is_forced_off_on_the_sheet_schedule():
    """Coordinated, cycle 90 s from offset 7 s (yield point 55 s, force-off 97 - 4 = 93 s): the
    only side call comes at 60 s, after the yield point, and the side detector is then occupied
    every second: the main green ends at 60 s, the side green is forced off at 93 s, and the
    main green is back at 97 s, the sheet's onset."""
    sig = _signal("coordinated")
    side = np.concatenate([[60.0], np.arange(64.5, 200.0, 1.0)])
    tl = ActuatedTimeline(sig, np.zeros(0), side, 7.0, 400.0)
    c = tl.cycles[0]
    assert c.g_on == pytest.approx(7.0) and c.g_end == pytest.approx(60.0)
    assert c.s_end == pytest.approx(93.0) and c.next_g_on == pytest.approx(97.0)
