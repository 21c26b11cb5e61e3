"""External baselines: drivers that are not ours, run on the same corridor and ground truth.

- :mod:`ecoacc.baselines.glosa`: SUMO's GLOSA device driving the ego (``--controller glosa``
  with ``--traffic sumo``).

The paper's own baseline, ACC-only (the ACC with a constant speed-limit reference), is one of
the closed loop's controllers (:mod:`ecoacc.sim.loop`).
"""
