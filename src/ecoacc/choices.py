"""Names and limits shared by the library and the CLI.

No imports here: the CLI builds its parser from these without importing the library, and the
library validates against the same tuples, so the two cannot drift apart.
"""

from __future__ import annotations

CONTROLLERS = ("eco-acc", "acc-only", "eco-offline")  # controllers of the closed loop (ecoacc.sim.loop)
EXTERNAL_CONTROLLERS = ("glosa",)  # baselines driven by the simulator itself (ecoacc.baselines)
EXTERNAL_CONTROLLER_TRAFFIC = {"glosa": "sumo"}  # ... and the traffic mode each one needs
TRAFFIC_MODES = ("none", "builtin", "sumo")  # environments (ecoacc.envs.make_env)
BUILTIN_TRAFFIC_MODES = ("builtin", "none")  # of the built-in environment (ecoacc.envs.builtin)
CAMPAIGN_TRAFFIC_MODES = ("builtin", "none", "sumo")  # the reliability campaign: built-in environment or SUMO
PROCESS_EXCLUSIVE_TRAFFIC = ("sumo",)  # a run needs a process of its own (libsumo: one simulation per process)
TRADE_OFFS = ("time-budget", "lambda")  # how the planner trades travel time for energy (ecoacc.planning.dp)
SEE_QUEUES = ("shorter", "all", "off")  # how the planner uses the queue its radar sees (eco.see_queues)
RED_EXTENSION_MODELS = ("fixed-cycle", "stretch")  # how an adaptive signal's red extension moves its schedule
QP_SOLVERS = ("osqp", "daqp")  # backends of the ACC's QP (ecoacc.control.mpc, ecoacc.control.qp_daqp)
SIGNAL_CONTROLS = ("fixed", "actuated", "coordinated")  # how a signal decides its phases (built-in environment)
SUMO_SIGNAL_MODES = ("fixed", "actuated")  # SUMO signal programs (ecoacc.envs.sumo.network)
HISTORY_LANES = ("ego", "all")  # lanes whose queue is measured by ``ecoacc history simulate``
SIGNAL_LOG_FORMATS = ("indiana-csv", "atspm-parquet")  # controller logs ``ecoacc history learn`` reads
HISTORY_MAX_HOURS = 24.0 * 31.0  # [h] longest signal history: a month, as in the paper
EXPERIMENTS = ("fig6", "fig7-pareto", "fig7-torque-soc", "fig8", "fig9")  # the paper's experiments
CAMPAIGN_MAX_RUNS = 1_000_000  # runs of one campaign (keys run000000..run999999); specs are streamed
