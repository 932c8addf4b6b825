"""What a policy receives: the observation keys, as named constants both sides use, and the object
cloud a planner should reason about.

An observation is a `Mapping[str, np.ndarray]` built by the harness (`harness.perception`):

- DEPTH (H, W) float32 metres, 0 = invalid; INTRINSICS (3, 3); EXTRINSICS (4, 4) world-from-camera
  with OpenCV camera axes (x right, y down, z forward);
- TABLE_TOP_Z (1,) float32: world z of the table top (the world has z up);
- optionally CLOUD (N, 3) world points, NORMALS (N, 3) outward unit normals and CLOUD_MASK (N,)
  valid flags (the cloud is padded to a fixed N), CLOUD_INSTANCE (N,) int32 the simulator's
  instance of each cloud point (-1: none; only when the policy asks, see `observation_keys`),
  SEGMENTATION (H, W) int32 instance ids (-1: not an object) and RGB (H, W, 3) uint8.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from policies.cloud import MIN_NORM, TABLE_CLEARANCE_M, above_table, depth_cloud

Observation = Mapping[str, np.ndarray]

DEPTH = "depth"
INTRINSICS = "intrinsics"
EXTRINSICS = "extrinsics"
TABLE_TOP_Z = "table_top_z"
CLOUD = "cloud"
NORMALS = "normals"
CLOUD_MASK = "cloud_mask"
CLOUD_INSTANCE = "cloud_instance"
SEGMENTATION = "segmentation"
RGB = "rgb"


class ObservationError(ValueError):
    """An observation lacks what a policy needs, or its arrays disagree in shape."""


def table_top_z(observation: Observation) -> float:
    """World z of the table top: the observation's TABLE_TOP_Z, else 0 (the default cell)."""
    if TABLE_TOP_Z not in observation:
        return 0.0
    return float(np.asarray(observation[TABLE_TOP_Z]).reshape(-1)[0])


def observation_cloud(
    observation: Observation, clearance_m: float = TABLE_CLEARANCE_M
) -> tuple[np.ndarray, np.ndarray]:
    """The object points a policy should reason about, with outward unit normals.

    Uses the harness's cloud when it has normals (keeping CLOUD_MASK rows), else back-projects
    DEPTH with image normals (`policies.cloud.depth_cloud`). Either way, non-finite rows, rows
    without a normal and table points (lower than `clearance_m` above TABLE_TOP_Z) are dropped.

    Returns:
        points (M, 3) float64 world metres and normals (M, 3) float64 unit vectors.
    """
    if CLOUD in observation and NORMALS in observation:
        points = np.asarray(observation[CLOUD], dtype=np.float64).reshape(-1, 3)
        normals = np.asarray(observation[NORMALS], dtype=np.float64).reshape(-1, 3)
        if points.shape != normals.shape:
            raise ObservationError(f"cloud {points.shape} and normals {normals.shape} differ in shape")
        if CLOUD_MASK in observation:
            mask = np.asarray(observation[CLOUD_MASK]).reshape(-1).astype(bool)
            if mask.shape[0] != points.shape[0]:
                raise ObservationError(f"cloud_mask has {mask.shape[0]} rows for {points.shape[0]} points")
            points, normals = points[mask], normals[mask]
    elif DEPTH in observation:
        for key in (INTRINSICS, EXTRINSICS):
            if key not in observation:
                raise ObservationError(f"observation has depth but no {key!r}; keys: {sorted(observation)}")
        points, normals, _ = depth_cloud(observation[DEPTH], observation[INTRINSICS], observation[EXTRINSICS])
    else:
        raise ObservationError(
            f"observation has neither 'cloud'+'normals' nor 'depth'; keys: {sorted(observation)}"
        )
    norm = np.linalg.norm(normals, axis=1)
    keep = np.all(np.isfinite(points), axis=1) & np.isfinite(norm) & (norm > MIN_NORM)
    keep[keep] &= above_table(points[keep], table_top_z(observation), clearance_m)
    return points[keep], normals[keep] / norm[keep, None]
