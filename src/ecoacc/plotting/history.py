"""Queue-delay distributions learned from signal history (paper Fig. 5).

One panel per intersection: the PMF as bars (one per observed value, each as wide as
``BAR_FRACTION`` of the smallest spacing between values, so that no two bars overlap), the CDF
as a step line, and the number of cycles ``n`` behind them in the legend.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ecoacc.plotting.base import new_figure, save_png

if TYPE_CHECKING:  # pragma: no cover
    from ecoacc.history.estimate import IntersectionDistributions

MAX_COLUMNS = 4  # panels per row
PANEL_SIZE_IN = (3.2, 2.6)  # [in] width, height of one intersection's panel
HISTORY_DPI = 120  # [dot/in]
BAR_FRACTION = 0.8  # [-] bar width / smallest spacing between PMF values
SINGLE_BAR_WIDTH_S = 0.5  # [s] width of the bar of a PMF with one value


def bar_width_s(values) -> float:
    """Width of the PMF bars [s]: ``BAR_FRACTION`` of the smallest spacing between the values."""
    v = sorted(float(x) for x in values)
    gaps = [b - a for a, b in zip(v, v[1:], strict=False) if b > a]
    return BAR_FRACTION * min(gaps) if gaps else SINGLE_BAR_WIDTH_S


def plot_distributions(
    dists: Sequence[IntersectionDistributions], path: Path | str,
    names: Sequence[str] | None = None,
) -> Path:
    """Fig. 5: PMF (bars) and CDF (line) of the queue delay of every intersection, saved as PNG."""
    path = Path(path)
    save_png(distributions_figure(dists, names), path)
    return path


def distributions_figure(dists: Sequence[IntersectionDistributions], names: Sequence[str] | None = None):
    """The figure of :func:`plot_distributions` (one panel per intersection)."""
    n = len(dists)
    ncols = min(MAX_COLUMNS, n)
    nrows = int(math.ceil(n / ncols))
    fig = new_figure((PANEL_SIZE_IN[0] * ncols, PANEL_SIZE_IN[1] * nrows), dpi=HISTORY_DPI,
                     layout="tight")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for k, d in enumerate(dists):
        ax = axes[k // ncols][k % ncols]
        v, cdf = d.cdf()
        ax.bar(v, d.queue_delay_s.probs, width=bar_width_s(v), color="tab:blue", alpha=0.7,
               label=f"PMF (n = {d.n_cycles} cycles)", gid="pmf")
        ax.step(v, cdf, where="post", color="tab:red", label="CDF", gid="cdf")
        title = names[k] if names is not None else f"Signal {k + 1}"
        ax.set_title(f"{title}\nmean {d.queue_delay_s.mean:.2f} s, std {d.queue_delay_s.std:.2f} s",
                     fontsize=8)
        ax.set_xlabel("queue delay alpha [s]", fontsize=8)
        ax.set_ylabel("probability [-]", fontsize=8)
        ax.set_ylim(0.0, 1.05)
        ax.legend(fontsize=7, loc="upper left")
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].axis("off")
    return fig
