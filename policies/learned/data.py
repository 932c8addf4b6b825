"""Datagen scenes as detector training samples: the network's input and the scene's labels.

A sample is one stored scene (`graspbench datagen`) with `n_points` of its fused cloud drawn at
random (with replacement where the cloud is smaller), its per-point objectness (instance >= 0) and
graspness, and every label point of its objects in the world with the scene's blocking applied
(a blocked label scores 0). Augmentation turns the whole scene about the table normal through the
cell centre by a random yaw, so the table stays a table (the authors tilt about x by up to 30
degrees, which tilts their table frame; their comment says z). Every draw comes from the generator
passed in, so a training run is a function of its seed.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from harness.assets.asset import ObjectAsset
from harness.assets.cache import AssetCache
from harness.datagen.split import MANIFEST, split_assets, stored_scenes
from harness.labels.object_labels import LabelConfig, ObjectLabels
from harness.labels.store import object_labels
from harness.labels.views import grasp_rotations
from harness.scene.spec import SceneSpec
from policies.learned.pcr import ObjectSdf
from policies.learned.targets import LabelBatch


@dataclass(frozen=True)
class SceneSample:
    """One scene ready for the network (numpy). points, normals (N, 3) float32; objectness (N,)
    int64; graspness (N,) float32; label_points (L, 3); label_object (L,) slot; label_mu and
    label_width (L, V, A, D); object_views (K, V, 3); object_roll (K, V); angles (A,); sdfs: each
    object's SDF posed in the scene."""

    points: np.ndarray
    normals: np.ndarray
    objectness: np.ndarray
    graspness: np.ndarray
    label_points: np.ndarray
    label_object: np.ndarray
    label_mu: np.ndarray
    label_width: np.ndarray
    object_views: np.ndarray
    object_roll: np.ndarray
    angles: np.ndarray
    sdfs: tuple[ObjectSdf, ...]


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
    """The scenes of one datagen split, with their objects' assets and labels (loaded once)."""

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
        label_points, label_object, mus, widths, views, rolls, sdfs = [], [], [], [], [], [], []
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
            sdf = self.assets[placed.asset].sdf
            sdfs.append(ObjectSdf.from_numpy(sdf.values, sdf.origin_m, sdf.step_m, pose))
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
            sdfs=tuple(sdfs),
        )


def _pad(arrays: Sequence[np.ndarray], fill: float = 0) -> np.ndarray:
    """Stack arrays padded along their first axis."""
    size = max(len(a) for a in arrays)
    out = np.full((len(arrays), size, *arrays[0].shape[1:]), fill, dtype=arrays[0].dtype)
    for i, a in enumerate(arrays):
        out[i, : len(a)] = a
    return out


@dataclass
class TrainingBatch:
    """B samples as tensors: points, normals (B, N, 3); objectness (B, N) long; graspness (B, N);
    the labels (`LabelBatch`) and each scene's object SDFs."""

    points: torch.Tensor
    normals: torch.Tensor
    objectness: torch.Tensor
    graspness: torch.Tensor
    labels: LabelBatch
    sdfs: list[list[ObjectSdf]]


def collate(samples: Sequence[SceneSample]) -> TrainingBatch:
    """Stack samples, padding label points and objects."""
    valid = _pad([np.ones(len(s.label_points), bool) for s in samples], False)
    labels = LabelBatch(
        label_points=torch.from_numpy(_pad([s.label_points for s in samples])),
        label_valid=torch.from_numpy(valid),
        label_object=torch.from_numpy(_pad([s.label_object for s in samples])),
        label_mu=torch.from_numpy(_pad([s.label_mu for s in samples])),
        label_width=torch.from_numpy(_pad([s.label_width for s in samples])),
        object_views=torch.from_numpy(_pad([s.object_views for s in samples])),
        object_roll=torch.from_numpy(_pad([s.object_roll for s in samples])),
        angles=torch.from_numpy(samples[0].angles),
    )
    return TrainingBatch(
        points=torch.from_numpy(np.stack([s.points for s in samples])),
        normals=torch.from_numpy(np.stack([s.normals for s in samples])),
        objectness=torch.from_numpy(np.stack([s.objectness for s in samples])),
        graspness=torch.from_numpy(np.stack([s.graspness for s in samples])),
        labels=labels,
        sdfs=[list(s.sdfs) for s in samples],
    )
