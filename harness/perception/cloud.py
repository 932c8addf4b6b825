"""Depth images to world-frame point clouds with normals, and voxel downsampling.

Un-projection uses pixel centres (u + 0.5, v + 0.5), the convention MuJoCo renders with, so a
point projects back onto the pixel it came from. Normals come from the organised image
neighbourhood (cross product of image-space tangents), which needs no neighbour search and is
exact for planes; they are oriented toward the camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.errors import ConfigError
from harness.perception.camera import INVALID_DEPTH_M, CameraIntrinsics, CameraPose

# Neighbours further than this fraction of the centre depth are across a discontinuity.
DEFAULT_NORMAL_JUMP_REL = 0.05
_TINY = 1e-12


@dataclass(frozen=True, eq=False)
class PointCloud:
    """Points in the world frame.

    Attributes:
        points_m: shape (N, 3), float64.
        normals: unit normals, shape (N, 3), float64, or None.
        labels: instance index per point, shape (N,), int32 (-1 background), or None.
    """

    points_m: np.ndarray
    normals: np.ndarray | None = None
    labels: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.points_m)

    def select(self, mask: np.ndarray) -> PointCloud:
        """The subset where `mask` (N,) is true (or at the given indices)."""
        return PointCloud(
            self.points_m[mask],
            None if self.normals is None else self.normals[mask],
            None if self.labels is None else self.labels[mask],
        )

    def crop(self, lo_m: np.ndarray, hi_m: np.ndarray) -> PointCloud:
        """Points inside the world-axis box [lo_m, hi_m] (each (3,)), e.g. the workspace."""
        inside = np.all((self.points_m >= lo_m) & (self.points_m <= hi_m), axis=1)
        return self.select(inside)


def valid_mask(depth_m: np.ndarray) -> np.ndarray:
    """Pixels holding a measurement, shape (H, W) bool."""
    return np.isfinite(depth_m) & (depth_m > INVALID_DEPTH_M)


def camera_points(depth_m: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Organised OpenCV camera-frame points, shape (H, W, 3); invalid pixels give (0, 0, 0)."""
    h, w = depth_m.shape
    if (w, h) != (intrinsics.width, intrinsics.height):
        raise ConfigError(f"depth is {w}x{h} but intrinsics are {intrinsics.width}x{intrinsics.height}")
    z = np.where(valid_mask(depth_m), depth_m, 0.0).astype(np.float64)
    x = ((np.arange(w) + 0.5 - intrinsics.cx) / intrinsics.fx)[None, :] * z
    y = ((np.arange(h) + 0.5 - intrinsics.cy) / intrinsics.fy)[:, None] * z
    return np.stack([x, y, z], axis=-1)


def image_normals(
    points_cam_m: np.ndarray, valid: np.ndarray, step_px: int = 1, jump_rel: float = DEFAULT_NORMAL_JUMP_REL
) -> np.ndarray:
    """Camera-frame unit normals (H, W, 3) float32 from organised points (H, W, 3), toward the camera.

    Tangents are central differences over neighbours `step_px` away, one-sided where only one
    neighbour is usable (a neighbour is unusable when invalid or across a discontinuity: depth
    differing by more than `jump_rel` of the centre's), so silhouettes keep good normals. With
    no usable neighbour along an axis the normal falls back to the unit vector toward the
    camera, the orientation prior of a depth view. Works per channel in float32 (2D slices of
    one padded copy) because this is the cost centre of `depth_to_cloud`.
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
    ok &= norm > _TINY
    facing = n[..., 0] * x + n[..., 1] * y + n[..., 2] * z
    n *= (np.where(facing > 0, -1.0, 1.0) / np.maximum(norm, _TINY)).astype(np.float32)[..., None]
    if not ok.all():
        p = np.stack([x, y, z], axis=-1)[~ok]
        n[~ok] = -p / np.maximum(np.linalg.norm(p, axis=-1, keepdims=True), _TINY)
    return n


def depth_to_cloud(
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    pose: CameraPose,
    *,
    normals: bool = True,
    instances: np.ndarray | None = None,
    normal_step_px: int = 1,
) -> PointCloud:
    """World-frame cloud of the valid pixels of one depth image (H, W).

    `instances` (H, W) int32, if given, becomes the per-point labels.
    """
    valid = valid_mask(depth_m)
    pc = camera_points(depth_m, intrinsics)
    pts_w = pose.to_world(pc[valid])
    nrm = None
    if normals:
        nrm = image_normals(pc, valid, normal_step_px)[valid] @ pose.rotation.T
    labels = None if instances is None else np.asarray(instances, np.int32)[valid]
    return PointCloud(pts_w, nrm, labels)


def merge(clouds: list[PointCloud]) -> PointCloud:
    """Concatenate clouds; normals/labels are kept only if every cloud has them."""
    if not clouds:
        return PointCloud(np.zeros((0, 3)))
    nrm = [c.normals for c in clouds]
    lab = [c.labels for c in clouds]
    return PointCloud(
        np.concatenate([c.points_m for c in clouds]),
        None if any(n is None for n in nrm) else np.concatenate([n for n in nrm if n is not None]),
        None if any(x is None for x in lab) else np.concatenate([x for x in lab if x is not None]),
    )


def voxel_downsample(cloud: PointCloud, voxel_m: float) -> PointCloud:
    """One point per occupied voxel: the mean point and renormalised mean normal.

    Labels take the label of the voxel's first point (objects rarely share a voxel).
    Output order follows voxel index, so the result is deterministic.
    """
    if voxel_m <= 0:
        raise ConfigError(f"voxel_m {voxel_m} must be positive")
    if len(cloud) == 0:
        return cloud
    cells = np.floor(cloud.points_m / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    # One int64 key per voxel (x-major order): a 1-D unique is much faster than unique(axis=0).
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
    _, first, inverse, counts = np.unique(keys, return_index=True, return_inverse=True, return_counts=True)
    n_vox = len(counts)

    def mean(values: np.ndarray) -> np.ndarray:
        sums = [np.bincount(inverse, weights=values[:, k], minlength=n_vox) for k in range(values.shape[1])]
        return np.stack(sums, axis=1) / counts[:, None]

    nrm = None
    if cloud.normals is not None:
        nrm = mean(cloud.normals)
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), _TINY)
    labels = None if cloud.labels is None else cloud.labels[first]
    return PointCloud(mean(cloud.points_m), nrm, labels)
