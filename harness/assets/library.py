"""Object sets by name: the shipped procedural sets and the sets a user imported.

A set is a list of entries (name, mesh source, options). Procedural sets are pure functions of
(name, seed); imported sets are JSON manifests under `<cache root>/sets/`, recording each
mesh's path, its content digest and its options, so a moved or edited file is noticed.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from harness.assets.asset import ObjectAsset
from harness.assets.cache import AssetCache
from harness.assets.config import ObjectOptions, PipelineConfig
from harness.assets.load import MESH_SUFFIXES
from harness.assets.pipeline import FileSource, MeshSource, ProceduralSource, asset_key, build_asset
from harness.assets.procedural.sets import SET_NAMES, procedural_set, source_version
from harness.atomic_file import write_text_atomic
from harness.errors import AssetError, ConfigError

MANIFEST_VERSION = 1
_SET_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


@dataclass(frozen=True)
class SetEntry:
    """One object of a set: its name in the set, where its mesh comes from, its options."""

    name: str
    source: MeshSource
    options: ObjectOptions


#: Folder of the asset cache that keeps `realworld`'s stroke-fit verdicts.
STROKE_FIT_MEMO = "stroke_fit"


def sets_dir(cache: AssetCache) -> Path:
    return cache.root / "sets"


def imported_set_names(cache: AssetCache) -> list[str]:
    folder = sets_dir(cache)
    return sorted(p.stem for p in folder.glob("*.json")) if folder.is_dir() else []


def available_sets(cache: AssetCache) -> list[str]:
    return [*SET_NAMES, *imported_set_names(cache)]


def set_entries(set_name: str, cache: AssetCache, seed: int = 0) -> list[SetEntry]:
    """The entries of a procedural or imported set; ConfigError listing the sets if unknown."""
    if set_name in SET_NAMES:
        return [
            SetEntry(
                name=spec.name,
                source=ProceduralSource(spec, set_name, source_version(spec)),
                options=ObjectOptions(scale=1.0, density_kg_m3=spec.density_kg_m3),
            )
            for spec in procedural_set(set_name, seed, memo_dir=cache.root / STROKE_FIT_MEMO)
        ]
    path = sets_dir(cache) / f"{set_name}.json"
    if not path.is_file():
        raise ConfigError(
            f"unknown object set {set_name!r}; available: {', '.join(available_sets(cache))} "
            "(import meshes with `graspbench assets import PATH --set NAME`)"
        )
    manifest = json.loads(path.read_text())
    return [
        SetEntry(
            name=e["name"], source=FileSource(Path(e["path"])), options=ObjectOptions.from_json(e["options"])
        )
        for e in manifest["objects"]
    ]


def mesh_files(paths: Sequence[Path]) -> list[Path]:
    """Expand folders to the mesh files in them (sorted, recursive); files are kept as given."""
    out: list[Path] = []
    for path in paths:
        if path.is_dir():
            found = sorted(p for p in path.rglob("*") if p.suffix.lower() in MESH_SUFFIXES and p.is_file())
            if not found:
                raise AssetError(
                    str(path), "folder holds no mesh files", f"use files ending in {MESH_SUFFIXES}"
                )
            out.extend(found)
        else:
            out.append(path)
    return out


def check_import_set_name(set_name: str) -> None:
    """An imported set needs a new, file-safe name."""
    if set_name in SET_NAMES:
        raise ConfigError(f"set {set_name!r} is a shipped procedural set; import into another name")
    if not _SET_NAME.fullmatch(set_name):
        raise ConfigError(f"set name {set_name!r} is not valid; use letters, digits, '_', '-' and '.'")


def record_import(
    set_name: str,
    entries: Sequence[tuple[SetEntry, ObjectAsset]],
    cache: AssetCache,
    config: PipelineConfig,
) -> Path:
    """Add (or replace, by name) objects in an imported set's manifest, atomically.

    Each object records its options and the pipeline settings it was built with, so a rebuild on
    any machine makes the same object (nothing in a build depends on the machine's speed).
    """
    check_import_set_name(set_name)
    folder = sets_dir(cache)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{set_name}.json"
    objects: dict[str, dict[str, Any]] = {}
    if path.is_file():
        objects = {o["name"]: o for o in json.loads(path.read_text())["objects"]}
    for entry, asset in entries:
        assert isinstance(entry.source, FileSource)
        objects[entry.name] = {
            "name": entry.name,
            "path": str(entry.source.path.resolve()),
            "options": entry.options.to_json(),
            "pipeline": config.key_json(),
            "key": asset.key,
        }
    manifest = {
        "version": MANIFEST_VERSION,
        "set": set_name,
        "objects": sorted(objects.values(), key=_by_name),
    }
    write_text_atomic(path, json.dumps(manifest, indent=1))
    return path


def _by_name(obj: dict[str, Any]) -> str:
    return str(obj["name"])


@dataclass(frozen=True)
class BuildResult:
    """The outcome of building one entry: an asset, or the error that stopped it."""

    entry: SetEntry
    asset: ObjectAsset | None
    cached: bool
    error: str | None


def build_entries(
    entries: Sequence[SetEntry],
    config: PipelineConfig,
    cache: AssetCache,
    *,
    workers: int = 1,
    on_result: Callable[[BuildResult], None] | None = None,
) -> list[BuildResult]:
    """Build entries, those not in the cache in up to `workers` processes at once (CoACD runs one
    thread a mesh); one bad mesh never stops the rest.

    Cached entries load here (milliseconds each), so a warm cache starts no process. Results come
    back in entry order whatever the completion order.
    """
    results: dict[int, BuildResult] = {}

    def done(i: int, result: BuildResult) -> None:
        results[i] = result
        if on_result:
            on_result(result)

    missing = [i for i, e in enumerate(entries) if not cache.contains(asset_key(e.source, e.options, config))]
    parallel = set(missing) if workers > 1 and len(missing) > 1 else set()
    for i, entry in enumerate(entries):
        if i not in parallel:
            done(i, _build_one(entry, config, cache.root))
    if parallel:
        processes = min(workers, len(parallel))
        with ProcessPoolExecutor(max_workers=processes, mp_context=get_context("spawn")) as pool:
            futures = {pool.submit(_build_one, entries[i], config, cache.root): i for i in sorted(parallel)}
            for future in as_completed(futures):
                done(futures[future], future.result())
    return [results[i] for i in range(len(entries))]


def _build_one(entry: SetEntry, config: PipelineConfig, root: Path) -> BuildResult:
    try:
        asset, cached = build_asset(entry.source, entry.name, entry.options, config, AssetCache(root))
    except AssetError as exc:
        return BuildResult(entry, None, False, str(exc))
    except Exception as exc:  # a library crash on one mesh must not lose the others
        return BuildResult(entry, None, False, f"{entry.source.label}: {type(exc).__name__}: {exc}")
    return BuildResult(entry, asset, cached, None)
