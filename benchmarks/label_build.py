"""Measure the cold build of the grasp labels of every `train`, `similar` and `novel` object.

The objects' assets must already be built (`graspbench assets build --set NAME`, or the asset
benchmark): their build is not label cost; objects whose asset build fails are listed, not
labelled. Labels are built into the cache's own label store, which must not hold them yet
(`--fresh`: a temporary store whose `objects` folder links to the real one), on every core, as
`graspbench labels build --set NAME` does. Writes the wall time per set and in all, each object's
seconds and counts, and the machine.

Run:  python -m benchmarks.label_build [--cache DIR] [--sets train similar novel] [--workers N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks.machine import machine_info
from harness.assets.cache import AssetCache, default_cache_root
from harness.assets.config import PipelineConfig
from harness.assets.library import set_entries
from harness.assets.pipeline import asset_key
from harness.labels.build import build_labels
from harness.labels.object_labels import LabelConfig

DEFAULT_SETS = ("train", "similar", "novel")
BUDGET_S = 30 * 60


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cache", type=Path, default=None, help="asset cache holding the built objects")
    parser.add_argument("--sets", nargs="*", default=list(DEFAULT_SETS))
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "label_build.json")
    parser.add_argument(
        "--fresh", action="store_true", help="build into a temporary label store (default: the cache's own)"
    )
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    args = parser.parse_args()
    assets = AssetCache(args.cache or default_cache_root())
    config = LabelConfig()
    entries = {name: set_entries(name, assets) for name in args.sets}
    built = {
        name: [e for e in es if assets.contains(asset_key(e.source, e.options, PipelineConfig()))]
        for name, es in entries.items()
    }
    missing = {
        name: sorted({e.name for e in es} - {e.name for e in built[name]}) for name, es in entries.items()
    }
    if any(len(built[name]) < len(es) / 2 for name, es in entries.items()):
        # A few objects whose asset build fails are reported; most missing means nothing was built.
        raise SystemExit(
            f"assets not built: {missing}; build them first with `graspbench assets build --set NAME` "
            "(their build is not label cost)"
        )
    sets: dict[str, dict] = {}
    objects: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        root = assets.root
        if args.fresh:
            root = Path(tmp)
            (root / "objects").symlink_to(assets.root / "objects")
        total_start = time.perf_counter()
        for name, es in built.items():
            start = time.perf_counter()
            results = build_labels(es, root, config, args.workers)
            wall = time.perf_counter() - start
            ok = [r for r in results if r.counts is not None]
            if any(r.cached for r in ok):
                raise SystemExit(
                    f"labels of {name} were already in {root / 'labels'}: a cold build cannot be measured "
                    "there; rerun with --fresh (a temporary label store beside the same assets)"
                )
            for r in results:
                objects.append({"set": name, "name": r.name, "seconds": round(r.seconds, 2), "valid": r.valid,
                                "error": r.error})  # fmt: skip
            sets[name] = {
                "objects": len(es),
                "asset_not_built": missing[name],
                "failed": [r.name for r in results if r.counts is None],
                "wall_s": round(wall, 1),
                "object_s_median": round(statistics.median(r.seconds for r in ok), 2) if ok else None,
                "object_s_max": round(max(r.seconds for r in ok), 2) if ok else None,
                "valid_share_median": round(
                    statistics.median(r.valid / sum((r.counts or {}).values()) for r in ok), 5
                )
                if ok
                else None,
            }
            print(name, json.dumps(sets[name]), flush=True)
        total = time.perf_counter() - total_start
    result = {
        "machine": machine_info(),
        "conditions": args.conditions or "not stated",
        "workers": args.workers,
        "label_config": config.key_json(),
        "total_wall_s": round(total, 1),
        "budget_s": BUDGET_S,
        "within_budget": total <= BUDGET_S,
        "sets": sets,
        "objects": objects,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1))
    print(f"labels of {sum(s['objects'] for s in sets.values())} objects in {total:.0f} s "
          f"(budget {BUDGET_S} s)")  # fmt: skip


if __name__ == "__main__":
    main()
