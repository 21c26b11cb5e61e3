"""The one figure policy of the package: headless Agg figures, no pyplot, no global state.

Every figure is a :class:`matplotlib.figure.Figure` attached to an Agg canvas by
:func:`new_figure`; nothing in ecoacc imports ``matplotlib.pyplot``, switches the global
backend or needs a display, so figures can be drawn from threads and worker processes and a
user's own pyplot session is never touched. matplotlib is imported inside the functions:
importing :mod:`ecoacc.plotting` does not import it.

:func:`save_png` writes a figure atomically (:mod:`ecoacc.io`).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any, BinaryIO

from ecoacc.io import atomic_write_bytes

FIGURE_DPI = 110  # [dot/in] resolution of the saved PNGs
RED = "#d62728"  # red periods of a signal
YELLOW = "#e6b800"  # yellow periods
WINDOW_GREEN = "#2ca02c"  # chance-constrained crossing windows
PLAN_BLUE = "#1f77b4"  # a planned trajectory
CONTROLLER_COLORS = {"eco-acc": "tab:green", "acc-only": "tab:blue", "eco-offline": "tab:orange",
                     "glosa": "tab:purple"}


def new_figure(figsize: tuple[float, float], *, dpi: int = FIGURE_DPI, layout: str | None = "constrained") -> Any:
    """A :class:`~matplotlib.figure.Figure` on the Agg canvas (headless; no pyplot, no display)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def plain_texts(fig: Any) -> Any:
    """Turn mathtext off in every title, label, legend and annotation of ``fig`` (they carry
    user strings: a scenario named ``"$\\frac{$"`` must be drawn as written, not crash the
    figure); tick labels and axis offsets keep it (their formatters use it). Returns ``fig``."""
    from matplotlib.text import Text

    keep = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            keep.add(id(axis.get_offset_text()))
            keep.update(id(t) for t in axis.get_ticklabels(which="both"))
    for t in fig.findobj(Text):
        if id(t) not in keep:
            t.set_parse_math(False)
    return fig


def png_bytes(fig: Any, *, dpi: int | None = None) -> bytes:
    """The figure as PNG bytes (tight bounding box), user texts without mathtext (:func:`plain_texts`)."""
    plain_texts(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi or fig.dpi, bbox_inches="tight")
    return buf.getvalue()


def save_png(fig: Any, path: str | Path | BinaryIO, *, dpi: int | None = None) -> None:
    """Write the figure as PNG: atomically to a path, or into an open binary file."""
    data = png_bytes(fig, dpi=dpi)
    if isinstance(path, str | Path):
        atomic_write_bytes(Path(path), data)
    else:
        path.write(data)
