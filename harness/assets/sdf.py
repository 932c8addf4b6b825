"""Signed-distance grids and surface samples: the object geometry that PCR and C-SJO query.

The grid follows the authors' recipe (method-facts §2.1): axis-aligned over the mesh bounds
padded by 3 cm, one uniform step so that the longest padded axis has about 128 samples,
negative inside. The sign comes from libigl's angle-weighted pseudonormals, exact for the closed
manifold meshes the pipeline guarantees (cavities included) and 2.5x faster than its fast
winding number on a 1.3M-sample grid (measured: 2.2 s against 5.5 s, identical signs).
"""

from __future__ import annotations

from dataclasses import dataclass

import igl
import numpy as np
import trimesh


@dataclass(frozen=True)
class SdfGrid:
    """A signed distance field sampled on a regular grid in the object frame.

    Attributes:
        values: signed distances in metres, shape (X, Y, Z), float32; negative inside.
        origin_m: object-frame position of sample [0, 0, 0], shape (3,).
        step_m: grid spacing, the same on every axis.
    """

    values: np.ndarray
    origin_m: np.ndarray
    step_m: float

    @property
    def shape(self) -> tuple[int, int, int]:
        x, y, z = self.values.shape
        return int(x), int(y), int(z)

    def points(self) -> np.ndarray:
        """Object-frame coordinates of every sample, shape (X, Y, Z, 3)."""
        axes = [self.origin_m[i] + self.step_m * np.arange(n) for i, n in enumerate(self.shape)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)

    def query(self, points_m: np.ndarray) -> np.ndarray:
        """Trilinear interpolation at object-frame points (N, 3); clamps outside the grid."""
        shape = np.array(self.shape, np.int64)
        idx = (np.asarray(points_m, np.float64) - self.origin_m) / self.step_m
        np.clip(idx, 0.0, shape - 1.0, out=idx)
        lo = np.minimum(idx.astype(np.int64), shape - 2)
        frac = idx - lo
        # One flat gather per cell corner instead of three-array fancy indexing.
        stride_y, stride_x = shape[2], shape[1] * shape[2]
        base = lo[:, 0] * stride_x + lo[:, 1] * stride_y + lo[:, 2]
        flat = self.values.reshape(-1)
        fx, fy, fz = frac[:, 0], frac[:, 1], frac[:, 2]
        gx, gy, gz = 1.0 - fx, 1.0 - fy, 1.0 - fz
        out = np.zeros(len(idx))
        for dx, wx in ((0, gx), (stride_x, fx)):
            for dy, wy in ((0, gy), (stride_y, fy)):
                wxy = wx * wy
                corner = base + (dx + dy)
                out += wxy * (gz * flat[corner] + fz * flat[corner + 1])
        return out


def sdf_layout(
    bounds_m: np.ndarray, *, samples_longest_axis: int, padding_m: float
) -> tuple[np.ndarray, float, tuple[int, int, int]]:
    """(origin (3,), step, node counts) of the grid over `bounds_m` (2, 3) padded on every side, as
    the authors lay it out: step = (longest padded extent) / samples."""
    lo, hi = np.asarray(bounds_m[0], np.float64) - padding_m, np.asarray(bounds_m[1], np.float64) + padding_m
    step = float(np.max(hi - lo)) / samples_longest_axis
    counts = np.floor((hi - lo) / step).astype(np.int64) + 1
    return lo, step, (int(counts[0]), int(counts[1]), int(counts[2]))


def compute_sdf_grid(mesh: trimesh.Trimesh, *, samples_longest_axis: int, padding_m: float) -> SdfGrid:
    """Sample the signed distance of a watertight mesh on the padded bounding-box grid."""
    lo, step, counts = sdf_layout(
        np.asarray(mesh.bounds), samples_longest_axis=samples_longest_axis, padding_m=padding_m
    )
    grid = SdfGrid(values=np.zeros(tuple(counts), np.float32), origin_m=lo, step_m=step)
    points = grid.points().reshape(-1, 3)
    distances = igl.signed_distance(
        points,
        np.asarray(mesh.vertices, np.float64),
        np.asarray(mesh.faces, np.int64),
        sign_type=igl.SIGNED_DISTANCE_TYPE_PSEUDONORMAL,
    )[0]
    return SdfGrid(values=np.asarray(distances, np.float32).reshape(tuple(counts)), origin_m=lo, step_m=step)


def sample_surface(mesh: trimesh.Trimesh, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Area-uniform surface points (count, 3) with outward unit normals (count, 3), seeded."""
    sampled = trimesh.sample.sample_surface(mesh, count, seed=seed)
    points, face_index = sampled[0], sampled[1]
    normals = np.asarray(mesh.face_normals)[np.asarray(face_index)]
    return np.asarray(points, np.float64), np.asarray(normals, np.float64)
