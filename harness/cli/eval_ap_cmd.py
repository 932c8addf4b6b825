"""`graspbench eval-ap`: GraspNet-1Billion AP of policies on an evaluation split."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from rich.console import Console
from rich.table import Table

from harness.ap.evaluate import EvalRow, evaluate_split, summarise
from harness.ap.metrics import PROTOCOLS
from harness.datagen.plan import Split
from harness.datagen.split import default_split_dir
from policies.registry import get_policy


@dataclass(frozen=True)
class EvalAp:
    """AP (standard and object-balanced), AP0.8 and AP0.4 of each policy on a datagen split."""

    policies: tuple[str, ...] = ("antipodal", "random")
    """Policies by name, entry point or module:attr (as `graspbench run --policies`)."""
    split: Split = "seen"
    """The evaluation split: seen, similar or novel (or train)."""
    data: Path | None = None
    """The split's folder (default: where `graspbench datagen --split SPLIT` writes it)."""
    seed: int = 0
    """The split's datagen seed (its default folder) and the policies' seed (one stream per scene)."""
    scores: Path | None = None
    """Per-scene scores, JSON lines (default: eval_ap_<split>.jsonl in the current folder)."""

    def run(self) -> int:
        data = self.data or default_split_dir(self.split, self.seed)
        policies = [get_policy(name) for name in self.policies]
        out = self.scores or Path(f"eval_ap_{self.split}.jsonl")
        console = Console(stderr=True)
        with out.open("w") as fh:

            def write(row: EvalRow) -> None:
                fh.write(json.dumps(row.to_json()) + "\n")
                if row.protocol == PROTOCOLS[0]:
                    console.print(f"scene {row.scene} {row.policy}: AP {100 * row.ap:.1f}", highlight=False)

            rows = evaluate_split(data, policies, self.seed, on_row=write)
        summary = summarise(rows)
        table = Table(title=f"GraspNet AP, split {self.split!r} ({data})")
        table.add_column("policy")
        for protocol in PROTOCOLS:
            for metric in ("AP", "AP0.8", "AP0.4"):
                table.add_column(f"{protocol} {metric}", justify="right")
        for policy, by_protocol in summary.items():
            cells = [f"{by_protocol[p][m]:.2f}" for p in PROTOCOLS for m in ("AP", "AP0.8", "AP0.4")]
            table.add_row(policy, *cells)
        Console().print(table)
        print(json.dumps({"split": self.split, "data": str(data), "scores": str(out), "summary": summary}))
        return 0
