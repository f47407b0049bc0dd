"""A small histogram of influences per vertex: how many vertices have 0, 1, 2, ...
non-zero weights, for the weights on screen and, after a repair, for those before it."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
from matplotlib.figure import Figure

BEFORE_COLOR = "#9aa0aa"
AFTER_COLOR = "#3b8bd0"
LIMIT_COLOR = "#e0a030"


def histogram(influences: np.ndarray, length: int = 0) -> np.ndarray:
    """(M,) int: how many vertices have 0, 1, ... M-1 influences, for (N,) counts;
    at least ``length`` long."""
    return np.bincount(np.asarray(influences, dtype=np.int64), minlength=length)


class InfluencePlot(FigureCanvasQTAgg):
    """Bars of vertices per influence count; ``show(after, before=None, limit=K)``.

    ``bars`` holds the plotted counts by series ("after", and "before" when given),
    for tests and anyone reading numbers rather than pixels.
    """

    def __init__(self, parent=None) -> None:
        figure = Figure(figsize=(3.2, 1.7), dpi=90, layout="constrained")
        super().__init__(figure)
        self.setParent(parent)
        self.setMinimumHeight(130)
        self.axes = figure.add_subplot()
        self.bars: dict[str, np.ndarray] = {}

    def show_counts(
        self, after: np.ndarray, before: np.ndarray | None = None, limit: int | None = None
    ) -> None:
        """(N,) influences per vertex now and, if given, before the last repair; a
        dashed line past ``limit`` (the K of too-many-influences)."""
        most = max(int(np.max(c, initial=0)) for c in (after, () if before is None else before))
        length = 1 + most
        self.bars = {"after": histogram(after, length)}
        if before is not None:
            self.bars["before"] = histogram(before, length)
        axes = self.axes
        axes.clear()
        x = np.arange(length)
        if before is None:
            axes.bar(x, self.bars["after"], width=0.8, color=AFTER_COLOR, label="now")
        else:
            axes.bar(x - 0.2, self.bars["before"], 0.4, color=BEFORE_COLOR, label="before")
            axes.bar(x + 0.2, self.bars["after"], 0.4, color=AFTER_COLOR, label="after")
        if limit is not None and limit < length:
            axes.axvline(limit + 0.5, color=LIMIT_COLOR, linestyle="--", linewidth=1)
        axes.set_xlabel("influences per vertex", fontsize=8)
        axes.set_ylabel("vertices", fontsize=8)
        axes.set_xticks(x if length <= 16 else x[:: max(1, length // 8)])
        axes.tick_params(labelsize=7)
        axes.legend(fontsize=7, frameon=False)
        self.draw_idle()
