"""Queue-delay distributions learned from signal history (paper Fig. 5)."""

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


def plot_distributions(
    dists: Sequence[IntersectionDistributions], path: Path | str,
    names: Sequence[str] | None = None,
) -> Path:
    """Fig. 5: PMF (bars) and CDF (line) of the queue delay of every intersection, saved as PNG."""
    n = len(dists)
    ncols = min(MAX_COLUMNS, n)
    nrows = int(math.ceil(n / ncols))
    fig = new_figure((PANEL_SIZE_IN[0] * ncols, PANEL_SIZE_IN[1] * nrows), dpi=HISTORY_DPI,
                     layout="tight")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for k, d in enumerate(dists):
        ax = axes[k // ncols][k % ncols]
        v, cdf = d.cdf()
        ax.bar(v, d.queue_delay_s.probs, width=0.8 * (v[1] - v[0] if len(v) > 1 else 1.0),
               color="tab:blue", alpha=0.7, label="PMF")
        ax.step(v, cdf, where="post", color="tab:red", label="CDF")
        title = names[k] if names is not None else f"Signal {k + 1}"
        ax.set_title(f"{title}\nmean {d.queue_delay_s.mean:.2f} s, std {d.queue_delay_s.std:.2f} s",
                     fontsize=8)
        ax.set_xlabel("queue delay alpha [s]", fontsize=8)
        ax.set_ylim(0.0, 1.05)
        if k == 0:
            ax.legend(fontsize=7)
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].axis("off")
    path = Path(path)
    save_png(fig, path)
    return path
