"""Run a split's generation over worker processes, resumably, with a manifest of what it holds."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.assets.asset import ObjectAsset
from harness.assets.cache import AssetCache, default_cache_root
from harness.assets.config import PipelineConfig
from harness.assets.library import build_entries, set_entries
from harness.atomic_file import write_text_atomic
from harness.datagen.generate import DatagenConfig, scene_path
from harness.datagen.plan import SceneRecipe
from harness.errors import ConfigError
from harness.runner.pool import WorkerPool

MANIFEST = "manifest.json"


def default_split_dir(split: str, seed: int) -> Path:
    """Where a split lives unless told otherwise: `<cache root>/datagen/<split>-seed<seed>`."""
    return default_cache_root() / "datagen" / f"{split}-seed{seed}"


@dataclass(frozen=True)
class SplitResult:
    """What one call generated: summaries of new scenes, skipped ones, and failures."""

    generated: list[dict[str, Any]]
    skipped: int
    failed: list[str]


def _manifest(config: DatagenConfig, recipes: list[SceneRecipe]) -> dict[str, Any]:
    """What the split is: its config and recipes (`redrawn` is added as scenes are made)."""
    return {"config": config.to_json(), "recipes": [r.to_json() for r in recipes]}


def stored_scenes(out: Path) -> list[Path]:
    """Every scene file of a finished split, in index order; ConfigError when the split is not whole."""
    path = out / MANIFEST
    if not path.is_file():
        raise ConfigError(f"{out} has no {MANIFEST}: make the split with `graspbench datagen --out {out}`")
    recipes = json.loads(path.read_text())["recipes"]
    paths = [scene_path(out, r["index"]) for r in recipes]
    missing = [r["index"] for r, p in zip(recipes, paths, strict=True) if not p.is_file()]
    if missing:
        raise ConfigError(
            f"{out} lacks {len(missing)} of its {len(recipes)} scenes ({missing[:10]}); rerun the "
            "`graspbench datagen` command that made it (it makes only the missing ones)"
        )
    return paths


def split_assets(out: Path, cache: AssetCache) -> dict[str, ObjectAsset]:
    """The built assets of the set a split was drawn from (as its manifest records), by name."""
    config = json.loads((out / MANIFEST).read_text())["config"]
    entries = set_entries(config["object_set"], cache, config["set_seed"])[: config["objects_limit"]]
    return {
        r.asset.name: r.asset for r in build_entries(entries, PipelineConfig(), cache) if r.asset is not None
    }


def _write_json(path: Path, value: dict[str, Any]) -> None:
    write_text_atomic(path, json.dumps(value, indent=1))


def run_split(
    config: DatagenConfig,
    out: Path,
    workers: int,
    cache_root: Path | None = None,
    on_scene: Callable[[dict[str, Any]], None] | None = None,
) -> SplitResult:
    """Generate the split's missing scenes into `out` (a manifest there must match `config`).

    The manifest's `redrawn` maps a scene index to the objects its recipe lost to make it fit.
    """
    cache = AssetCache(cache_root) if cache_root else AssetCache()
    entries = set_entries(config.set_name, cache, config.set_seed)[: config.objects_limit]
    # Scenes draw only objects that have an asset (a ball without a stable pose has none).
    names = [r.asset.name for r in build_entries(entries, PipelineConfig(), cache) if r.asset is not None]
    recipes = config.plan.recipes(names)
    out.mkdir(parents=True, exist_ok=True)
    manifest = _manifest(config, recipes)
    path = out / MANIFEST
    if path.is_file():
        stored = json.loads(path.read_text())
        if {k: stored.get(k) for k in manifest} != json.loads(json.dumps(manifest)):
            raise ConfigError(
                f"{out} holds scenes of another split or config ({path}); choose another --out or delete it"
            )
        manifest["redrawn"] = stored.get("redrawn", {})
    else:
        manifest["redrawn"] = {}
        _write_json(path, manifest)
    todo = [r for r in recipes if not scene_path(out, r.index).is_file()]
    generated: list[dict[str, Any]] = []
    failed: list[str] = []
    if todo:
        payload = (config, out, cache_root)
        with WorkerPool(min(workers, len(todo)), "harness.datagen.generate:build_runner", payload) as pool:
            for finished in pool.run(todo):
                if finished.result is None:
                    failed.append(f"scene {finished.job.index}: worker died (exit code {finished.exitcode})")
                    continue
                if "error" in finished.result:
                    failed.append(f"scene {finished.job.index}: {finished.result['error']}")
                    continue
                generated.append(finished.result)
                if "redraw" in finished.result:
                    manifest["redrawn"][str(finished.job.index)] = finished.result["redraw"]
                    _write_json(path, manifest)
                if on_scene is not None:
                    on_scene(finished.result)
    return SplitResult(generated, len(recipes) - len(todo), failed)
