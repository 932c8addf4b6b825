"""`graspbench datagen`: a split's scenes observed as the benchmark observes them, with labels."""

from __future__ import annotations

import json
import os
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import tyro

from harness.datagen.generate import DatagenConfig
from harness.datagen.plan import DEFAULT_SCENES, Split, SplitPlan
from harness.datagen.split import default_split_dir, run_split
from harness.perception.observation import ObservationConfig


@dataclass(frozen=True)
class Datagen:
    """Generate training (`--split train`) or evaluation (seen, similar, novel) scenes into a folder.

    Resumable: rerun the same command after an interruption and only the missing scenes are made.
    """

    split: Split = "train"
    """train (train objects), seen (train objects, new arrangements), similar or novel."""
    set_name: Annotated[str | None, tyro.conf.arg(name="set")] = None
    """Object set (default: the split's own: train, train, similar, novel)."""
    scenes: int | None = None
    """How many scenes (default: 256 for train, 30 for an evaluation split)."""
    seed: int = 0
    """Base seed of the split's scenes."""
    workers: int = 0
    """Worker processes (0: all cores)."""
    noise: str = "none"
    """Depth noise model, as `graspbench run --noise` (the benchmark's default: none)."""
    out: Path | None = None
    """Folder of the split's scenes (default: <cache root>/datagen/<split>-seed<seed>)."""

    def run(self) -> int:
        plan = SplitPlan(split=self.split, scenes=self.scenes or DEFAULT_SCENES[self.split], seed=self.seed)
        config = DatagenConfig(
            plan=plan, object_set=self.set_name, observation=ObservationConfig(mode="fused", noise=self.noise)
        )
        workers = self.workers if self.workers > 0 else max(1, os.cpu_count() or 1)
        start = time.perf_counter()

        def report(summary: dict[str, Any]) -> None:
            print(f"scene {summary['index']}: {summary['kind']}, {summary['objects']} objects, "
                  f"{summary['points']} points, {summary['bytes'] / 1e3:.0f} kB, "
                  f"{sum(summary['seconds'].values()):.1f} s", flush=True)  # fmt: skip

        out = self.out or default_split_dir(self.split, self.seed)
        result = run_split(config, out, workers, on_scene=report)
        elapsed = time.perf_counter() - start
        made = result.generated
        summary = {
            "split": self.split,
            "out": str(out),
            "generated": len(made),
            "already_there": result.skipped,
            "failed": result.failed,
            "wall_s": round(elapsed, 1),
            "bytes_per_scene_median": statistics.median(s["bytes"] for s in made) if made else None,
        }
        print(json.dumps(summary, indent=1))
        return 2 if result.failed else 0
