"""The loss curves of a training run, from its CSV, as a PNG (matplotlib without pyplot state)."""

from __future__ import annotations

import csv
from pathlib import Path

# Columns of losses.csv that are bookkeeping, not loss terms.
_NOT_TERMS = {"global_step", "epoch", "step", "lr", "seconds"}


def plot_losses(csv_path: Path, png_path: Path) -> None:
    """One panel per loss term against the global step; nothing when there are no rows yet."""
    if not csv_path.is_file():
        return
    rows = list(csv.DictReader(csv_path.open()))
    if not rows:
        return
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415 (lazy: keep imports light)
    from matplotlib.figure import Figure  # noqa: PLC0415

    terms = [k for k in rows[0] if k not in _NOT_TERMS]
    steps = [int(r["global_step"]) for r in rows]
    cols = 4
    figure = Figure(figsize=(4 * cols, 2.6 * ((len(terms) + cols - 1) // cols)))
    FigureCanvasAgg(figure)
    for i, term in enumerate(terms):
        ax = figure.add_subplot((len(terms) + cols - 1) // cols, cols, i + 1)
        ax.plot(steps, [float(r[term]) for r in rows], linewidth=0.8)
        ax.set_title(term, fontsize=9)
        ax.set_xlabel("step", fontsize=8)
    figure.subplots_adjust(hspace=0.6, wspace=0.3, left=0.05, right=0.98, top=0.93, bottom=0.1)
    figure.savefig(png_path, dpi=80)
