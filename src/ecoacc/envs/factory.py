"""The environment for a traffic mode, chosen in one place.

``none`` and ``builtin``: :class:`~ecoacc.envs.builtin.BuiltinCorridorEnv` without or with its
enhanced-IDM traffic (options: :class:`~ecoacc.envs.builtin.EnvOptions`); ``sumo``:
:class:`~ecoacc.envs.sumo.env.SumoCorridorEnv` (options:
:class:`~ecoacc.envs.sumo.corridor.SumoOptions`; SUMO itself is imported at ``reset``).
"""

from __future__ import annotations

from typing import Any

from ecoacc.choices import TRAFFIC_MODES
from ecoacc.config.scenario import Scenario
from ecoacc.envs.base import Environment
from ecoacc.errors import ConfigError


def env_options_type(traffic: str) -> type:
    """The options class of the environment of ``traffic``."""
    _check(traffic)
    if traffic == "sumo":
        from ecoacc.envs.sumo.corridor import SumoOptions

        return SumoOptions
    from ecoacc.envs.builtin import EnvOptions

    return EnvOptions


def make_env(scenario: Scenario, traffic: str, options: Any = None) -> Environment:
    """The environment of ``traffic`` (one of :data:`~ecoacc.choices.TRAFFIC_MODES`) on ``scenario``.

    ``options`` must be an instance of :func:`env_options_type` (default: its defaults).
    """
    cls = env_options_type(traffic)
    opt = cls() if options is None else options
    if not isinstance(opt, cls):
        raise ConfigError("env_options", type(opt).__name__, f"{cls.__name__} with traffic={traffic!r}")
    if traffic == "sumo":
        from ecoacc.envs.sumo.env import SumoCorridorEnv

        return SumoCorridorEnv(scenario, options=opt)
    from ecoacc.envs.builtin import BuiltinCorridorEnv

    return BuiltinCorridorEnv(scenario, traffic=traffic, options=opt)


def _check(traffic: str) -> None:
    if traffic not in TRAFFIC_MODES:
        raise ConfigError("--traffic", traffic, "one of " + ", ".join(TRAFFIC_MODES))
