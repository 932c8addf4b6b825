"""A fixed input and what a shipped model predicts on it: the test that shipped weights still load
and compute what they computed when they shipped (tests/policies/learned/test_shipped.py).

`graspbench train ship` writes `<name>_reference.npz` beside the weights: the model's outputs on
`reference_cloud` (a 6 x 4 x 8 cm box on a 30 x 30 cm patch of table, surface points drawn from a
fixed seed). Rounding can differ between CPUs with different vector units, so floats are compared
with a tolerance.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from policies.learned.detector import GraspDetector

REFERENCE_SEED = 0
_BOX_HALF_M = np.array([0.03, 0.02, 0.04])


def reference_cloud(n_points: int, seed: int = REFERENCE_SEED) -> tuple[np.ndarray, np.ndarray]:
    """(points (N, 3), normals (N, 3)) float32: half on the box's five visible faces, half on the table."""
    rng = np.random.default_rng(seed)
    n_box = n_points // 2
    axis = rng.choice([0, 0, 1, 1, 2], n_box)  # not the bottom face, which rests on the table
    sign = np.where(axis == 2, 1.0, np.sign(rng.uniform(-1, 1, n_box)))
    local = rng.uniform(-1, 1, (n_box, 3)) * _BOX_HALF_M
    local[np.arange(n_box), axis] = sign * _BOX_HALF_M[axis]
    box_normals = np.zeros((n_box, 3))
    box_normals[np.arange(n_box), axis] = sign
    n_table = n_points - n_box
    table = np.column_stack([rng.uniform(-0.15, 0.15, (n_table, 2)), np.zeros(n_table)])
    points = np.concatenate([local + np.array([0.0, 0.0, _BOX_HALF_M[2]]), table])
    normals = np.concatenate([box_normals, np.tile([0.0, 0.0, 1.0], (n_table, 1))])
    return points.astype(np.float32), normals.astype(np.float32)


def detector_reference(model: GraspDetector) -> dict[str, np.ndarray]:
    """The detector's outputs on `reference_cloud`, in eval mode on the CPU."""
    points, normals = reference_cloud(model.config.n_points)
    model = model.eval()
    with torch.inference_mode():
        out = model(torch.from_numpy(points)[None], torch.from_numpy(normals)[None])
    names = ("graspness", "seed_index", "view", "score", "sin2", "cos2", "width")
    return {name: getattr(out, name)[0].cpu().numpy() for name in names}


def save_reference(arrays: dict[str, np.ndarray], path: Path) -> None:
    np.savez_compressed(path, allow_pickle=False, **arrays)


def load_reference(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}
