"""A synthetic training scene for the learned-model tests: a box on a table, labelled at random.

A `SceneSample` like those `harness.datagen.samples` makes, so training can be tested in seconds
without a datagen split.
"""

from __future__ import annotations

import numpy as np

from harness.labels.views import fibonacci_views, label_angles
from policies.learned.sample import SceneSample

BOX_HALF_M = np.array([0.02, 0.03, 0.04])
STEP_M = 0.004


def box_surface(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    axis = rng.integers(3, size=n)
    sign = rng.choice([-1.0, 1.0], size=n)
    points = rng.uniform(-1, 1, size=(n, 3)) * BOX_HALF_M
    points[np.arange(n), axis] = sign * BOX_HALF_M[axis]
    normals = np.zeros((n, 3))
    normals[np.arange(n), axis] = sign
    return points, normals


class SyntheticScenes:
    """`count` scenes of one box (at the table centre, resting on it), sampled like real ones."""

    def __init__(self, n_points: int, count: int = 1, labels: int = 24) -> None:
        self.n_points, self.count = n_points, count
        rng = np.random.default_rng(7)
        self.label_points, _ = box_surface(rng, labels)
        self.label_points[:, 2] += BOX_HALF_M[2]
        shape = (labels, 300, 12, 4)
        self.mu = np.where(rng.random(shape) < 0.3, rng.integers(1, 11, size=shape), 0).astype(np.uint8)
        self.width = np.full(shape, 0.045, np.float16)
        axis = np.arange(-0.08, 0.08 + STEP_M / 2, STEP_M)
        grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1)
        q = np.abs(grid) - BOX_HALF_M
        self.sdf = (np.linalg.norm(np.maximum(q, 0), axis=-1) + np.minimum(q.max(-1), 0)).astype(np.float32)
        self.origin = np.full(3, axis[0])

    def __len__(self) -> int:
        return self.count

    def digest(self) -> str:
        return f"synthetic-{self.count}"

    def sample(self, index: int, rng: np.random.Generator, augment: bool = True) -> SceneSample:
        box, box_normals = box_surface(rng, self.n_points // 2)
        box[:, 2] += BOX_HALF_M[2]
        table = np.column_stack([rng.uniform(-0.15, 0.15, size=(self.n_points - len(box), 2)),
                                 np.zeros(self.n_points - len(box))])  # fmt: skip
        points = np.vstack([box, table])
        normals = np.vstack([box_normals, np.tile([0.0, 0.0, 1.0], (len(table), 1))])
        objectness = np.r_[np.ones(len(box)), np.zeros(len(table))].astype(np.int64)
        order = rng.permutation(self.n_points)
        pose = np.eye(4)
        pose[2, 3] = BOX_HALF_M[2]
        return SceneSample(
            points=points[order].astype(np.float32),
            normals=normals[order].astype(np.float32),
            objectness=objectness[order],
            graspness=(objectness[order] * 0.6).astype(np.float32),
            label_points=self.label_points.astype(np.float32),
            label_object=np.zeros(len(self.label_points), np.int64),
            label_mu=self.mu,
            label_width=self.width,
            object_views=fibonacci_views()[None].astype(np.float32),
            object_roll=np.zeros((1, 300), np.float32),
            angles=label_angles().astype(np.float32),
            sdf_values=(self.sdf,),
            sdf_origin=(self.origin,),
            sdf_step=(STEP_M,),
            object_pose=(pose,),
        )
