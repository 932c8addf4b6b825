"""Judge a policy's grasps against the true scene, as GraspNet-1Billion's evaluation does.

Each grasp (method-facts 5.1 and 1.3) is assigned to the nearest object (model points voxel-sampled
at 8 mm), then:

- collision: the evaluation gripper of GraspNet's API, not the 2F-85 (the AP definition is tied
  to it): fingers 1 cm wide and 2 cm high spanning x in (-0.02, d) from the grasp point, a palm
  x in (-0.03, -0.02) across both fingers; a grasp collides if any model point of the scene lies
  in a finger or the palm, or the box reaches below the table top. A grasp with fewer than 10
  model points of its object between the fingers is "empty" and counts as a collision;
- force closure: the jaws close from the grasp's own width on the contact line t + (d - h/2) a of
  the object's true surface (`harness.labels.jaws`, the same closing as the labels), and the grasp's
  label is the smallest friction coefficient of GraspNet's list at which both contacts pass the
  antipodal test, -1 if none does or the jaws meet nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import KDTree

from harness.labels.jaws import SdfField, close_jaws
from policies.base import count_in_boxes
from policies.gripper import GRASPNET_CONTACT_H_M

# GraspNet's friction list, best (smallest) first; AP averages over it (method-facts 5.1).
FRICTION_LIST = (0.2, 0.4, 0.6, 0.8, 1.0, 1.2)
# The evaluation gripper of graspnetAPI's collision check (method-facts 1.3).
EVAL_FINGER_WIDTH_M = 0.01
EVAL_HEIGHT_M = 0.02
EVAL_FINGER_BACK_M = 0.02
EVAL_PALM_DEPTH_M = 0.01
EVAL_MAX_WIDTH_M = 0.1
# Fewer model points of the grasped object than this between the fingers: an empty grasp.
EMPTY_POINTS = 10
# Model points are voxel-sampled at this size for assignment and collision, as graspnetAPI does.
MODEL_VOXEL_M = 0.008
# Jaws close on a raster no coarser than this (as the labels).
CLOSING_STEP_M = 0.002


@dataclass(frozen=True)
class GraspArrays:
    """N grasps as arrays: translation (N, 3), rotation (N, 3, 3), width_m, depth_m, score (N,)."""

    translation: np.ndarray
    rotation: np.ndarray
    width_m: np.ndarray
    depth_m: np.ndarray
    score: np.ndarray

    def __len__(self) -> int:
        return len(self.score)

    def take(self, rows: np.ndarray) -> GraspArrays:
        return GraspArrays(
            self.translation[rows],
            self.rotation[rows],
            self.width_m[rows],
            self.depth_m[rows],
            self.score[rows],
        )


@dataclass(frozen=True)
class SceneModel:
    """The true scene for judging: per object its SDF field and pose, the model points, the table."""

    fields: tuple[SdfField, ...]
    poses: tuple[np.ndarray, ...]  # (4, 4) object -> world, scene order
    points: np.ndarray  # (M, 3) world model points, voxel-sampled
    owner: np.ndarray  # (M,) object index of each model point
    table_top_z: float


def voxel_sample(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """One point per occupied voxel (the first in input order), as graspnetAPI's voxel sampling."""
    keys = np.floor(points / voxel_m).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return points[np.sort(first)]


def scene_model(
    fields: Sequence[SdfField],
    poses: Sequence[np.ndarray],
    surfaces: Sequence[np.ndarray],
    table_top_z: float,
) -> SceneModel:
    """A `SceneModel` from each object's field, pose and object-frame surface samples (S, 3)."""
    points, owner = [], []
    for k, (pose, surface) in enumerate(zip(poses, surfaces, strict=True)):
        world = voxel_sample(np.asarray(surface, np.float64) @ pose[:3, :3].T + pose[:3, 3], MODEL_VOXEL_M)
        points.append(world)
        owner.append(np.full(len(world), k))
    return SceneModel(tuple(fields), tuple(poses), np.concatenate(points), np.concatenate(owner), table_top_z)


def eval_boxes(grasps: GraspArrays) -> list[tuple[np.ndarray, np.ndarray]]:
    """[(centre (N, 3), half sizes (N, 3))] of the left finger, right finger, palm and the closing
    region between the fingers; every box has its grasp's rotation."""
    t, r = grasps.translation, grasps.rotation
    w = np.clip(grasps.width_m, 0.0, EVAL_MAX_WIDTH_M)
    d = grasps.depth_m
    a, c = r[:, :, 0], r[:, :, 1]
    length = d + EVAL_FINGER_BACK_M
    mid = (d - EVAL_FINGER_BACK_M) / 2.0
    side = (w + EVAL_FINGER_WIDTH_M) / 2.0
    finger_half = np.column_stack(
        [length / 2.0, np.full(len(d), EVAL_FINGER_WIDTH_M / 2.0), np.full(len(d), EVAL_HEIGHT_M / 2.0)]
    )
    finger_centre = t + mid[:, None] * a
    palm_centre = t - (EVAL_FINGER_BACK_M + EVAL_PALM_DEPTH_M / 2.0) * a
    palm_half = np.column_stack(
        [
            np.full(len(d), EVAL_PALM_DEPTH_M / 2.0),
            w / 2.0 + EVAL_FINGER_WIDTH_M,
            np.full(len(d), EVAL_HEIGHT_M / 2.0),
        ]
    )
    inner_half = np.column_stack([length / 2.0, w / 2.0, np.full(len(d), EVAL_HEIGHT_M / 2.0)])
    return [
        (finger_centre - side[:, None] * c, finger_half),
        (finger_centre + side[:, None] * c, finger_half),
        (palm_centre, palm_half),
        (finger_centre, inner_half),
    ]


def assign_objects(model: SceneModel, grasps: GraspArrays) -> np.ndarray:
    """(N,) the object each grasp belongs to: the owner of the model point nearest its grasp point."""
    _, nearest = KDTree(model.points).query(grasps.translation)
    return model.owner[nearest]


def collisions(model: SceneModel, grasps: GraspArrays, objects: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(collided (N,), empty (N,)): gripper boxes against the scene's points and the table."""
    boxes = eval_boxes(grasps)
    tree = KDTree(model.points)
    collided = np.zeros(len(grasps), dtype=bool)
    for centre, half in boxes[:3]:
        collided |= count_in_boxes(model.points, tree, centre, grasps.rotation, half) > 0
        # The box's lowest point: its centre less the half sizes along each axis's world z share.
        lowest = centre[:, 2] - np.einsum("nj,nj->n", np.abs(grasps.rotation[:, 2, :]), half)
        collided |= lowest < model.table_top_z
    empty = np.zeros(len(grasps), dtype=bool)
    centre, half = boxes[3]
    for k in np.unique(objects):
        rows = np.nonzero(objects == k)[0]
        mine = model.points[model.owner == k]
        inside = count_in_boxes(mine, KDTree(mine), centre[rows], grasps.rotation[rows], half[rows])
        empty[rows] = inside < EMPTY_POINTS
    return collided, empty


def friction_labels(model: SceneModel, grasps: GraspArrays, objects: np.ndarray) -> np.ndarray:
    """(N,) the smallest mu of `FRICTION_LIST` at which each grasp is force-closed on its object, -1 if
    none (module docstring)."""
    out = np.full(len(grasps), -1.0)
    friction = np.asarray(FRICTION_LIST)
    for k in np.unique(objects):
        rows = np.nonzero(objects == k)[0]
        field, pose = model.fields[k], model.poses[k]
        rot_o, pos_o = pose[:3, :3], pose[:3, 3]
        r_local = np.einsum("ji,njk->nik", rot_o, grasps.rotation[rows])  # R_o^T R
        t_local = (grasps.translation[rows] - pos_o) @ rot_o
        a, c = r_local[:, :, 0], r_local[:, :, 1]
        q = t_local + (grasps.depth_m[rows] - GRASPNET_CONTACT_H_M / 2.0)[:, None] * a
        opening = np.clip(grasps.width_m[rows], 0.0, EVAL_MAX_WIDTH_M)
        closed, s_right, s_left = close_jaws(field, q, c, opening, CLOSING_STEP_M)
        idx = np.nonzero(closed)[0]
        if len(idx) == 0:
            continue
        ci = c[idx]
        cos_r = np.einsum("ij,ij->i", field.normal(q[idx] + s_right[idx, None] * ci), ci)
        cos_l = -np.einsum("ij,ij->i", field.normal(q[idx] + s_left[idx, None] * ci), ci)
        worst = np.minimum(cos_r, cos_l)
        need = np.where(worst > 0.0, np.tan(np.arccos(np.clip(worst, -1.0, 1.0))), np.inf)
        slot = np.searchsorted(friction, need - 1e-9)
        out[rows[idx]] = np.where(slot < len(friction), friction[np.minimum(slot, len(friction) - 1)], -1.0)
    return out
