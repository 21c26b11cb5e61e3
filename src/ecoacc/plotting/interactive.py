"""The interactive trip view of ``ecoacc report``: one HTML fragment, zoomable, with hover values.

Three panels on one time axis (zoom and pan act on all three): the time-space diagram (the ego,
the other vehicles on its lane in grey, the red and yellow periods at every stop line), the
speed [m/s] and the wheel torque [N m]. Hovering the ego's line shows the time, position,
speed, torque and the state of the next signal the controller acted on.

Drawn with plotly (an optional dependency: the ``report`` extra, ``pip install
'ecoacc[report]'``), whose JavaScript is embedded in the page (no CDN: the report opens offline).
The data come from the run's own files (``trace.csv``, ``traffic.csv``, ``signals.csv``), as
plain lists rounded to the precision of the CSV files, so that the page holds the trace's
numbers as written.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

PLOTLY_MISSING = ("the interactive trip view needs plotly (the optional 'report' extra: "
                  "pip install 'ecoacc[report]')")
PHASE_NAMES = {0: "green", 1: "yellow", 2: "red"}  # the trace's next_signal_state (models.signals.Phase)
RED, YELLOW, GREY = "#d62728", "#e6b800", "#b8b8b8"
VIEW_HEIGHT_PX = 820
GAP_FACTOR = 1.5  # samples of one vehicle farther apart than this many periods start a new line


def plotly_available() -> bool:
    """Whether plotly can be imported."""
    try:
        import plotly  # noqa: F401
    except ImportError:
        return False
    return True


def _num(x) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _segments(rows: Sequence[tuple[float, float, float]]) -> tuple[list, list]:
    """``(x, y)`` of horizontal segments ``(y, x0, x1)`` joined by ``None`` breaks (one trace)."""
    xs, ys = [], []
    for y, a, b in rows:
        xs += [a, b, None]
        ys += [y, y, None]
    return xs, ys


def signal_state(code) -> str:
    """The trace's ``next_signal_state`` in words (``-1`` or empty: no signal ahead in range)."""
    v = _num(code)
    return PHASE_NAMES.get(int(v), "none") if v is not None else "none"


def trip_view_figure(trace: Mapping[str, Sequence], *, signals: Sequence[Mapping[str, float]] = (),
                     traffic: Mapping[str, Sequence] | None = None, title: str = ""):
    """The plotly figure of the view.

    Parameters
    ----------
    trace : mapping column -> values
        ``trace.csv``'s columns (``t_s``, ``s_m``, ``v_mps``, ``wheel_torque_nm``,
        ``next_signal_m``, ``next_signal_state``), as read (numbers or their strings).
    signals : sequence of mapping
        ``signals.csv`` rows: ``position_m``, ``yellow_s``, ``red_start_s``, ``red_end_s``.
    traffic : mapping column -> values, optional
        ``traffic.csv``'s columns (``t_s``, ``vehicle``, ``s_m``, ``v_mps``).
    title : str
        The view's title.
    """
    from plotly.subplots import make_subplots

    t = [_num(x) for x in trace["t_s"]]
    s = [_num(x) for x in trace["s_m"]]
    v = [_num(x) for x in trace["v_mps"]]
    tq = [_num(x) for x in trace["wheel_torque_nm"]]
    nxt = [_num(x) for x in trace.get("next_signal_m", [None] * len(t))]
    state = [signal_state(x) for x in trace.get("next_signal_state", [-1] * len(t))]
    custom = [[vi, qi, st, "-" if n is None else f"{n:.0f} m"] for vi, qi, st, n in zip(v, tq, state, nxt,
                                                                                          strict=True)]
    hover = ("t %{x:.1f} s<br>s %{y:.1f} m<br>speed %{customdata[0]:.2f} m/s<br>"
             "torque %{customdata[1]:.0f} N m<br>next signal %{customdata[3]}: %{customdata[2]}<extra>ego</extra>")
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, row_heights=(0.6, 0.2, 0.2), vertical_spacing=0.04)
    t_lo = min((x for x in t if x is not None), default=0.0)
    t_hi = max((x for x in t if x is not None), default=1.0)
    reds = [(float(g["position_m"]), max(float(g["red_start_s"]), t_lo), min(float(g["red_end_s"]), t_hi))
            for g in signals if float(g["red_end_s"]) > t_lo and float(g["red_start_s"]) < t_hi]
    yellows = [(float(g["position_m"]), max(float(g["red_start_s"]) - float(g["yellow_s"]), t_lo),
                float(g["red_start_s"]))
               for g in signals if float(g["yellow_s"]) > 0 and t_lo < float(g["red_start_s"]) < t_hi]
    if traffic is not None and len(traffic.get("t_s", ())):
        fig.add_trace(_traffic_trace(traffic), row=1, col=1)
    for rows, color, name in ((reds, RED, "red"), (yellows, YELLOW, "yellow")):
        if rows:
            x, y = _segments(rows)
            fig.add_scatter(x=x, y=y, mode="lines", line={"color": color, "width": 5}, name=name,
                            hoverinfo="skip", row=1, col=1)
    fig.add_scatter(x=t, y=s, mode="lines", line={"color": "black", "width": 2}, name="ego",
                    customdata=custom, hovertemplate=hover, row=1, col=1)
    fig.add_scatter(x=t, y=v, mode="lines", line={"color": "black", "width": 1.5}, name="speed",
                    showlegend=False, hovertemplate="t %{x:.1f} s<br>speed %{y:.2f} m/s<extra></extra>", row=2, col=1)
    fig.add_scatter(x=t, y=tq, mode="lines", line={"color": "#1f77b4", "width": 1.2}, name="wheel torque",
                    showlegend=False, hovertemplate="t %{x:.1f} s<br>torque %{y:.0f} N m<extra></extra>",
                    row=3, col=1)
    fig.update_yaxes(title_text="distance [m]", row=1, col=1)
    fig.update_yaxes(title_text="speed [m/s]", rangemode="tozero", row=2, col=1)
    fig.update_yaxes(title_text="wheel torque [N m]", row=3, col=1)
    fig.update_xaxes(title_text="time [s]", row=3, col=1)
    fig.update_layout(title={"text": title, "font": {"size": 13}}, height=VIEW_HEIGHT_PX, template="plotly_white",
                      hovermode="closest", legend={"orientation": "h", "y": 1.04, "x": 0.0},
                      margin={"l": 60, "r": 20, "t": 70, "b": 50})
    return fig


def _traffic_trace(traffic: Mapping[str, Sequence]):
    """The other vehicles as one grey trace (each vehicle's samples joined, ``None`` between)."""
    import plotly.graph_objects as go

    rows = sorted((int(float(k)), float(t), float(x), float(v))
                  for t, k, x, v in zip(traffic["t_s"], traffic["vehicle"], traffic["s_m"], traffic["v_mps"],
                                        strict=True))
    times = sorted({r[1] for r in rows})
    period = min((b - a for a, b in zip(times, times[1:], strict=False)), default=1.0)
    xs, ys, vs = [], [], []
    last = None
    for k, t, x, v in rows:
        if last is not None and (last[0] != k or t - last[1] > GAP_FACTOR * period):
            xs.append(None)
            ys.append(None)
            vs.append(None)
        xs.append(t)
        ys.append(x)
        vs.append(v)
        last = (k, t)
    return go.Scatter(x=xs, y=ys, customdata=vs, mode="lines", line={"color": GREY, "width": 1},
                      name="other vehicles on the lane",
                      hovertemplate="t %{x:.1f} s<br>s %{y:.1f} m<br>speed %{customdata:.2f} m/s<extra>other</extra>")


def trip_view_html(figure, *, include_plotlyjs: bool, div_id: str) -> str:
    """The figure as an HTML fragment; ``include_plotlyjs`` embeds plotly's JavaScript (once per page)."""
    return figure.to_html(full_html=False, include_plotlyjs=bool(include_plotlyjs), div_id=div_id,
                          config={"scrollZoom": True, "displaylogo": False})
