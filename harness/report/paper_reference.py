"""The paper's real-robot results, printed beside a paper-protocol run for context.

Table 4 of the paper (UR-10, RealSense D435i, KinectFusion reconstruction; 13 Dex-Net prints and 7
YCB objects): the numbers a simulated run of the same protocol is read against. They are not
paired with our trials and come from other objects and hardware, so no test compares them; the
report shows them as context, with the counts the paper gives (its 48.21 is 43/89 = 48.31 %).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from harness.report.tables import PolicySummary, protocol_order

PAPER_PROTOCOLS = {"isolated", "cluttered"}
PAPER_TABLE = (
    "Table 4 (real-world grasping), Generalizing 6-DoF Grasp Detection via Domain Prior Knowledge, CVPR 2024"
)


@dataclass(frozen=True)
class PaperRow:
    """One method's real-robot row: (successes, trials) per figure."""

    method: str
    isolated_sr: tuple[int, int]
    cluttered_sr: tuple[int, int]
    cluttered_scr: tuple[int, int]


PAPER_ROWS = (
    PaperRow("Baseline", (35, 60), (43, 89), (43, 50)),
    PaperRow("Ours (PCR + C-SJO)", (41, 60), (48, 74), (48, 50)),
)


def _cell(k: int, n: int) -> str:
    return f"{100 * k / n:.2f} ({k}/{n})"


def paper_reference_table(summaries: Sequence[PolicySummary]) -> str:
    """The paper's rows, if the run ran the paper's `isolated` or `cluttered` protocol, else ""."""
    names = {name for name, _ in protocol_order(summaries)}
    if not names & PAPER_PROTOCOLS:
        return ""
    lines = [
        f"For context, the paper's real-robot results ({PAPER_TABLE}); other objects and hardware, "
        "not paired with these trials:",
        "",
        "| Paper (real robot) | isolated SR (%) | cluttered SR (%) | cluttered SCR (%) |",
        "|---|---|---|---|",
    ]
    for row in PAPER_ROWS:
        lines.append(f"| {row.method} | {_cell(*row.isolated_sr)} | {_cell(*row.cluttered_sr)} | "
                     f"{_cell(*row.cluttered_scr)} |")  # fmt: skip
    lines += ["", "The paper prints 48.21 for the baseline's cluttered SR; its counts give 43/89 = 48.31."]
    return "\n".join(lines) + "\n"
