"""The one point-cloud implementation: depth to world points with normals, voxel downsampling and
table removal, shared by the harness's perception and by every policy.

Numpy only (no harness, no torch), so a policy computes its cloud exactly as the benchmark does and
can be developed without the simulator. Rules that decide what a planner sees, stated once:

- un-projection goes through pixel centres (u + 0.5, v + 0.5), the convention MuJoCo renders with,
  so a point projects back onto the pixel it came from;
- image normals are the cross product of image-space tangents (central differences, one-sided where
  a neighbour is invalid or across a depth jump of more than `NORMAL_DEPTH_JUMP_REL`), oriented
  toward the camera; a pixel with no usable neighbour along an axis has no normal and is dropped,
  since a guessed normal would mislead an antipodal test;
- a voxel whose normals cancel (both sides of a thin wall) has no direction and is dropped;
- points below the table top plus `TABLE_CLEARANCE_M` are the table (and its depth noise).
"""

from __future__ import annotations

from typing import overload

import numpy as np

# Image-neighbour depth differences above this fraction of the centre depth cross a silhouette, so
# the neighbour belongs to another surface and must not shape the normal.
NORMAL_DEPTH_JUMP_REL = 0.05
# Points lower than this above the table top are the table plus depth noise, not an object: a planner
# that pairs table points with object points proposes grasps through the table.
TABLE_CLEARANCE_M = 0.005
# Normals (or cross products) shorter than this carry no direction.
MIN_NORM = 1e-12


class CloudError(ValueError):
    """Arrays of the wrong shape or a non-positive voxel size were passed to a cloud function."""


def camera_points(depth_m: np.ndarray, intrinsics: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Organised OpenCV camera-frame points of one depth image.

    Args:
        depth_m: (H, W) metres along the optical axis; 0 or non-finite = invalid.
        intrinsics: (3, 3) pinhole matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]].

    Returns:
        points (H, W, 3) float64 (invalid pixels at the origin) and valid (H, W) bool.
    """
    depth = np.asarray(depth_m, dtype=np.float64)
    k = np.asarray(intrinsics, dtype=np.float64)
    if depth.ndim != 2 or k.shape != (3, 3):
        raise CloudError(f"need depth (H, W) and intrinsics (3, 3); got {depth.shape} and {k.shape}")
    h, w = depth.shape
    valid = np.isfinite(depth) & (depth > 0.0)
    z = np.where(valid, depth, 0.0)
    x = ((np.arange(w) + 0.5 - k[0, 2]) / k[0, 0])[None, :] * z
    y = ((np.arange(h) + 0.5 - k[1, 2]) / k[1, 1])[:, None] * z
    return np.stack([x, y, z], axis=-1), valid


def image_normals(
    points_cam_m: np.ndarray, valid: np.ndarray, step_px: int = 1, jump_rel: float = NORMAL_DEPTH_JUMP_REL
) -> tuple[np.ndarray, np.ndarray]:
    """Camera-frame unit normals toward the camera from organised points, and where they exist.

    Tangents use neighbours `step_px` away. Works per channel in float32 on 2-D slices of one padded
    copy, because this is the cost centre of a depth cloud.

    Args:
        points_cam_m: (H, W, 3) organised camera-frame points; valid: (H, W) bool.

    Returns:
        normals (H, W, 3) float32 (zeros where undefined) and ok (H, W) bool.
    """
    h, w = valid.shape
    s = step_px
    chans = [np.pad(points_cam_m[..., k].astype(np.float32), s) for k in range(3)]
    ok_pad = np.pad(valid, s)
    centre = (slice(s, s + h), slice(s, s + w))
    x, y, z = (c[centre] for c in chans)
    ok = valid.copy()
    tangents = []
    for dr, dc in ((0, s), (s, 0)):  # du (along columns), then dv (along rows)
        ends = []
        for sign in (1, -1):
            sl = (slice(s + sign * dr, s + sign * dr + h), slice(s + sign * dc, s + sign * dc + w))
            nb = [c[sl] for c in chans]
            good = ok_pad[sl] & (np.abs(nb[2] - z) <= jump_rel * z)
            ends.append((nb, good))
        (nb_p, g_p), (nb_m, g_m) = ends
        tangents.append(
            [np.where(g_p, a, c) - np.where(g_m, b, c) for a, b, c in zip(nb_p, nb_m, (x, y, z), strict=True)]
        )
        ok &= g_p | g_m
    (ux, uy, uz), (vx, vy, vz) = tangents
    # x-right cross y-down points away from the camera; dv x du points toward it.
    n = np.stack([vy * uz - vz * uy, vz * ux - vx * uz, vx * uy - vy * ux], axis=-1)
    norm = np.sqrt(np.sum(n * n, axis=-1))
    ok &= norm > MIN_NORM
    facing = n[..., 0] * x + n[..., 1] * y + n[..., 2] * z
    n *= (np.where(facing > 0, -1.0, 1.0) / np.maximum(norm, MIN_NORM)).astype(np.float32)[..., None]
    n[~ok] = 0.0
    return n, ok


def depth_cloud(
    depth_m: np.ndarray, intrinsics: np.ndarray, extrinsics: np.ndarray, step_px: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World points and camera-facing unit normals of the pixels of one depth image that have both.

    Args:
        depth_m: (H, W) metres, 0 or non-finite = invalid; intrinsics: (3, 3);
        extrinsics: (4, 4) world-from-camera with OpenCV camera axes (x right, y down, z forward).

    Returns:
        points (M, 3) float64, normals (M, 3) float64, and kept (H, W) bool: the pixels they came
        from, in row-major order (to carry per-pixel labels along).
    """
    tf = np.asarray(extrinsics, dtype=np.float64)
    if tf.shape != (4, 4):
        raise CloudError(f"need extrinsics (4, 4); got {tf.shape}")
    cam, valid = camera_points(depth_m, intrinsics)
    normals, kept = image_normals(cam, valid, step_px)
    rotation, origin = tf[:3, :3], tf[:3, 3]
    return cam[kept] @ rotation.T + origin, normals[kept].astype(np.float64) @ rotation.T, kept


@overload
def voxel_downsample(
    points: np.ndarray, normals: np.ndarray, voxel_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...
@overload
def voxel_downsample(
    points: np.ndarray, normals: None, voxel_m: float
) -> tuple[np.ndarray, None, np.ndarray]: ...
def voxel_downsample(
    points: np.ndarray, normals: np.ndarray | None, voxel_m: float
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """One point per occupied voxel: the mean point and the renormalised mean normal.

    Point-count thresholds (an empty grasp, support between the jaws) mean the same at any camera
    distance only on a cloud of known density. Output is in voxel-key (x-major) order, so it is
    deterministic; voxels whose normals cancel are dropped.

    Args:
        points: (M, 3) metres; normals: (M, 3) unit, or None; voxel_m: voxel edge, > 0.

    Returns:
        points (V, 3), normals (V, 3) or None, and first (V,) int: the index of each voxel's first
        point (to carry labels along), V <= M.
    """
    if voxel_m <= 0:
        raise CloudError(f"voxel_m must be > 0, got {voxel_m}")
    points = np.asarray(points, dtype=np.float64)
    if len(points) == 0:
        return np.zeros((0, 3)), None if normals is None else np.zeros((0, 3)), np.zeros(0, np.intp)
    cells = np.floor(points / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    # One int64 key per voxel: a 1-D unique is much faster than unique(axis=0).
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
    _, first, inverse, counts = np.unique(keys, return_index=True, return_inverse=True, return_counts=True)
    columns = points if normals is None else np.hstack([points, np.asarray(normals, np.float64)])
    sums = np.stack(
        [np.bincount(inverse, columns[:, k], len(counts)) for k in range(columns.shape[1])], axis=1
    )
    means = sums[:, :3] / counts[:, None]
    if normals is None:
        return means, None, first
    norm = np.linalg.norm(sums[:, 3:], axis=1)
    ok = norm > MIN_NORM
    return means[ok], sums[ok, 3:] / norm[ok, None], first[ok]


def above_table(
    points: np.ndarray, table_top_z_m: float, clearance_m: float = TABLE_CLEARANCE_M
) -> np.ndarray:
    """(M,) bool: the points of `points` (M, 3) that are not the table top."""
    return np.asarray(points)[:, 2] >= table_top_z_m + clearance_m


def farthest_point_indices(points: np.ndarray, count: int) -> np.ndarray:
    """(count,) indices into `points` (P, 3), P >= 1, spread by farthest-point sampling from row 0;
    past P they repeat cyclically (the authors' FPS pads a short cloud so).

    Squared distances in the points' own dtype, one coordinate at a time into preallocated buffers:
    the loop is sequential, so its cost is per-step overhead, and this is 2.5x fewer of it than a
    vectorised (P, 3) difference per step.
    """
    columns = np.ascontiguousarray(np.asarray(points).T)
    if columns.ndim != 2 or columns.shape[0] != 3 or columns.shape[1] == 0:
        raise CloudError(f"need points (P, 3) with P >= 1, got shape {np.shape(points)}")
    n = columns.shape[1]
    chosen = np.empty(min(count, n), dtype=np.int64)
    nearest = np.full(n, np.inf, dtype=columns.dtype)
    step, term = np.empty_like(nearest), np.empty_like(nearest)
    current = 0
    for i in range(len(chosen)):
        chosen[i] = current
        np.subtract(columns[0], columns[0, current], out=step)
        np.multiply(step, step, out=step)
        for axis in (1, 2):
            np.subtract(columns[axis], columns[axis, current], out=term)
            np.multiply(term, term, out=term)
            np.add(step, term, out=step)
        np.minimum(nearest, step, out=nearest)
        current = int(nearest.argmax())
    return chosen[np.arange(count) % len(chosen)]
