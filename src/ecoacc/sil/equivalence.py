"""A SIL trip against the deterministic closed loop of the same scenario, options and seed.

:func:`deterministic_reference` runs :func:`ecoacc.sim.loop.run_episode` (what ``ecoacc run``
runs) on the same environment options; :func:`compare_episodes` gives the relative differences
of travel time and wheel energy and the green window each signal was crossed in (how many of its
red periods had ended when the ego crossed its stop line). What remains between the two: the
ACC tracks the planner's horizon of the step before (shifted by a step) when the planner's
answer to this step is not in yet, the planner's re-solves are published when they finish in
wall time (not after ``eco.planner_latency_s`` of simulated time). On the lockstep clock
neither: only the wheel torque's 1 N*m resolution in the CAN frame remains, and
``deterministic_reference(..., can_torque=True)`` applies that too (the torque rounded as the
command frame's ``WHEEL_TORQUE_REQ`` signal carries it), so that a lockstep SIL trip equals it to
the digit. Without it the trips differ by what a 1 N*m rounding does to the closed loop: little
for the ACC, but a re-plan from a state a few mm/s away may pick a neighbouring speed cell (2.8 %
of the wheel energy of one 800 m actuated trip).
"""

from __future__ import annotations

import numpy as np

from ecoacc.config.scenario import Scenario


def can_torque_nm(torque_nm: float) -> float:
    """``torque_nm`` as the command frame carries it: the DBC's ``WHEEL_TORQUE_REQ`` signal
    (its scale, offset and range; cantools rounds to the nearest step)."""
    from ecoacc.sil.can import COMMAND_FRAME, load_dbc

    sig = load_dbc().get_message_by_name(COMMAND_FRAME).get_signal_by_name("WHEEL_TORQUE_REQ")
    x = min(max(float(torque_nm), sig.minimum), sig.maximum)
    return sig.offset + sig.scale * round((x - sig.offset) / sig.scale)


class _CanTorqueEnv:
    """An environment whose wheel-torque commands pass through the CAN frame's resolution."""

    def __init__(self, env) -> None:
        self._env = env

    def __getattr__(self, name):
        return getattr(self._env, name)

    def step(self, torque_nm: float, *args, **kwargs):
        return self._env.step(can_torque_nm(torque_nm), *args, **kwargs)


def deterministic_reference(scenario: Scenario, *, controller: str, traffic: str, seed: int,
                            env_options: dict | None = None, max_time_s: float | None = None,
                            can_torque: bool = False):
    """The deterministic episode of the same trip (an :class:`~ecoacc.sim.loop.EpisodeResult`);
    ``can_torque``: each wheel-torque command rounded as the CAN frame carries it."""
    from ecoacc.envs.factory import make_env
    from ecoacc.sil.node import env_options_of
    from ecoacc.sim.loop import LoopOptions, run_episode

    env = make_env(scenario, traffic, env_options_of(traffic, env_options))
    try:
        return run_episode(scenario, _CanTorqueEnv(env) if can_torque else env, seed=seed, traffic=traffic,
                           options=LoopOptions(controller=controller, max_time_s=max_time_s))
    finally:
        env.close()


def windows_taken(result, scenario: Scenario) -> list[int | None]:
    """Per signal: the red periods that had ended when the ego crossed its stop line (None: not crossed)."""
    t, s = np.asarray(result.truth.t_s), np.asarray(result.truth.s_m)
    out: list[int | None] = []
    for cfg, reds in zip(scenario.signals, result.red_windows, strict=True):
        if not (s >= cfg.position_m).any():
            out.append(None)
            continue
        k = int(np.argmax(s >= cfg.position_m))
        reds = np.asarray(reds, dtype=float).reshape(-1, 2)
        out.append(int(np.sum(reds[:, 1] <= t[k])))
    return out


def compare_episodes(sil, reference, scenario: Scenario) -> dict:
    """Relative time and energy differences (SIL minus reference, over the reference) and the windows."""
    a, b = sil.summary, reference.summary
    ws, wr = windows_taken(sil, scenario), windows_taken(reference, scenario)
    return {
        "travel_time_s": a.travel_time_s, "reference_travel_time_s": b.travel_time_s,
        "time_rel": (a.travel_time_s - b.travel_time_s) / b.travel_time_s if b.travel_time_s > 0 else 0.0,
        "wheel_energy_kwh": a.wheel_energy_kwh, "reference_wheel_energy_kwh": b.wheel_energy_kwh,
        "energy_rel": (a.wheel_energy_kwh - b.wheel_energy_kwh) / b.wheel_energy_kwh if b.wheel_energy_kwh > 0
        else 0.0,
        "windows": ws, "reference_windows": wr, "same_windows": ws == wr,
        "completed": a.completed, "reference_completed": b.completed,
    }
