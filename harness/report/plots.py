"""PNG figures of a report: rates with their intervals, and how attempts ended.

matplotlib is imported inside the functions (so `import harness` stays light), and each figure gets
its own Agg canvas instead of switching pyplot's global backend, so a caller's interactive
matplotlib session is left alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from harness.execution.outcome import Cause
from harness.report.metrics import PERCENT
from harness.report.tables import Estimate, PolicySummary, protocol_order

DPI = 150
BAR_GROUP_WIDTH = 0.8
"""Fraction of a metric's slot taken by its bars (one per policy)."""
FIG_HEIGHT_IN = 4.0
FIG_WIDTH_PER_GROUP_IN = 1.6
MIN_FIG_WIDTH_IN = 5.0
CAPSIZE = 3
Y_HEADROOM = 1.05
"""Room above 100 % so an interval that reaches 100 % shows its cap."""
CAUSE_COLOURS = {
    Cause.SUCCESS: "#2ca02c",
    Cause.NO_GRASP: "#7f7f7f",
    Cause.INVALID_ACTION: "#c7c7c7",
    Cause.UNREACHABLE: "#9467bd",
    Cause.APPROACH_COLLISION: "#d62728",
    Cause.MISSED: "#ff7f0e",
    Cause.SLIPPED: "#e377c2",
    Cause.DROPPED: "#8c564b",
    Cause.WRONG_OBJECT: "#17becf",
    Cause.SIM_UNSTABLE: "#000000",
    Cause.POLICY_ERROR: "#bcbd22",
    Cause.HARNESS_ERROR: "#aec7e8",
}
"""Fixed per cause so the same cause has the same colour in every report."""


def _rate_columns(summaries: Sequence[PolicySummary]) -> list[tuple[str, str, str]]:
    """(label, protocol, "sr" | "scr") per bar group, in the paper table's column order."""
    columns = []
    for name, kind in protocol_order(summaries):
        columns.append((f"{name}\nSR", name, "sr"))
        if kind == "clutter":
            columns.append((f"{name}\nSCR", name, "scr"))
    return columns


def plot_success_rates(summaries: Sequence[PolicySummary], path: str | Path) -> Path:
    """Grouped bars: SR (and SCR for clutter protocols) per policy, with 95 % interval bars."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415 (lazy: keep imports light)
    from matplotlib.figure import Figure  # noqa: PLC0415

    columns = _rate_columns(summaries)
    width = max(MIN_FIG_WIDTH_IN, FIG_WIDTH_PER_GROUP_IN * max(1, len(columns)))
    fig = Figure(figsize=(width, FIG_HEIGHT_IN), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    bar = BAR_GROUP_WIDTH / max(1, len(summaries))
    for i, s in enumerate(summaries):
        xs, heights, low_err, high_err = [], [], [], []
        for j, (_, protocol, metric) in enumerate(columns):
            p = s.get(protocol)
            estimate: Estimate | None = None if p is None else (p.sr if metric == "sr" else p.scr)
            if estimate is None or estimate.value.n == 0:
                continue
            value = PERCENT * estimate.value.rate
            low, high = PERCENT * estimate.interval.low, PERCENT * estimate.interval.high
            xs.append(j - BAR_GROUP_WIDTH / 2 + bar * (i + 0.5))
            heights.append(value)
            low_err.append(value - low if math.isfinite(low) else 0.0)
            high_err.append(high - value if math.isfinite(high) else 0.0)
        ax.bar(xs, heights, bar, yerr=[low_err, high_err], capsize=CAPSIZE, label=s.policy)
    ax.set_xticks(range(len(columns)), [label for label, _, _ in columns])
    ax.set_ylim(0, PERCENT * Y_HEADROOM)
    ax.set_ylabel("rate (%) with 95% interval")
    ax.set_title("Success and scene completion rates")
    if columns:
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize="small")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, format="png")
    return out


def plot_cause_counts(summaries: Sequence[PolicySummary], path: str | Path) -> Path:
    """Stacked bars: how each policy's attempts ended, one bar per (policy, protocol)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415 (lazy: keep imports light)
    from matplotlib.figure import Figure  # noqa: PLC0415

    bars = [(f"{s.policy}\n{p.protocol}", p.causes) for s in summaries for p in s.protocols]
    width = max(MIN_FIG_WIDTH_IN, FIG_WIDTH_PER_GROUP_IN * max(1, len(bars)))
    fig = Figure(figsize=(width, FIG_HEIGHT_IN), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    bottoms = [0] * len(bars)
    for cause in Cause:
        counts = [causes.count(cause) for _, causes in bars]
        if not any(counts):
            continue
        ax.bar(range(len(bars)), counts, BAR_GROUP_WIDTH, bottom=bottoms, label=cause.value,
               color=CAUSE_COLOURS[cause])  # fmt: skip
        bottoms = [b + c for b, c in zip(bottoms, counts, strict=True)]
    ax.set_xticks(range(len(bars)), [label for label, _ in bars])
    ax.set_ylabel("trials (attempts and no-grasp ends)")
    ax.set_title("How attempts ended")
    if any(bottoms):
        ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize="small")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, format="png")
    return out
