"""What an environment cannot run, checked before any is built (the CLI calls it before it starts
workers or nodes, so that the error is one line, and the environments call it themselves)."""

from __future__ import annotations

from ecoacc.choices import TRAFFIC_MODES
from ecoacc.config.scenario import Scenario
from ecoacc.errors import ConfigError


def check_signal_controls(scenario: Scenario, traffic: str) -> None:
    """Refuse, before any environment is built, a corridor whose signal controls ``traffic``
    cannot run: SUMO runs every signal on the programs of ``options.signals`` (``fixed``) or on
    its actuated programs, not ``coordinated`` nor a mix (those run in the built-in environment).
    ``traffic`` must be one of :data:`~ecoacc.choices.TRAFFIC_MODES`."""
    if traffic not in TRAFFIC_MODES:
        raise ConfigError("--traffic", traffic, "one of " + ", ".join(TRAFFIC_MODES))
    if traffic != "sumo":
        return
    controls = {sg.control for sg in scenario.signals}
    if controls - {"fixed"} and controls != {"actuated"}:
        raise ConfigError(
            "signals[].control", sorted(controls),
            "with SUMO every signal 'fixed' (the programs of options.signals) or every signal "
            "'actuated' (SUMO's actuated programs); 'coordinated' and mixed corridors run in the "
            "built-in environment")
