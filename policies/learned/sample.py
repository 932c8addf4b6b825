"""One learning sample of a scene, in numpy: the contract between the data (harness.datagen) and
the learned models (policies.learned). Importing it imports neither torch nor the simulator."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SceneSample:
    """One scene ready for the network (numpy). points, normals (N, 3) float32; objectness (N,)
    int64; graspness (N,) float32; label_points (L, 3); label_object (L,) slot; label_mu and
    label_width (L, V, A, D); object_views (K, V, 3); object_roll (K, V); angles (A,); per object
    its SDF grid `sdf_values` (X, Y, Z), `sdf_origin` (3,), `sdf_step` and `object_pose` (4, 4)."""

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
    sdf_values: tuple[np.ndarray, ...]
    sdf_origin: tuple[np.ndarray, ...]
    sdf_step: tuple[float, ...]
    object_pose: tuple[np.ndarray, ...]
