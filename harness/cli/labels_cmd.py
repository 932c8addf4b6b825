"""`graspbench labels ...`: build the analytic grasp labels of a set, show one object's."""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import tyro
from rich.console import Console

from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import available_sets, build_entries, set_entries
from harness.errors import ConfigError
from harness.labels.build import LabelResult, build_labels
from harness.labels.object_labels import LabelConfig
from harness.labels.store import object_labels


@dataclass(frozen=True)
class LabelsBuild:
    """Build (or load) the grasp labels of every object of a set, in parallel, cached per object."""

    set_name: Annotated[str, tyro.conf.arg(name="set")]
    """The object set (`graspbench assets list` names them)."""
    workers: int = 0
    """Worker processes (0: all cores)."""
    points: int = LabelConfig.n_points
    """Grasp points per object (farthest-point sampled from its surface samples)."""
    seed: int = 0
    """Seed of the procedural sets."""

    def run(self) -> int:
        cache = AssetCache()
        entries = set_entries(self.set_name, cache, self.seed)
        workers = self.workers if self.workers > 0 else max(1, os.cpu_count() or 1)
        console = Console(stderr=True)

        def report(done: int, result: LabelResult) -> None:
            if result.counts is None:
                console.print(f"[{done}/{len(entries)}] {result.name}: {result.error}")
                return
            how = "cached" if result.cached else f"{result.seconds:.1f} s"
            print(f"[{done}/{len(entries)}] {result.name}: {result.valid} valid grasps ({how})", flush=True)

        start = time.perf_counter()
        results = build_labels(entries, cache.root, LabelConfig(n_points=self.points), workers, report)
        failed = sum(r.counts is None for r in results)
        elapsed = time.perf_counter() - start
        print(f"labels of {len(entries) - failed} objects of {self.set_name!r} in {elapsed:.0f} s")
        return 2 if failed else 0


@dataclass(frozen=True)
class LabelsShow:
    """Print one object's label counts per mu and draw its best labelled grasps (PNG)."""

    name: tyro.conf.Positional[str]
    """The object's name, as `graspbench assets list` prints it."""
    set_name: Annotated[str | None, tyro.conf.arg(name="set")] = None
    """The set to look in (default: every set)."""
    out: Path | None = None
    """Picture of the best grasps (default: labels_<name>.png in the current folder)."""
    points: int = LabelConfig.n_points
    """Grasp points per object (as `labels build --points`)."""
    seed: int = 0
    """Seed of the procedural sets."""

    def run(self) -> int:
        from harness.viz.label_plot import plot_best_grasps  # noqa: PLC0415 (matplotlib)

        cache = AssetCache()
        sets = [self.set_name] if self.set_name else available_sets(cache)
        matches = [e for s in sets for e in set_entries(s, cache, self.seed) if e.name == self.name]
        if not matches:
            raise ConfigError(
                f"no object named {self.name!r} in {', '.join(sets)}; see `graspbench assets list`"
            )
        [result] = build_entries(matches[:1], PipelineConfig(), cache)
        if result.asset is None:
            raise ConfigError(f"{self.name}: the asset failed to build: {result.error}")
        labels, _ = object_labels(result.asset, cache, LabelConfig(n_points=self.points))
        counts = labels.counts_per_mu()
        out = self.out or Path(f"labels_{self.name.replace('/', '_')}.png")
        shown = plot_best_grasps(labels, result.asset.surface_points, out, self.name)
        print(json.dumps({"object": self.name, "candidates": int(labels.mu.size),
                          "counts_per_mu": {f"{k:.1f}": v for k, v in counts.items()},
                          "picture": str(out), "shown": shown}, indent=1))  # fmt: skip
        return 0
