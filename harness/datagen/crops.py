"""Object crops of datagen scenes with labelled grasps: what ContactNet and ScoreNet learn from.

A crop is one object of one stored scene: the points of the fused cloud that belong to it (the
ground-truth instance mask the scene stores, as the authors' "GT mask"), observed as the benchmark
observes, `n_points` of them drawn at random. Its grasps come from the object's labels posed into
the world with the scene's blocking applied, half good (mu > 0; score ln(1 / mu)) and half bad
(the jaws close on the object but the grasp fails force closure or collides; score 0), drawn with
replacement when an object has few. An object with fewer than `MIN_CROP_POINTS` observed points or
no good grasp in its scene is not a crop. Every draw comes from the generator passed in; the
augmentation is the detector's (a yaw of the whole scene about world z).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from harness.assets.cache import AssetCache
from harness.datagen.samples import TrainingScenes, scene_mu, yaw
from harness.labels.object_labels import label_scores
from harness.scene.spec import SceneSpec
from policies.csjo.sample import CropSample

# An object seen by fewer cloud points than this is too occluded to learn a contact map on.
MIN_CROP_POINTS = 64


_SceneArrays = tuple[np.ndarray, np.ndarray, SceneSpec, dict[int, np.ndarray]]
"""cloud (N, 3), instance (N,), the scene, per object its packed blocked bits."""


class ObjectCrops:
    """Every usable (scene, object) of a datagen split, as `CropSample`s."""

    def __init__(self, data: Path, n_points: int, grasps: int, cache: AssetCache | None = None) -> None:
        if grasps < 2 or grasps % 2:
            raise ValueError(
                f"grasps per crop must be even and at least 2 (half good, half bad), got {grasps}"
            )
        self.scenes = TrainingScenes(data, n_points, cache)
        self.n_points, self.grasps = n_points, grasps
        self._scenes: dict[int, _SceneArrays] = {}
        self.index: list[tuple[int, int]] = []
        for i, path in enumerate(self.scenes.files):
            with np.load(path) as npz:
                counts = np.bincount(npz["instance"].astype(np.int64) + 1)
                for k in range(len(counts) - 1):
                    valid = int(npz[f"valid_count_{k}"])
                    blocked = int(np.unpackbits(npz[f"blocked_{k}"], count=valid).sum()) if valid else 0
                    if counts[k + 1] >= MIN_CROP_POINTS and valid > blocked:  # a good grasp is left
                        self.index.append((i, k))

    def __len__(self) -> int:
        return len(self.index)

    def digest(self) -> str:
        """The split's digest (`TrainingScenes.digest`)."""
        return self.scenes.digest()

    def _scene(self, scene_index: int) -> _SceneArrays:
        """A scene's cloud, instances, spec and blocked bits, read once (a split is tens of MB)."""
        if scene_index not in self._scenes:
            with np.load(self.scenes.files[scene_index]) as npz:
                scene = SceneSpec.from_json(json.loads(str(npz["scene_json"])))
                bits = [key for key in npz.files if key.startswith("blocked_")]
                blocked = {int(key.removeprefix("blocked_")): npz[key] for key in bits}
                self._scenes[scene_index] = (npz["cloud_m"], npz["instance"], scene, blocked)
        return self._scenes[scene_index]

    def sample(self, index: int, rng: np.random.Generator, augment: bool = True) -> CropSample:
        """Crop `index`: its points and grasps, the whole scene turned by a random yaw if `augment`."""
        scene_index, k = self.index[index]
        cloud, instance, scene, blocked_by_object = self._scene(scene_index)
        blocked = blocked_by_object[k]
        turn = yaw(float(rng.uniform(-np.pi, np.pi))) if augment else np.eye(4)
        own = cloud[instance == k].astype(np.float64)
        rows = rng.choice(len(own), self.n_points, replace=len(own) < self.n_points)
        placed = scene.objects[k]
        labels = self.scenes.labels(placed.asset)
        mu = scene_mu(labels, blocked).reshape(-1)
        width = labels.width_m.reshape(-1)
        good = np.flatnonzero(mu > 0)
        bad = np.flatnonzero((mu == 0) & (width > 0))
        half = self.grasps // 2
        chosen_good = rng.choice(good, half, replace=len(good) < half)
        pool = bad if len(bad) else good  # an object whose every closing holds: all good
        chosen_bad = rng.choice(pool, half, replace=len(pool) < half)
        flat = np.concatenate([chosen_good, chosen_bad])
        p, v, a, d = np.unravel_index(flat, labels.mu.shape)
        pose = turn @ placed.transform()
        rotation = pose[:3, :3] @ labels.rotations()[v, a]
        scores = label_scores(mu[flat])
        return CropSample(
            points=(own[rows] @ turn[:3, :3].T + turn[:3, 3]).astype(np.float32),
            translation=(labels.points_m[p] @ pose[:3, :3].T + pose[:3, 3]).astype(np.float32),
            rotation=rotation.astype(np.float32),
            width=width[flat].astype(np.float32),
            depth=labels.depths_m[d].astype(np.float32),
            score=scores.astype(np.float32),
            good=mu[flat] > 0,
        )
