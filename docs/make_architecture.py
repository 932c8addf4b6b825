"""Draw docs/images/architecture.png: graspbench's one-way data flow and who imports what.

Run:  python docs/make_architecture.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

OUT = Path(__file__).parent / "images" / "architecture.png"
HARNESS = "#dbe8f6"
POLICY = "#fbe3cf"
SHARED = "#e3f1dc"
STORE = "#ece3f3"
BOX_W, BOX_H = 2.3, 1.15

# (label, package, x, y, colour): the stages, left to right along the data flow.
STAGES = (
    ("mesh file /\ngenerator", "", 0.0, 3.0, "#f4f4f4"),
    ("ObjectAsset\nhulls, mass, SDF,\nstable poses", "harness/assets", 2.9, 3.0, HARNESS),
    ("SceneSpec\nobjects, poses, cell", "harness/scene\nharness/env/scenes.py", 5.8, 3.0, HARNESS),
    ("MjModel / MjData\nUR10e + 2F-85, settled", "harness/sim", 8.7, 3.0, HARNESS),
    ("Observation\ndepth, fused cloud,\nsegmentation", "harness/perception", 8.7, 1.3, HARNESS),
    ("Policy\nranked Grasp[]", "policies/ (learned models:\npolicies/learned, lazily)", 5.8, 1.3, POLICY),
    ("Executor + predicate\nGraspOutcome, Cause", "harness/execution", 2.9, 1.3, HARNESS),
    ("TrialRecord\nSQLite store", "harness/runner\nharness/store.py", 0.0, 1.3, STORE),
    ("metrics, intervals,\nreport", "harness/report", 0.0, -0.4, STORE),
)
# Arrows between stage indices: the data each hands on.
FLOW = ((0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 7), (7, 8))
VOCABULARY = (
    "shared vocabulary (torch-free, imports no harness; both sides use it)\n"
    "policies/grasp.py (Grasp)  ·  policies/gripper.py (GripperSpec, ROBOTIQ_2F85)  ·  "
    "policies/observation.py (keys)  ·  policies/cloud.py (the one cloud)"
)


def _box(ax: Axes, label: str, package: str, x: float, y: float, colour: str) -> None:
    ax.add_patch(
        FancyBboxPatch(
            (x, y),
            BOX_W,
            BOX_H,
            boxstyle="round,pad=0.04,rounding_size=0.12",
            fc=colour,
            ec="#555555",
            lw=1.0,
        )
    )
    ax.text(x + BOX_W / 2, y + BOX_H * 0.66, label, ha="center", va="center", fontsize=8.5)
    if package:
        ax.text(x + BOX_W / 2, y + 0.06, package, ha="center", va="bottom", fontsize=7, color="#333399")


def _anchor(i: int, j: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """Start and end points of the arrow from stage i to stage j (box edges facing each other)."""
    _, _, xi, yi, _ = STAGES[i]
    _, _, xj, yj, _ = STAGES[j]
    if abs(yi - yj) < 1e-9:
        left_to_right = xj > xi
        start = (xi + (BOX_W if left_to_right else 0.0), yi + BOX_H / 2)
        end = (xj + (0.0 if left_to_right else BOX_W), yj + BOX_H / 2)
        return start, end
    return (xi + BOX_W / 2, yi), (xj + BOX_W / 2, yj + BOX_H)


def main() -> None:
    fig, ax = plt.subplots(figsize=(11.5, 5.2))
    for label, package, x, y, colour in STAGES:
        _box(ax, label, package, x, y, colour)
    for i, j in FLOW:
        start, end = _anchor(i, j)
        ax.add_patch(
            FancyArrowPatch(start, end, arrowstyle="-|>", mutation_scale=14, lw=1.3, color="#444444")
        )
    ax.add_patch(FancyBboxPatch((0.0, -1.6), 11.0, 0.65, boxstyle="round,pad=0.04", fc=SHARED, ec="#557755"))
    ax.text(5.5, -1.27, VOCABULARY, ha="center", va="center", fontsize=8)
    ax.text(
        5.5,
        4.5,
        "one-way data flow: each stage reads only what the stage before it produced",
        ha="center",
        fontsize=10,
        weight="bold",
    )
    ax.text(
        3.6,
        0.0,
        "policies never import harness; harness imports no torch;\nreports read only stored records",
        fontsize=7.5,
        color="#663333",
    )
    ax.set_xlim(-0.3, 11.3)
    ax.set_ylim(-1.8, 4.8)
    ax.axis("off")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=130, bbox_inches="tight")


if __name__ == "__main__":
    main()
