"""The simulator's instance of every cloud point: its segmentation, voted over the views.

A fused cloud is a TSDF surface, so its points carry no pixel. Each view that sees a point (it
projects inside the image, in front of the camera, and the view's depth there agrees with the
point's within `DEPTH_AGREEMENT_M`) votes for the instance its segmentation shows at that pixel;
the point takes the most voted instance (ties: the lowest id), and -1 when no view sees it or the
views see the table or robot there. This is the ground-truth mask (the paper's "GT mask") that
C-SJO's object crops can use in simulation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from harness.perception.camera import CameraIntrinsics, CameraPose

# A view sees a point where its depth is within this of the point's own (the TSDF voxel is 5 mm).
DEPTH_AGREEMENT_M = 0.01


@dataclass(frozen=True, eq=False)
class LabelledView:
    """One rendered view: its pose, depth (H, W) metres (0: invalid) and segmentation (H, W)."""

    pose: CameraPose
    depth_m: np.ndarray
    segmentation: np.ndarray


def cloud_instances(
    points: np.ndarray, views: Sequence[LabelledView], intrinsics: CameraIntrinsics,
    tolerance_m: float = DEPTH_AGREEMENT_M,
) -> np.ndarray:  # fmt: skip
    """(N,) int32 instance of each world point (N, 3): the views' majority, -1 if none."""
    n = len(points)
    top = max((int(v.segmentation.max()) for v in views if v.segmentation.size), default=-1)
    if n == 0 or top < 0:  # no views, or no view shows any instance
        return np.full(n, -1, np.int32)
    votes = np.zeros((n, top + 2), np.int32)  # column 0: background, id k: column k + 1
    for view in views:
        h, w = view.depth_m.shape
        local = view.pose.to_camera(points)
        front = local[:, 2] > 0
        uv = np.full((n, 2), -1, np.int64)
        uv[front] = np.floor(intrinsics.project(local[front])).astype(np.int64)
        inside = front & (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
        rows = np.flatnonzero(inside)
        depth = view.depth_m[uv[rows, 1], uv[rows, 0]]
        seen = rows[(depth > 0) & (np.abs(depth - local[rows, 2]) < tolerance_m)]
        ids = view.segmentation[uv[seen, 1], uv[seen, 0]].astype(np.int64) + 1
        np.add.at(votes, (seen, np.maximum(ids, 0)), 1)
    out = votes[:, 1:].argmax(axis=1).astype(np.int32)
    best = np.take_along_axis(votes[:, 1:], out[:, None].astype(np.int64), axis=1)[:, 0]
    out[(best == 0) | (best < votes[:, 0])] = -1
    return out
