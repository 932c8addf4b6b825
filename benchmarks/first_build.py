"""Time the first build of an object set: one build process against one per core, from empty caches.

A fresh install builds every object of `realworld` before its first trial (convex decomposition,
SDF, stable poses). Both conditions start from their own empty cache, choose the set's objects the
same way (`set_entries`, with its stroke-fit verdicts: "selection") and build them with
`build_entries` (CoACD runs one thread a mesh, so the speed-up comes from building objects side by
side); then the warm cache is read back (the cache-hit time every later run pays).

Run:  python -m benchmarks.first_build [--set realworld] [--objects 20] [--conditions TEXT]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.machine import write_result
from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import build_entries, set_entries

RESULTS = Path(__file__).parent / "results" / "first_build.json"


def _build(set_name: str, objects: int, workers: int) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        cache = AssetCache(Path(tmp))
        start = time.perf_counter()
        entries = set_entries(set_name, cache)[:objects]
        chosen = time.perf_counter()
        results = build_entries(entries, PipelineConfig(), cache, workers=workers)
        built = time.perf_counter()
        again = build_entries(entries, PipelineConfig(), cache, workers=workers)
        read = time.perf_counter()
    failed = [r.entry.name for r in results if r.asset is None]
    assert all(r.cached for r in again), "the warm cache rebuilt an object"
    return {
        "workers": workers,
        "objects": len(entries),
        "failed": failed,
        "selection_s": round(chosen - start, 1),
        "build_s": round(built - chosen, 1),
        "cache_hit_s": round(read - built, 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--set", dest="set_name", default="realworld")
    parser.add_argument("--objects", type=int, default=20, help="the set's first N objects")
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    serial = _build(args.set_name, args.objects, 1)
    parallel = _build(args.set_name, args.objects, cores)
    cold = parallel["build_s"]
    write_result(
        RESULTS,
        f"python -m benchmarks.first_build --set {args.set_name} --objects {args.objects}",
        args.conditions,
        one_process=serial,
        every_core=parallel,
        speedup=round(serial["build_s"] / cold, 2) if cold else None,
        cache_hit_ratio=round(parallel["cache_hit_s"] / cold, 4) if cold else None,
    )


if __name__ == "__main__":
    main()
