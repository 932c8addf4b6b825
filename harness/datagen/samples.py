"""Datagen scenes as learning samples: a network's input and the scene's labels, in numpy.

A sample is one stored scene (`graspbench datagen`) with `n_points` of its fused cloud drawn at
random (with replacement where the cloud is smaller), its per-point objectness (instance >= 0) and
graspness, and every label point of its objects in the world with the scene's blocking applied
(a blocked label scores 0). Augmentation turns the whole scene about the table normal through the
cell centre by a random yaw, so the table stays a table (the authors tilt about x by up to 30
degrees, which tilts their table frame; their comment says z). Every draw comes from the generator
passed in, so a training run is a function of its seed. Torch never enters here: the learned
models' own code (`policies.learned.batch`) turns samples into tensors.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from harness.assets.asset import ObjectAsset
from harness.assets.cache import AssetCache
from harness.datagen.split import MANIFEST, split_assets, stored_scenes
from harness.labels.object_labels import LabelConfig, ObjectLabels
from harness.labels.store import object_labels
from harness.labels.views import grasp_rotations
from harness.scene.spec import SceneSpec
from policies.learned.sample import SceneSample


def yaw(angle_rad: float) -> np.ndarray:
    """(4, 4) rotation about world z."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    out = np.eye(4)
    out[:2, :2] = [[c, -s], [s, c]]
    return out


def template_roll(views_object: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """(V,) the angle to add to a template angle when the object's views (V, 3) are turned into the
    world by `rotation` (3, 3): GraspNet re-derives y0 from the world approach, so the object's
    angle-0 closing axis R y0 sits at this roll in the re-derived frame."""
    zero = np.zeros(1)
    y0 = grasp_rotations(-views_object, zero)[:, 0, :, 1] @ rotation.T  # (V, 3) object y0 in the world
    world = grasp_rotations(-views_object @ rotation.T, zero)[:, 0]  # (V, 3, 3)
    return np.arctan2((y0 * world[:, :, 2]).sum(1), (y0 * world[:, :, 1]).sum(1))


def scene_mu(labels: ObjectLabels, blocked_bits: np.ndarray) -> np.ndarray:
    """(P, V, A, D) the object's labels with those the scene blocks set to 0."""
    mu = labels.mu.copy()
    flat = mu.reshape(-1)
    valid = np.flatnonzero(flat)
    blocked = np.unpackbits(blocked_bits, count=len(valid)).astype(bool)
    flat[valid[blocked]] = 0
    return mu


class TrainingScenes:
    """The scenes of one datagen split as `SceneSample`s, with their objects' assets and labels
    (loaded once per object)."""

    def __init__(self, data: Path, n_points: int, cache: AssetCache | None = None) -> None:
        self.data, self.n_points = data, n_points
        self.files = stored_scenes(data)
        self.cache = cache or AssetCache()
        self.assets: dict[str, ObjectAsset] = split_assets(data, self.cache)
        stored = json.loads((data / MANIFEST).read_text())["config"]["labels"]
        fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in stored.items()}
        self.label_config = LabelConfig(**fields)
        self._labels: dict[str, ObjectLabels] = {}

    def __len__(self) -> int:
        return len(self.files)

    def digest(self) -> str:
        """sha256 over the manifest and every scene file: what a model card names as its data."""
        h = hashlib.sha256((self.data / MANIFEST).read_bytes())
        for path in self.files:
            h.update(path.name.encode())
            h.update(hashlib.sha256(path.read_bytes()).digest())
        return h.hexdigest()

    def labels(self, name: str) -> ObjectLabels:
        if name not in self._labels:
            self._labels[name] = object_labels(self.assets[name], self.cache, self.label_config)[0]
        return self._labels[name]

    def sample(self, index: int, rng: np.random.Generator, augment: bool = True) -> SceneSample:
        """Scene `index` with its cloud sampled and (if `augment`) the whole scene turned by a yaw."""
        with np.load(self.files[index]) as npz:
            stored = {k: npz[k] for k in npz.files}
        scene = SceneSpec.from_json(json.loads(str(stored["scene_json"])))
        turn = yaw(float(rng.uniform(-np.pi, np.pi))) if augment else np.eye(4)
        cloud = stored["cloud_m"].astype(np.float64)
        rows = rng.choice(len(cloud), self.n_points, replace=len(cloud) < self.n_points)
        points = cloud[rows] @ turn[:3, :3].T
        normals = stored["normals"].astype(np.float64)[rows] @ turn[:3, :3].T
        label_points, label_object, mus, widths, views, rolls, poses = [], [], [], [], [], [], []
        for k, placed in enumerate(scene.objects):
            labels = self.labels(placed.asset)
            pose = turn @ placed.transform()
            rotation = pose[:3, :3]
            label_points.append(labels.points_m.astype(np.float64) @ rotation.T + pose[:3, 3])
            label_object.append(np.full(len(labels.points_m), k))
            mus.append(scene_mu(labels, stored[f"blocked_{k}"]))
            widths.append(labels.width_m)
            views.append(labels.views @ rotation.T)
            rolls.append(template_roll(labels.views, rotation))
            poses.append(pose)
        angles = self.labels(scene.objects[0].asset).angles_rad
        return SceneSample(
            points=points.astype(np.float32),
            normals=normals.astype(np.float32),
            objectness=(stored["instance"][rows] >= 0).astype(np.int64),
            graspness=stored["graspness"][rows].astype(np.float32),
            label_points=np.concatenate(label_points).astype(np.float32),
            label_object=np.concatenate(label_object),
            label_mu=np.concatenate(mus),
            label_width=np.concatenate(widths),
            object_views=np.stack(views).astype(np.float32),
            object_roll=np.stack(rolls).astype(np.float32),
            angles=angles.astype(np.float32),
            sdf_values=tuple(self.assets[o.asset].sdf.values for o in scene.objects),
            sdf_origin=tuple(self.assets[o.asset].sdf.origin_m for o in scene.objects),
            sdf_step=tuple(float(self.assets[o.asset].sdf.step_m) for o in scene.objects),
            object_pose=tuple(poses),
        )
