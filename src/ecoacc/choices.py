"""Names shared by the library and the CLI (no imports: the CLI builds its parser from these)."""

from __future__ import annotations

CONTROLLERS = ("eco-acc", "acc-only", "eco-offline")  # controllers of the closed loop (ecoacc.sim.loop)
EXTERNAL_CONTROLLERS = ("glosa",)  # baselines driven by the simulator itself (SUMO's GLOSA device)
TRAFFIC_MODES = ("none", "builtin", "sumo")  # environments of ecoacc.experiments.runs.make_env
CAMPAIGN_TRAFFIC_MODES = ("builtin", "none", "sumo")  # the reliability campaign: built-in environment or SUMO
RED_EXTENSION_MODELS = ("fixed-cycle", "stretch")  # how an adaptive signal's red extension moves its schedule
