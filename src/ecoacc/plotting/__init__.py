"""Figures of plans, trips, experiments and signal histories (headless; see :mod:`.base`).

- :mod:`ecoacc.plotting.base`: the figure policy (:func:`new_figure`, :func:`save_png`);
- :mod:`ecoacc.plotting.timespace`: the time-space diagram of a corridor and the plan figure
  (paper Fig. 8, bottom);
- :mod:`ecoacc.plotting.trip`: the trip figure of ``ecoacc run`` (time-space diagram with the
  other vehicles, speed over distance) and the comparison figure of ``ecoacc compare``;
- :mod:`ecoacc.plotting.interactive`: the interactive trip view of ``ecoacc report`` (plotly,
  optional);
- :mod:`ecoacc.plotting.runs`: speed and travel time over distance, wheel torque (Figs. 7-8);
- :mod:`ecoacc.plotting.history`: queue-delay PMF and CDF per intersection (Fig. 5).

The functions take the result objects of the planner, the loop and the history learner; they
only read them, and import nothing above :mod:`ecoacc.models` at run time.
"""

from ecoacc.plotting.base import new_figure, save_png
from ecoacc.plotting.timespace import plot_plan, plot_time_space, shade_crossing_windows

__all__ = ["new_figure", "plot_plan", "plot_time_space", "save_png", "shade_crossing_windows"]
