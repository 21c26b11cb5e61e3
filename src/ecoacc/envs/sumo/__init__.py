"""The Live Oak corridor in SUMO, one module per job.

- :mod:`~ecoacc.envs.sumo.backend`: the SUMO process (libsumo or traci), the only place that
  imports or starts SUMO;
- :mod:`~ecoacc.envs.sumo.network`: the corridor network and the signal programs (XML only);
- :mod:`~ecoacc.envs.sumo.build`: the network and demand of any scenario (netconvert, cached);
- :mod:`~ecoacc.envs.sumo.importer`: a scenario from a route on a SUMO network or an OSM map;
- :mod:`~ecoacc.envs.sumo.geometry`: vehicle bodies in the plane (collision reports checked);
- :mod:`~ecoacc.envs.sumo.corridor`: what every SUMO run shares (warm-up, ego insertion,
  signals, sensors, collisions);
- :mod:`~ecoacc.envs.sumo.env`: :class:`SumoCorridorEnv`, our plant in SUMO traffic (the
  :class:`~ecoacc.envs.base.Environment` of the closed loop).

Importing this package does not import SUMO (the backend does, at ``reset``).
"""

from ecoacc.envs.sumo.backend import SumoFatalError
from ecoacc.envs.sumo.corridor import SumoOptions
from ecoacc.envs.sumo.env import SumoCorridorEnv
from ecoacc.envs.sumo.geometry import bodies_overlap

__all__ = ["SumoCorridorEnv", "SumoFatalError", "SumoOptions", "bodies_overlap"]
