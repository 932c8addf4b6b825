"""Generate one split's scenes: draw, settle, observe as the benchmark does, label, store.

Each scene is drawn by the benchmark's own scene path (`harness.env.scenes.draw_scene`), compiled
with the observation camera and observed by the same `Observer` (fused wrist sweep, the benchmark's
noise model) from a generator seeded by the scene's seed. Every cloud point gets the instance of
the object whose surface it lies on (the authors' nearest-model recipe, through the objects' SDFs:
within `instance_radius_m` of an object and nearer to it than to the table; else -1), and its
graspness by nearest-label transfer. Scene labels store, per object, which of its valid object
labels the scene blocks (packed bits); the object labels themselves stay in the label cache.

A recipe whose layout fails is redrawn with fewer objects (`harness.datagen.draw`); what was
dropped is stored in the scene and the manifest. A scene is written to `scene_NNNNN.npz` through
a temporary file and an atomic rename, so a killed run leaves only whole scenes, and a rerun
generates exactly the missing ones: every draw comes from the scene's own seed, so the output does
not depend on the worker count or on interruptions.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from harness.assets.asset import ObjectAsset
from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import build_entries, set_entries
from harness.datagen.draw import draw_recipe
from harness.datagen.plan import SPLIT_SETS, SceneRecipe, SplitPlan
from harness.env.config import EnvConfig
from harness.errors import ConfigError, GraspbenchError
from harness.labels.jaws import SdfField
from harness.labels.object_labels import LabelConfig
from harness.labels.scene_labels import SceneLabelConfig
from harness.labels.scene_truth import scene_truth
from harness.labels.store import labels_key
from harness.perception.observation import ObservationConfig, Observer, prepare_spec
from harness.scene.build import build_mjspec, set_scene_state
from harness.scene.spec import SceneSpec
from policies import observation as keys

# Bump when a stored scene's content changes for the same config.
DATAGEN_VERSION = "1"


@dataclass(frozen=True)
class DatagenConfig:
    """A split's generation: its plan, the object set, how scenes are observed and labelled.

    Attributes:
        plan: which scenes (`SplitPlan`).
        object_set: the set drawn from (default: the split's own, `SPLIT_SETS`).
        set_seed: seed of the procedural sets.
        observation: as `graspbench run` observes (fused wrist sweep, its noise model).
        labels, scene_labels: the label settings.
        instance_radius_m: a cloud point farther than this from every object is not an object's.
        objects_limit: draw from only the set's first N objects (None: all; small runs and tests).
    """

    plan: SplitPlan = field(default_factory=SplitPlan)
    object_set: str | None = None
    set_seed: int = 0
    observation: ObservationConfig = field(default_factory=lambda: ObservationConfig(mode="fused"))
    labels: LabelConfig = field(default_factory=LabelConfig)
    scene_labels: SceneLabelConfig = field(default_factory=SceneLabelConfig)
    instance_radius_m: float = 0.0075
    objects_limit: int | None = None

    @property
    def set_name(self) -> str:
        return self.object_set or SPLIT_SETS[self.plan.split]

    def to_json(self) -> dict[str, Any]:
        p, o = self.plan, self.observation
        return {
            "version": DATAGEN_VERSION,
            "plan": {"split": p.split, "scenes": p.scenes, "seed": p.seed,
                     "isolated_share": p.isolated_share, "max_objects": p.max_objects},
            "object_set": self.set_name,
            "set_seed": self.set_seed,
            "observation": {"mode": o.mode, "noise": o.noise, "n_views": o.n_views,
                            "max_points": o.max_points, "tsdf_voxel_m": o.tsdf_voxel_m,
                            "cloud_voxel_m": o.cloud_voxel_m},
            "labels": self.labels.key_json(),
            "labels_key": labels_key(self.labels),
            "scene_labels": vars(self.scene_labels),
            "instance_radius_m": self.instance_radius_m,
            "objects_limit": self.objects_limit,
        }  # fmt: skip


def scene_path(out: Path, index: int) -> Path:
    return out / f"scene_{index:05d}.npz"


def cloud_instances(
    points: np.ndarray, scene: SceneSpec, fields: Sequence[SdfField], radius_m: float
) -> np.ndarray:
    """(N,) int16 instance index of each cloud point (N, 3), -1 for none; `fields` in scene order."""
    best = np.full(len(points), np.inf)
    owner = np.full(len(points), -1, np.int16)
    for k, placed in enumerate(scene.objects):
        pose = placed.transform()
        local = (points - pose[:3, 3]) @ pose[:3, :3]
        field_ = fields[k]
        distance = np.abs(field_.beyond_grid(local, field_.trilinear(local)))
        closer = distance < best
        best[closer], owner[closer] = distance[closer], k
    above_table = points[:, 2] - scene.cell.table_top_z_m
    owner[(best > radius_m) | (best >= above_table)] = -1
    return owner


class DatagenRunner:
    """Generates scenes of one split in one worker process (`harness.runner.pool` protocol)."""

    def __init__(self, config: DatagenConfig, out: Path, cache_root: Path | None = None) -> None:
        self.config, self.out = config, out
        self.cache = AssetCache(cache_root) if cache_root else AssetCache()
        entries = set_entries(config.set_name, self.cache, config.set_seed)[: config.objects_limit]
        results = build_entries(entries, PipelineConfig(), self.cache)
        self.assets: dict[str, ObjectAsset] = {r.asset.name: r.asset for r in results if r.asset is not None}
        if not self.assets:
            raise ConfigError(f"no object of set {config.set_name!r} could be built")
        self.env = EnvConfig(assets=tuple(self.assets.values()), observation=config.observation)

    def run(self, recipe: SceneRecipe) -> dict[str, Any]:
        """Generate and store one scene; a scene already stored is skipped. Returns its summary, or
        {"index", "error"} when the scene cannot be made even with one object."""
        path = scene_path(self.out, recipe.index)
        if path.is_file():
            return {"index": recipe.index, "skipped": True}
        try:
            return self._generate(recipe, path)
        except GraspbenchError as exc:
            return {"index": recipe.index, "error": str(exc)}

    def _generate(self, recipe: SceneRecipe, path: Path) -> dict[str, Any]:
        start = time.perf_counter()
        drawn_scene = draw_recipe(recipe, self.assets, self.env)
        scene = drawn_scene.scene
        drawn = time.perf_counter()
        obs = self._observe(scene, np.random.default_rng([recipe.seed, 1]))
        observed = time.perf_counter()
        truth = scene_truth(scene, self.assets, self.cache, self.config.labels, self.config.scene_labels)
        mask = obs[keys.CLOUD_MASK]
        cloud, normals = obs[keys.CLOUD][mask].astype(np.float64), obs[keys.NORMALS][mask]
        instance = cloud_instances(cloud, scene, truth.model.fields, self.config.instance_radius_m)
        graspness = truth.labels.transfer_graspness(cloud, instance, self.config.scene_labels)
        labelled = time.perf_counter()
        arrays: dict[str, np.ndarray] = {
            "scene_json": np.array(json.dumps(scene.to_json())),
            "recipe_json": np.array(json.dumps(recipe.to_json())),
            "redraw_json": np.array(json.dumps(drawn_scene.redraw_json())),
            "cloud_m": cloud.astype(np.float16),
            "normals": normals.astype(np.float16),
            "instance": instance,
            "graspness": graspness.astype(np.float16),
        }
        for k, (grasps, blocked) in enumerate(zip(truth.labels.grasps, truth.labels.blocked, strict=True)):
            arrays[f"blocked_{k}"] = np.packbits(blocked)
            arrays[f"valid_count_{k}"] = np.array(len(grasps.index))
        _atomic_save(path, arrays)
        return {
            "index": recipe.index,
            "kind": recipe.kind,
            "objects": len(scene.objects),
            **({"redraw": drawn_scene.redraw_json()} if drawn_scene.dropped else {}),
            "points": len(cloud),
            "bytes": path.stat().st_size,
            "seconds": {"scene": drawn - start, "observe": observed - drawn, "labels": labelled - observed},
        }

    def _observe(self, scene: SceneSpec, rng: np.random.Generator) -> dict[str, np.ndarray]:
        spec = build_mjspec(scene, self.assets, self.env.sim)
        prepare_spec(spec, self.env.observation, scene.cell)
        model = spec.compile()
        data = mujoco.MjData(model)
        set_scene_state(model, data, scene)
        ids = {o.instance: i for i, o in enumerate(scene.objects)}
        with Observer(model, self.env.observation, ids, scene.cell) as observer:
            return observer.observe(data, rng)

    def close(self) -> None:
        """Nothing to release (observers are closed per scene)."""


def _atomic_save(path: Path, arrays: dict[str, np.ndarray]) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".scene-", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez_compressed(fh, allow_pickle=False, **arrays)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def build_runner(payload: tuple[DatagenConfig, Path, Path | None]) -> DatagenRunner:
    """The pool workers' factory (`harness.datagen.generate:build_runner`)."""
    config, out, cache_root = payload
    return DatagenRunner(config, out, cache_root)
