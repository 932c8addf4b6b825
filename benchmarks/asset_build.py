"""Measure asset build time per object (cold), cache-hit time (warm) and CoACD's share.

Objects: the procedural `realworld` set and every real mesh under ../shared/objects (if present).
Baseline in the same run: CoACD alone on the same simplified mesh is the raw cost the pipeline
adds to; the cache hit is reported as a ratio against the cold build.

Run:  python -m benchmarks.asset_build [--shared PATH] [--out benchmarks/results/asset_build.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks.machine import machine_info
from harness.assets.cache import AssetCache
from harness.assets.config import ObjectOptions, PipelineConfig
from harness.assets.library import SetEntry, mesh_files, set_entries
from harness.assets.pipeline import FileSource, build_asset

DEFAULT_SHARED = Path(__file__).resolve().parents[2] / "shared" / "objects"


def measure(entries: list[SetEntry], group: str, config: PipelineConfig, cache: AssetCache) -> list[dict]:
    rows = []
    for entry in entries:
        start = time.perf_counter()
        try:
            asset, cached = build_asset(entry.source, entry.name, entry.options, config, cache)
        except Exception as exc:
            rows.append({"group": group, "name": entry.name, "error": str(exc)})
            print(f"{group}/{entry.name}: ERROR {exc}", flush=True)
            continue
        cold = time.perf_counter() - start
        assert not cached, "benchmark needs a fresh cache"
        hits = []
        for _ in range(3):
            start = time.perf_counter()
            _, cached = build_asset(entry.source, entry.name, entry.options, config, cache)
            hits.append(time.perf_counter() - start)
            assert cached
        hit = statistics.median(hits)
        r = asset.report
        rows.append(
            {
                "group": group,
                "name": entry.name,
                "cold_s": round(cold, 3),
                "hit_s": round(hit, 4),
                "hit_over_cold": round(hit / cold, 5),
                "stages_s": r.seconds,
                "input_faces": r.input_faces,
                "faces": r.faces,
                "hulls": r.hull_count,
                "coacd_threshold": r.coacd_threshold,
                "coacd_attempts": r.coacd_attempts,
                "inflation": round(r.hull_inflation, 3),
                "volume_error": round(r.volume_error, 4),
                "stable_poses": len(asset.stable_poses),
                "mass_kg": round(asset.physics.mass_kg, 4),
            }
        )
        print(
            f"{group}/{entry.name}: cold {cold:.1f} s "
            f"(coacd {r.seconds['coacd']:.1f} s, {r.hull_count} hulls), "
            f"hit {hit * 1000:.0f} ms, volume {r.volume_error:+.2%}",
            flush=True,
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--shared", type=Path, default=DEFAULT_SHARED, help="folder of real meshes")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "asset_build.json")
    parser.add_argument("--skip-procedural", action="store_true")
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    args = parser.parse_args()
    config = PipelineConfig()
    with tempfile.TemporaryDirectory() as tmp:
        cache = AssetCache(Path(tmp))
        rows: list[dict] = []
        if args.shared.is_dir():
            files = mesh_files([args.shared])
            rows += measure(
                [SetEntry(f.stem, FileSource(f), ObjectOptions()) for f in files], "shared", config, cache
            )
        if not args.skip_procedural:
            rows += measure(set_entries("realworld", cache), "realworld", config, cache)
    ok = [r for r in rows if "error" not in r]
    summary = {}
    for group in sorted({r["group"] for r in ok}):
        g = [r for r in ok if r["group"] == group]
        summary[group] = {
            "objects": len(g),
            "cold_s_median": round(statistics.median(r["cold_s"] for r in g), 2),
            "cold_s_max": max(r["cold_s"] for r in g),
            "coacd_s_max": max(r["stages_s"]["coacd"] for r in g),
            "hit_s_max": max(r["hit_s"] for r in g),
            "volume_error_max_abs": max(abs(r["volume_error"]) for r in g),
        }
    result = {
        "machine": machine_info(),
        "conditions": args.conditions or "not stated",
        "config": config.to_json(),
        "summary": summary,
        "objects": rows,
        "errors": [r for r in rows if "error" in r],
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
