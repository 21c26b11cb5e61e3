"""SUMO-specific behaviour: closed loop, actuated signals, the libsumo guard, history runs."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

from ecoacc.config.scenario import load_scenario
from ecoacc.errors import SimulatorError
from ecoacc.models.signals import Phase

pytest.importorskip("libsumo")
pytestmark = pytest.mark.sumo

from ecoacc.envs.sumo import SumoCorridorEnv, SumoOptions  # noqa: E402
from ecoacc.sim.loop import LoopOptions, run_episode  # noqa: E402

SMOKE_TIME_S = 60.0  # [s] closed-loop smoke run


@functools.cache
def _arcadia():
    return load_scenario("arcadia")


def test_acc_only_closed_loop_smoke():
    """60 s of ACC-only driving through SUMO traffic: no exception, collision or red run."""
    env = SumoCorridorEnv(_arcadia())
    try:
        res = run_episode(_arcadia(), env, seed=0,
                          options=LoopOptions(controller="acc-only", max_time_s=SMOKE_TIME_S))
        assert env.collisions == 0, f"{env.collisions} SUMO collisions"
    finally:
        env.close()
    s = res.summary.to_dict()
    assert s["collisions"] == 0, s
    assert s["red_light_violations"] == 0, s["red_light_violation_events"]
    assert res.trace is not None
    _check_surrounding(res)


MAX_VEHICLE_LENGTH_M = 20.0  # [m] no SUMO vehicle of the corridor's demand is longer


def _check_surrounding(res) -> None:
    """The other vehicles sampled on the ego's lane sequence: the nearest one ahead of the ego has
    its front a vehicle length (0 to 20 m) beyond the ego's true gap, at every sample."""
    tr = res.surrounding
    assert tr is not None and len(tr) > 0 and "ego" not in tr.names
    t, s = tr.array("t_s"), tr.array("s_m")
    rows = {round(x, 6): k for k, x in enumerate(res.trace.columns["t_s"])}
    checked = 0
    for ts in np.unique(t):
        k = rows.get(round(float(ts), 6))
        if k is None or not np.isfinite(res.trace.columns["gap_m"][k]):
            continue
        ego, gap = res.trace.columns["s_m"][k], res.trace.columns["gap_m"][k]
        ahead = s[(t == ts) & (s > ego)]
        assert len(ahead) and 0.0 < ahead.min() - ego - gap <= MAX_VEHICLE_LENGTH_M, (ts, ahead.min(), ego, gap)
        checked += 1
    assert checked > 5


def test_second_libsumo_environment_is_refused_clearly():
    a = SumoCorridorEnv(_arcadia(), options=SumoOptions(backend="libsumo", warmup_s=10.0))
    b = SumoCorridorEnv(_arcadia(), options=SumoOptions(backend="libsumo", warmup_s=10.0))
    try:
        a.reset(0)
        with pytest.raises(SimulatorError, match="one simulation per process"):
            b.reset(0)
        a.release()
        b.reset(0)  # free again
        with pytest.raises(SimulatorError, match="release"):
            a.step(0.0)
    finally:
        a.close()
        b.close()
    with pytest.raises(SimulatorError, match="closed"):
        a.reset(0)


def test_actuated_reds_vary_with_traffic():
    env = SumoCorridorEnv(_arcadia(), options=SumoOptions(signals="actuated"))
    try:
        obs = env.reset(3)
        for _ in range(int(400.0 / env.dt_s)):
            obs, _ = env.step(env.scenario.vehicle.wheel_torque_min_nm)  # stand still
        durations = []
        for i, sig in enumerate(env.scenario.signals):
            w = env.red_windows(i, 0.0, obs.t_s)
            w = w[(w[:, 0] > 0.0) & (w[:, 1] < obs.t_s)]  # complete reds only
            assert np.all(w[:, 1] - w[:, 0] >= sig.red_s - 0.5), (i, w)
            durations.extend((w[:, 1] - w[:, 0] - sig.red_s).tolist())
            for m in obs.spat:
                assert m.time_to_change_s > 0.0
        assert durations, "no complete red in 400 s"
        assert max(durations) > 1.0, "no actuated red was extended"
    finally:
        env.close()


def test_actuated_spat_brackets_the_true_end_of_every_red():
    """J2735 minEndTime / maxEndTime of an actuated program: the true end of each red (SUMO's
    own state, read step by step) lies within [t + min, t + max] of every message sent during
    it, to one step; the window is open (max > min) and the red does end after min sometimes
    (the earliest end alone would mislead)."""
    env = SumoCorridorEnv(_arcadia(), options=SumoOptions(signals="actuated"))
    sent = []
    try:
        obs = env.reset(3)
        for _ in range(int(300.0 / env.dt_s)):
            sent.extend((obs.t_s, m) for m in obs.spat if m.phase == Phase.RED)
            obs, _ = env.step(env.scenario.vehicle.wheel_torque_min_nm)  # stand still: every signal ahead
        reds = [env.red_windows(i, 0.0, obs.t_s) for i in range(len(env.scenario.signals))]
    finally:
        env.close()
    checked = late = 0
    for t, m in sent:
        w = reds[m.signal_index]
        (k,) = np.flatnonzero((w[:, 0] <= t + 1e-6) & (w[:, 1] > t))
        end = w[k, 1]
        if not np.isfinite(end) or end >= obs.t_s:
            continue  # still red at the end
        if m.max_time_to_change_s > m.min_time_to_change_s:  # uncertain: SUMO estimates no likely time
            assert m.likely_time_to_change_s is None and m.likely_confidence is None
        else:  # min = max: the end is known
            assert m.likely_time_to_change_s == m.min_time_to_change_s and m.likely_confidence == 1.0
        tol = env.dt_s + 1e-3  # one step (the state is read once a step), SUMO's 1 ms clock
        assert t + m.min_time_to_change_s - tol <= end <= t + m.max_time_to_change_s + tol, (t, m, end)
        checked += 1
        late += end > t + m.min_time_to_change_s + 1.0
    assert checked > 500 and late > 0
    assert any(m.max_time_to_change_s > m.min_time_to_change_s + 1.0 for _, m in sent)


def test_run_history_writes_readable_logs(tmp_path):
    from ecoacc.history import estimate_distributions, read_history, run_history

    sc = _arcadia()
    paths = run_history(sc, 0.15, 5, tmp_path)
    assert [p.name for p in paths] == [f"signal_{k}.csv" for k in range(1, 9)]
    logs = read_history(tmp_path, 8)
    for log in logs:
        assert {1, 8, 10, 11, 81, 82} <= set(log.code.tolist())
    dists = estimate_distributions(logs, nominal_red_s=[sg.red_s for sg in sc.signals])
    assert all(d.n_cycles >= 3 for d in dists)


def _has_sumo_binary() -> bool:
    # the backend's own lookup: a find_spec("sumo") also finds this tests/envs/sumo folder when
    # tests/envs is on sys.path (pytest tests/envs/test_builtin.py tests/envs/sumo/...)
    from ecoacc.envs.sumo.backend import sumo_tool

    return sumo_tool("sumo") is not None


@pytest.mark.skipif(not _has_sumo_binary(), reason="traci needs the sumo binary (eclipse-sumo)")
def test_traci_backend_gives_the_libsumo_trace():
    def trace(backend):
        env = SumoCorridorEnv(_arcadia(), options=SumoOptions(backend=backend, warmup_s=60.0))
        try:
            env.reset(7)
            rows = []
            for _ in range(150):
                obs, info = env.step(900.0)
                rows.append((obs.s_m, info.true_gap_m,
                             tuple((m.phase, m.time_to_change_s) for m in obs.spat)))
            return rows
        finally:
            env.close()

    assert trace("traci") == trace("libsumo")


def test_fixed_programs_play_an_adaptive_signals_red_extensions(tmp_path, monkeypatch):
    """An adaptive signal (e.g. one learned from a controller log) in SUMO's fixed-time mode: the
    programs play the red extensions drawn from the seed's own stream. Oracle: the timeline
    drawn independently from that stream, against SUMO's own light state, step by step; the reds
    are longer than the sheet's (the extensions are there)."""
    import dataclasses

    from ecoacc.config.scenario import Pmf
    from ecoacc.models.signals import SignalTimeline

    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path / "cache"))
    sc = load_scenario(Path(__file__).resolve().parents[3] / "examples" / "my_corridor.toml")
    ext = Pmf(values=(0.0, 6.0, 12.0), probs=(0.4, 0.3, 0.3))
    sc = sc.replace(signals=tuple(dataclasses.replace(s, adaptive=True, red_extension_s=ext) for s in sc.signals))
    seed, t_end = 5, 240.0
    env = SumoCorridorEnv(sc, options=SumoOptions())
    seen = []
    try:
        obs = env.reset(seed)
        for _ in range(int(t_end / env.dt_s)):
            seen.extend((obs.t_s, m.signal_index, m.phase) for m in obs.spat)
            obs, _ = env.step(sc.vehicle.wheel_torque_min_nm)  # stand still: every signal ahead
        reds = [env.red_windows(i, 0.0, t_end) for i in range(len(sc.signals))]
    finally:
        env.close()
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(3)[2])
    drawn = [SignalTimeline.sample(s, rng, 2.0 * sc.eco.max_travel_time_s) for s in sc.signals]
    for i, tl in enumerate(drawn):
        assert np.allclose(reds[i], tl.red_windows(0.0, t_end))
    assert len(seen) > 1000 and all(ph == drawn[i].phase_at(t) for t, i, ph in seen)
    longer = [r[1] - r[0] - s.red_s for i, s in enumerate(sc.signals) for r in reds[i] if 0.0 < r[0] and r[1] < t_end]
    assert max(longer) > 5.0 and min(longer) >= -1e-6


def test_the_learned_sumo_history_holds_on_a_run_it_never_saw(tmp_path, monkeypatch):
    """The history of SUMO's actuated programs (``learn_sumo_actuated_history``, 20 min here):
    every green lasts the sheet's green (SUMO extends only the side street), every red the
    sheet's red to 15 s more; on an episode of another seed the true end of a red is reached
    by ``minEndTime`` + the learned excess's eta bound in at least eta of the broadcasts; the
    second learn is read back from the disk cache, equal to the array. (The earliest end alone
    is reached in fewer: the check tells the learned excess from none.)"""
    from ecoacc.envs.sumo import actuated_history as ah
    from ecoacc.envs.sumo.network import ACTUATED_MAX_EXTENSION_S
    from ecoacc.models.actuated import upper_quantile

    monkeypatch.setenv("ECOACC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(ah, "_memory", {})
    eta, sc = 0.9, _arcadia()
    env = SumoCorridorEnv(sc, options=SumoOptions(signals="actuated"))
    try:
        hs = ah.learn_sumo_actuated_history(env, duration_s=1200.0)
        tol = env.dt_s + 1e-3  # a change is seen at the first step after it; SUMO's 1 ms clock
        for h, sig in zip(hs, sc.signals, strict=True):
            assert h.fixed_green and abs(h.green_s[0] - sig.green_s) <= tol, (sig.name, h.green_s)
            assert len(h.red_s) >= 5 and sig.red_s - tol <= h.red_s[0]
            assert h.red_s[-1] <= sig.red_s + ACTUATED_MAX_EXTENSION_S + tol
            assert len(h.excess_red_s) > 100 and h.excess_red_s[0] >= -tol
            assert len(h.excess_green_called_s) == len(h.excess_green_resting_s) == 0  # greens exact
        monkeypatch.setattr(ah, "_memory", {})
        monkeypatch.setattr(ah, "_record", lambda *a, **k: pytest.fail("learned again, not read from the cache"))
        again = ah.learn_sumo_actuated_history(env, duration_s=1200.0)
        assert all(np.array_equal(a.excess_red_s, b.excess_red_s) and np.array_equal(a.red_s, b.red_s)
                   for a, b in zip(hs, again, strict=True))
        sent = []
        obs = env.reset(11)
        for _ in range(int(900.0 / env.dt_s)):
            sent.extend((obs.t_s, m) for m in obs.spat if m.phase == Phase.RED)
            obs, _ = env.step(sc.vehicle.wheel_torque_min_nm)  # stand still: every signal ahead
        reds = [env.red_windows(i, 0.0, obs.t_s) for i in range(len(sc.signals))]
    finally:
        env.close()
    hits, at_min = [], []
    for t, m in sent:
        w = reds[m.signal_index]
        (k,) = np.flatnonzero((w[:, 0] <= t + 1e-6) & (w[:, 1] > t))
        if w[k, 1] >= obs.t_s:
            continue  # still red at the end
        bound = t + m.min_time_to_change_s + upper_quantile(hs[m.signal_index].excess_red_s, eta)
        hits.append(w[k, 1] <= bound + 1e-6)
        at_min.append(w[k, 1] <= t + m.min_time_to_change_s + tol)
    n_eff = len(hits) / (40.0 / env.dt_s)  # broadcasts within one red are correlated: ~ 40 s reds
    floor = eta - 3.0 * np.sqrt(eta * (1 - eta) / n_eff)
    assert len(hits) > 10000 and np.mean(hits) >= floor
    assert np.mean(at_min) < floor  # the earliest end alone would not keep the chance constraint


def test_the_history_cache_key_names_what_the_history_depends_on():
    """The disk cache of a SUMO history is keyed by what it depends on: the same corridor and
    options give the same key; another demand, warm-up, seed, length or signal timing another."""
    import dataclasses

    from ecoacc.envs.sumo.actuated_history import history_key

    sc = _arcadia()
    def key(scenario=sc, seed=1, duration_s=3600.0, **options):
        env = SumoCorridorEnv(scenario, options=SumoOptions(signals="actuated", **options))
        try:
            return history_key(env, seed, duration_s)
        finally:
            env.close()

    base = key()
    assert key() == base
    retimed = sc.replace(signals=(dataclasses.replace(sc.signals[0], red_s=sc.signals[0].red_s + 1.0),
                                  *sc.signals[1:]))
    others = [key(demand_scale=0.5), key(warmup_s=120.0), key(seed=2), key(duration_s=1800.0), key(scenario=retimed)]
    assert base not in others and len(set(others)) == len(others)


def test_the_sumo_discharge_table_holds_on_queues_of_another_seed():
    """``SUMO_DISCHARGE`` (measured on seed 7) against 20 minutes of fixed programs on seed 11:
    every standing vehicle's position is read from its rear (``vehicles_ahead``), each
    position's crossing delay is within the table's in at least eta of its discharges (3
    standard errors), and the table is not loose: each position's median is at most 1 s below it.
    The planner's seen queue delay is this table at the position behind the radar's lead."""
    from ecoacc.envs.sumo.discharge import measure_sumo_discharge
    from ecoacc.envs.sumo.env import SUMO_DISCHARGE as table

    eta = 0.9
    env = SumoCorridorEnv(_arcadia())
    try:
        s = measure_sumo_discharge(env, seed=11, duration_s=1200.0)
    finally:
        env.close()
    assert s.position.size > 300 and s.position.max() >= 8
    read = np.array([table.vehicles_ahead(r) for r in s.rear_m])
    assert np.mean(read == s.position) >= 0.99
    within = s.delay_s <= np.array([table.delay_s(k - 1) if k > 1 else table.clear_s[0] for k in s.position]) + 1e-6
    assert np.mean(within) >= eta - 3.0 * np.sqrt(eta * (1.0 - eta) / s.position.size), np.mean(within)
    for k in range(1, len(table.clear_s) + 1):
        d = s.delay_s[s.position == k]
        if d.size >= 10:
            assert table.clear_s[k - 1] - 1.0 <= np.median(d) <= table.clear_s[k - 1] + 1e-6, (k, np.median(d))


def test_sumo_broadcasts_the_queue_the_ego_stands_in():
    """``v2i.queue_length`` on, ACC-only through SUMO traffic: whenever the ego stands at a red
    in the queue of its next stop line (first at the line, or its radar's lead standing within
    the queue's 6 m spacing), the broadcast queue reaches at least to the ego's rear (a roadside
    unit sees the ego too), and first at the line exactly to it; a vehicle past the line or a
    moving one ends no queue. Off, nothing is broadcast."""
    import dataclasses

    from ecoacc.models.queue import QUEUE_GAP_MAX_M

    def acc_only(sc, max_time_s):
        env = SumoCorridorEnv(sc)
        try:
            return run_episode(sc, env, seed=3, traffic="sumo", options=LoopOptions(
                controller="acc-only", max_time_s=max_time_s, surrounding_period_s=None))
        finally:
            env.close()

    base = _arcadia()
    sc = base.replace(v2i=dataclasses.replace(base.v2i, queue_length=True))
    res = acc_only(sc, 150.0)
    tr = res.trace
    t, s, v, gap, lead_v = (tr.array(k) for k in ("t_s", "s_m", "v_mps", "gap_m", "lead_v_mps"))
    row = {round(x, 6): k for k, x in enumerate(t)}
    first = queued = 0
    for ts, msgs in res.spat:
        k = row.get(round(ts, 6))
        if k is None or not msgs or v[k] > 0.05 or msgs[0].phase != Phase.RED:
            continue
        d = msgs[0].position_m - s[k]
        q = msgs[0].queue_length_m
        assert q is not None
        alone = not np.isfinite(gap[k]) or gap[k] > d
        if alone and d <= QUEUE_GAP_MAX_M:
            assert q == pytest.approx(d + sc.vehicle.length_m, abs=1e-6)
            first += 1
        elif not alone and lead_v[k] < 0.1 and gap[k] <= QUEUE_GAP_MAX_M and d <= 60.0:
            assert q >= d + sc.vehicle.length_m - 1e-6
            queued += 1
    # in this trip the ego never stands first at a line (the built-in test has that case)
    assert queued > 20, (first, queued)
    assert all(m.queue_length_m is None for _, msgs in acc_only(base, 20.0).spat for m in msgs)


class _Recorder:
    """The environment, recording each step's observation and the vehicles on the ego's lane
    sequence after it (SUMO's lane contents: ``lane.getLastStepVehicleIDs``)."""

    def __init__(self, env):
        self._env, self.steps = env, []

    def __getattr__(self, name):
        return getattr(self._env, name)

    def reset(self, *a, **k):
        obs = self._env.reset(*a, **k)
        self.steps.append((obs, self._env.surrounding_vehicles()))
        return obs

    def step(self, *a, **k):
        obs, info = self._env.step(*a, **k)
        self.steps.append((obs, self._env.surrounding_vehicles()))
        return obs, info


def test_a_lead_leaving_the_egos_lane_is_a_radar_cut_out_and_nothing_else_is():
    """ACC-only through SUMO traffic at 1.3 x demand (lane changes, turns). The radar's target is
    the vehicle nearest ahead on the ego's lane sequence whose rear matches the radar's gap
    (front - ego - gap within a vehicle length). When the radar loses its track within range (no
    track, or the next one >= 5 m farther), a cut-out is flagged exactly when that target is gone
    from every lane of the sequence (oracle: SUMO's lane contents, not the leader query the
    radar uses; a turning car is still seen while in the junction); no other step is flagged,
    and it happens at least once."""
    sc = load_scenario("arcadia_sumo")
    env = _Recorder(SumoCorridorEnv(sc, options=SumoOptions(demand_scale=1.3)))
    try:
        run_episode(sc, env, seed=3, options=LoopOptions(controller="acc-only", max_time_s=240.0))
    finally:
        env.close()
    rng = env.options.radar_range_m
    flagged = losses = 0
    target = None
    for (prev, cars_prev), (obs, cars) in zip(env.steps, env.steps[1:], strict=False):
        if prev.radar is not None:
            ahead = sorted((f, vid) for vid, f in zip(cars_prev.vehicle_id, cars_prev.s_m, strict=True)
                           if f > prev.s_m)
            if ahead and 0.0 < ahead[0][0] - prev.s_m - prev.radar.gap_m <= MAX_VEHICLE_LENGTH_M:
                target = ahead[0][1]
        lost = prev.radar is not None and prev.radar.gap_m < rng - 10.0 and (
            obs.radar is None or obs.radar.gap_m > prev.radar.gap_m + 5.0)
        if lost:
            losses += 1
            assert obs.radar_cut_out == (target is not None and target not in set(cars.vehicle_id)), (obs.t_s, target)
        else:
            assert not obs.radar_cut_out, obs.t_s
        flagged += obs.radar_cut_out
        if obs.radar is None or lost:
            target = None
    assert flagged >= 1 and losses >= flagged
