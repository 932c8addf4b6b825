"""Measure, per object, how faithful its collision hulls are and what the build costs.

Objects: every shipped procedural set (train, similar, novel; realworld is drawn from the last two
and shares their builds) and every real mesh under ../shared/objects (if present), those with the
masses of assets/masses/paper-real.csv. Per object: the faithful-hull search's threshold, attempts
and hull count, the union-of-hulls inflation and the collision surface's stand-off, the cold build
time with CoACD's share, and the cache-hit time as a ratio against the cold build.

Run:  python -m benchmarks.asset_build [--shared PATH] [--sets train similar novel] [--cache DIR]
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
from harness.assets.hull_fit import hull_standoff
from harness.assets.library import SetEntry, mesh_files, set_entries
from harness.assets.masses import load_masses, with_mass
from harness.assets.pipeline import FileSource, asset_key, build_asset

DEFAULT_SHARED = Path(__file__).resolve().parents[2] / "shared" / "objects"
PAPER_MASSES = Path(__file__).resolve().parents[1] / "assets" / "masses" / "paper-real.csv"
DEFAULT_SETS = ("train", "similar", "novel", "realworld")
# Stand-off sampled on the hulls' union and read from the asset's SDF grid (hull_fit.hull_standoff).
STANDOFF_METHOD = "sdf"
HULL_FLAGS = ("hulls_inflated", "hull_cap_reached", "coacd_over_budget")


def shared_entries(folder: Path) -> list[SetEntry]:
    """The real meshes as `assets import DIR --masses assets/masses/paper-real.csv` imports them."""
    table = load_masses(PAPER_MASSES)
    entries = []
    for path in mesh_files([folder]):
        entries.append(
            SetEntry(path.stem, FileSource(path), with_mass(ObjectOptions(), table.get(path.stem)))
        )
    return entries


class Journal:
    """Rows measured so far, one JSON line each, so a killed run resumes where it stopped."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: dict[str, dict] = {}
        if path.is_file():
            for line in path.read_text().splitlines():
                row = json.loads(line)
                self.rows[row["key"]] = row

    def add(self, row: dict) -> None:
        self.rows[row["key"]] = row
        with self.path.open("a") as fh:
            fh.write(json.dumps(row) + "\n")


def refresh_standoff(
    journal: Journal, key: str, entry: SetEntry, config: PipelineConfig, cache: AssetCache
) -> dict:
    """A journal row with its stand-off read from the cached asset's SDF grid (the pipeline's
    method since rows measured by the earlier ray-cast method were journalled)."""
    row = journal.rows[key]
    if row.get("standoff_method") == STANDOFF_METHOD:
        return row
    asset, _ = build_asset(entry.source, entry.name, entry.options, config, cache)
    worst, p99 = hull_standoff(asset.hulls, asset.sdf)
    row = {**row, "standoff_max_mm": round(1000 * worst, 2), "standoff_p99_mm": round(1000 * p99, 2)}
    journal.add({**row, "standoff_method": STANDOFF_METHOD})
    return journal.rows[key]


def measure(
    entries: list[SetEntry],
    group: str,
    config: PipelineConfig,
    cache: AssetCache,
    seen: set[str],
    journal: Journal,
) -> list[dict]:
    rows = []
    for entry in entries:
        key = asset_key(entry.source, entry.options, config)
        if key in seen:  # realworld's copy of a novel or similar object: built once
            continue
        seen.add(key)
        if key in journal.rows and cache.contains(key):
            rows.append(refresh_standoff(journal, key, entry, config, cache))
            continue
        if cache.contains(key):
            print(f"{group}/{entry.name}: already in the cache, not measured", flush=True)
            continue
        start = time.perf_counter()
        try:
            asset, cached = build_asset(entry.source, entry.name, entry.options, config, cache)
        except Exception as exc:
            rows.append({"group": group, "name": entry.name, "error": str(exc)})
            print(f"{group}/{entry.name}: ERROR {exc}", flush=True)
            continue
        cold = time.perf_counter() - start
        assert not cached, "the cache was filled while measuring"
        hits = []
        for _ in range(3):
            start = time.perf_counter()
            _, cached = build_asset(entry.source, entry.name, entry.options, config, cache)
            hits.append(time.perf_counter() - start)
            assert cached
        hit = statistics.median(hits)
        r = asset.report
        row = {
            "key": key,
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
            "standoff_max_mm": round(1000 * r.hull_standoff_max_m, 2),
            "standoff_p99_mm": round(1000 * r.hull_standoff_p99_m, 2),
            "faithful": r.hulls_faithful,
            "flags": [f for f in r.repairs if f in HULL_FLAGS],
            "volume_error": round(r.volume_error, 4),
            "stable_poses": len(asset.stable_poses),
            "mass_kg": round(asset.physics.mass_kg, 4),
            "standoff_method": STANDOFF_METHOD,
        }
        journal.add(row)
        rows.append(row)
        print(
            f"{group}/{entry.name}: cold {cold:.1f} s "
            f"(coacd {r.seconds['coacd']:.1f} s, {r.coacd_attempts} runs, {r.hull_count} hulls at "
            f"{r.coacd_threshold}), inflation {r.hull_inflation:.3f}, stand-off "
            f"{1000 * r.hull_standoff_max_m:.1f} mm, hit {hit * 1000:.0f} ms",
            flush=True,
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--shared", type=Path, default=DEFAULT_SHARED, help="folder of real meshes")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "asset_build.json")
    parser.add_argument("--sets", nargs="*", default=list(DEFAULT_SETS), help="procedural sets")
    parser.add_argument(
        "--cache", type=Path, default=None, help="cache to build into (default: a fresh temporary one)"
    )
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    args = parser.parse_args()
    config = PipelineConfig()
    with tempfile.TemporaryDirectory() as tmp:
        cache = AssetCache(args.cache or Path(tmp))
        rows: list[dict] = []
        seen: set[str] = set()
        journal = Journal(args.out.with_suffix(".partial.jsonl"))
        for name in args.sets:
            rows += measure(set_entries(name, cache), name, config, cache, seen, journal)
        if args.shared.is_dir():
            rows += measure(shared_entries(args.shared), "shared", config, cache, seen, journal)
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
            "inflation_max": max(r["inflation"] for r in g),
            "not_faithful": sorted(r["name"] for r in g if not r["faithful"]),
            "standoff_max_mm": max(r["standoff_max_mm"] for r in g),
            "hulls_max": max(r["hulls"] for r in g),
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
