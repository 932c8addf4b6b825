"""Build the labels of many objects in parallel worker processes, each cached per object."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import SetEntry, build_entries
from harness.labels.object_labels import LabelConfig
from harness.labels.store import object_labels


@dataclass(frozen=True)
class LabelResult:
    """One object's outcome: counts per mu (None if its asset failed), seconds, whether cached."""

    name: str
    counts: dict[float, int] | None
    seconds: float
    cached: bool
    error: str = ""

    @property
    def valid(self) -> int:
        return sum(c for mu, c in (self.counts or {}).items() if mu > 0)


def label_one(entry: SetEntry, root: Path, config: LabelConfig) -> LabelResult:
    """Labels of one entry (its asset loaded from, or built into, the cache at `root`)."""
    cache = AssetCache(root)
    [result] = build_entries([entry], PipelineConfig(), cache)
    if result.asset is None:
        return LabelResult(entry.name, None, 0.0, False, f"asset failed to build: {result.error}")
    start = time.perf_counter()
    labels, cached = object_labels(result.asset, cache, config)
    return LabelResult(entry.name, labels.counts_per_mu(), time.perf_counter() - start, cached)


def build_labels(
    entries: Sequence[SetEntry],
    root: Path,
    config: LabelConfig,
    workers: int,
    on_result: Callable[[int, LabelResult], None] | None = None,
) -> list[LabelResult]:
    """Labels of every entry on `workers` processes; `on_result(done, result)` as each finishes."""
    results: list[LabelResult] = []
    with ProcessPoolExecutor(max_workers=max(1, workers), mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(label_one, e, root, config) for e in entries]
        for done, future in enumerate(as_completed(futures), 1):
            result = future.result()
            results.append(result)
            if on_result is not None:
                on_result(done, result)
    return results
