"""Multi-view TSDF fusion in numpy, and the wrist-camera sweep that feeds it.

The paper reconstructs its scenes with an arm-mounted camera and KinectFusion; here N wrist
views from known poses are fused into a truncated signed distance volume (VGN/GIGA and the
authors do the same with Open3D: voxel 5 mm; truncation 4 voxels in VGN, 0.04 m for the
authors). The update is Open3D's projective one: sdf = measured depth - voxel depth along
the optical axis, skipped where sdf < -truncation or the pixel is invalid, then a weighted
running average of min(1, sdf / truncation).
"""

from __future__ import annotations

import math

import numpy as np
import skimage.measure
from numpy.typing import ArrayLike

from harness.errors import ConfigError
from harness.perception.camera import INVALID_DEPTH_M, CameraIntrinsics, CameraPose
from harness.perception.cloud import PointCloud

DEFAULT_VOXEL_M = 0.005
DEFAULT_TRUNC_VOXELS = 4
# Open3D's extraction ignores voxels with |tsdf| >= 0.98: they sit at the truncation band edge.
SURFACE_TSDF_MAX = 0.98
_MIN_VOXEL_Z_M = 1e-6
_TINY = 1e-12


class TSDFVolume:
    """A truncated signed distance volume over the world-axis box [origin, origin + size].

    Voxel (i, j, k) has its centre at origin + (i + 0.5, j + 0.5, k + 0.5) * voxel. `tsdf` holds
    the normalised distance in [-1, 1] (positive in front of surfaces, in free space), `weight`
    the number of views (or summed view weights) that observed each voxel; 0 = unobserved.
    """

    def __init__(
        self,
        origin_m: ArrayLike,
        size_m: ArrayLike = 0.3,
        voxel_m: float = DEFAULT_VOXEL_M,
        trunc_m: float | None = None,
    ) -> None:
        if voxel_m <= 0:
            raise ConfigError(f"voxel_m {voxel_m} must be positive")
        size = np.broadcast_to(np.asarray(size_m, np.float64), (3,))
        dims = np.round(size / voxel_m).astype(int)
        if np.any(dims < 2):
            raise ConfigError(f"volume size {size.tolist()} m holds fewer than 2 voxels of {voxel_m} m")
        self.origin_m = np.asarray(origin_m, np.float64).copy()
        self.voxel_m = float(voxel_m)
        self.trunc_m = float(trunc_m) if trunc_m is not None else DEFAULT_TRUNC_VOXELS * self.voxel_m
        if self.trunc_m <= 0:
            raise ConfigError(f"trunc_m {self.trunc_m} must be positive")
        self.shape: tuple[int, int, int] = (int(dims[0]), int(dims[1]), int(dims[2]))
        self.tsdf = np.ones(self.shape, np.float32)
        self.weight = np.zeros(self.shape, np.float32)
        axes = [(np.arange(n) + 0.5) * self.voxel_m + self.origin_m[i] for i, n in enumerate(self.shape)]
        grid = np.meshgrid(*axes, indexing="ij")
        self._centres = np.stack([g.ravel() for g in grid], axis=1).astype(np.float32)
        self._offset = np.empty_like(self._centres)
        self._camera_frame = np.empty_like(self._centres)

    @property
    def size_m(self) -> np.ndarray:
        """Box edge lengths, shape (3,)."""
        return np.array(self.shape, np.float64) * self.voxel_m

    def integrate(
        self,
        depth_m: np.ndarray,
        intrinsics: CameraIntrinsics,
        pose: CameraPose,
        *,
        weight: float = 1.0,
        max_depth_m: float | None = None,
    ) -> None:
        """Fuse one depth image (H, W) taken with `intrinsics` from world-from-camera `pose`.

        Each voxel centre is projected to the pixel containing it (nearest neighbour, pixel
        centres at +0.5); pixels that are invalid or beyond `max_depth_m` are skipped.
        """
        h, w = depth_m.shape
        if (w, h) != (intrinsics.width, intrinsics.height):
            raise ConfigError(f"depth is {w}x{h} but intrinsics are {intrinsics.width}x{intrinsics.height}")
        rot = pose.rotation.astype(np.float32)
        # The camera frame coordinates (N, 3), written into buffers kept across views (fresh
        # arrays this size cost more in page faults than the arithmetic).
        offset = np.subtract(self._centres, pose.position_m.astype(np.float32), out=self._offset)
        pc = np.matmul(offset, rot, out=self._camera_frame)
        x, y, z = pc[:, 0], pc[:, 1], pc[:, 2]
        # Every voxel is projected, those behind the camera too (their pixels are dropped with
        # them): the same arithmetic per voxel as projecting only the ones in front, without
        # gathering them first. Pixels are tested as floats, before the integer conversion.
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            uf = np.floor(intrinsics.fx * x / z + intrinsics.cx)
            vf = np.floor(intrinsics.fy * y / z + intrinsics.cy)
        idx = np.flatnonzero((z > _MIN_VOXEL_Z_M) & (uf >= 0) & (uf < w) & (vf >= 0) & (vf < h))
        zf = z[idx]
        d = np.asarray(depth_m, np.float32)[vf[idx].astype(np.int64), uf[idx].astype(np.int64)]
        ok = np.isfinite(d) & (d > INVALID_DEPTH_M)
        if max_depth_m is not None:
            ok &= d <= max_depth_m
        sdf = d - zf
        ok &= sdf >= -self.trunc_m
        idx, sdf = idx[ok], sdf[ok]
        new = np.minimum(1.0, sdf / self.trunc_m).astype(np.float32)
        flat_t, flat_w = self.tsdf.reshape(-1), self.weight.reshape(-1)
        w_old = flat_w[idx]
        w_new = w_old + np.float32(weight)
        flat_t[idx] = (flat_t[idx] * w_old + new * np.float32(weight)) / w_new
        flat_w[idx] = w_new

    def _gradient(self) -> np.ndarray:
        """Central-difference TSDF gradient, shape (X, Y, Z, 3): the outward surface direction."""
        return np.stack(np.gradient(self.tsdf, self.voxel_m), axis=-1)

    def extract_cloud(self) -> PointCloud:
        """Surface points (N, 3) with outward unit normals, world frame.

        One point per zero crossing between observed axis neighbours (both |tsdf| < 0.98),
        linearly interpolated; normals interpolate the TSDF gradient the same way.
        """
        t, grad = self.tsdf, self._gradient()
        near = (self.weight > 0) & (np.abs(t) < SURFACE_TSDF_MAX)
        points, normals = [], []
        for axis in range(3):
            lo = tuple(slice(None, -1) if a == axis else slice(None) for a in range(3))
            hi = tuple(slice(1, None) if a == axis else slice(None) for a in range(3))
            ta, tb = t[lo], t[hi]
            cross = near[lo] & near[hi] & (ta * tb < 0)
            ijk = np.argwhere(cross)
            a, b = ta[cross].astype(np.float64), tb[cross].astype(np.float64)
            frac = a / (a - b)
            pos = ijk + 0.5
            pos[:, axis] += frac
            points.append(self.origin_m + pos * self.voxel_m)
            normals.append((1.0 - frac)[:, None] * grad[lo][cross] + frac[:, None] * grad[hi][cross])
        pts = np.concatenate(points)
        nrm = np.concatenate(normals)
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), _TINY)
        return PointCloud(pts, nrm)

    def extract_mesh(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Marching-cubes surface: vertices (V, 3) world, faces (F, 3), outward normals (V, 3).

        Only cubes whose eight corners are observed and inside the truncation band are
        meshed (the same rule as `extract_cloud`); otherwise unobserved voxels and the band
        edge would add spurious sheets.
        """
        near = (self.weight > 0) & (np.abs(self.tsdf) < SURFACE_TSDF_MAX)
        cubes = near[:-1, :-1, :-1].copy()
        for dx, dy, dz in np.ndindex(2, 2, 2):
            cubes &= near[
                dx : dx + self.shape[0] - 1, dy : dy + self.shape[1] - 1, dz : dz + self.shape[2] - 1
            ]
        mask = np.zeros(self.shape, bool)
        mask[1:, 1:, 1:] = cubes  # skimage 0.26 reads a cube's mask at its highest corner (measured)
        if not mask.any():
            return np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros((0, 3))
        verts, faces, normals, _ = skimage.measure.marching_cubes(
            self.tsdf, level=0.0, spacing=(self.voxel_m,) * 3, mask=mask
        )
        verts = verts.astype(np.float64) + self.origin_m + 0.5 * self.voxel_m
        # skimage's normals point down the gradient; the TSDF grows outward, so flip them.
        return verts, faces.astype(np.int64), -normals.astype(np.float64)


def wrist_sweep_poses(
    center_m: ArrayLike,
    radius_m: float,
    height_m: float,
    n_views: int,
    *,
    arc_deg: float = 360.0,
    start_deg: float = 0.0,
) -> list[CameraPose]:
    """`n_views` camera poses on a horizontal arc `height_m` above `center_m`, looking at it.

    Azimuths start at `start_deg` (from world +x, counter-clockwise). A full circle
    (arc_deg >= 360) spaces views evenly without repeating the start; a partial arc includes
    both ends. VGN's six-view evaluation (distance 0.6 m, 30° from vertical) is
    radius_m = 0.3, height_m = 0.52, n_views = 6 around the workspace centre.
    """
    if n_views < 1:
        raise ConfigError(f"n_views {n_views} must be >= 1")
    if radius_m < 0 or height_m <= 0:
        raise ConfigError(f"radius_m {radius_m} must be >= 0 and height_m {height_m} > 0")
    centre = np.asarray(center_m, np.float64)
    full = arc_deg >= 360.0
    step = arc_deg / n_views if full else (arc_deg / (n_views - 1) if n_views > 1 else 0.0)
    poses = []
    for i in range(n_views):
        phi = math.radians(start_deg + i * step)
        eye = centre + np.array([radius_m * math.cos(phi), radius_m * math.sin(phi), height_m])
        poses.append(CameraPose.look_at(eye, centre))
    return poses
