"""The policy contract (what a policy is and receives) and the cloud tools analytic policies share.

A policy maps one observation (a `Mapping[str, np.ndarray]` built by the harness) to grasps ranked
best first. The observation keys are:

- "depth" (H, W) float32 metres, 0 = invalid; "intrinsics" (3, 3); "extrinsics" (4, 4)
  world-from-camera with OpenCV camera axes (x right, y down, z forward);
- optionally "cloud" (N, 3) world points, "normals" (N, 3) outward unit normals and "cloud_mask" (N,)
  valid flags (the cloud is padded to a fixed N), and "segmentation" (H, W) int32 ids (-1 background).

The world has z up and the table top at z = 0. Shared tools: `observation_cloud` (object points with
normals from either source), `voxel_downsample`, `count_in_boxes` (gripper collision checks) and
`grasp_nms` (GraspNet's rule). Nothing here imports `harness` (data flows one way, so a policy can
be developed and tested without the simulator) or scipy (the KD-tree is passed in).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np

from policies.grasp import Grasp

Observation = Mapping[str, np.ndarray]

# Points below this height are the table top (plus depth noise), not an object: a grasp planner that
# pairs table points with object points proposes grasps through the table.
TABLE_POINT_Z_M = 0.005
# Image-neighbour depth differences above this fraction of the centre depth cross a silhouette, so the
# neighbour belongs to another surface and must not shape the normal.
NORMAL_DEPTH_JUMP_REL = 0.05
# Boxes per ball-query batch in `count_in_boxes`: bounds the gathered (points, 3, 3) rotations.
_BOX_BATCH = 256
# Normals (or cross products) shorter than this carry no direction.
_MIN_NORM = 1e-12


class BallQueryTree(Protocol):
    """What the box and neighbour helpers need of a KD-tree (scipy's cKDTree), so this module does
    not import scipy."""

    def query_ball_point(self, x: np.ndarray, r: float | np.ndarray) -> Any:
        """One list of point indices within r of each row of x (an object array of lists)."""
        ...


class PolicyError(ValueError):
    """A policy cannot be found, built or fed (a ValueError, so callers may catch either)."""


@runtime_checkable
class Policy(Protocol):
    """A grasp policy.

    `plan` must draw all randomness from `rng`, so a run is a pure function of the observation and
    the generator state. A policy may define `reset()` to drop per-episode state; call it through
    `reset_policy`, which tolerates policies without one.
    """

    @property
    def name(self) -> str:
        """Short identifier used in records and reports."""
        ...

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        """Grasps in the world frame, ranked best first; may be empty (no grasp found)."""
        ...


def reset_policy(policy: Policy) -> None:
    """Call `policy.reset()` if the policy defines one (reset is optional in the contract)."""
    reset = getattr(policy, "reset", None)
    if callable(reset):
        reset()


def observation_cloud(
    observation: Observation, table_z_m: float = TABLE_POINT_Z_M
) -> tuple[np.ndarray, np.ndarray]:
    """The object points a policy should reason about, with outward unit normals.

    Uses the harness's fused cloud when it has normals (keeping `cloud_mask` rows), else
    back-projects "depth" with normals from image neighbours. Either way, non-finite rows, rows
    without a normal and table points (z < `table_z_m`) are dropped.

    Returns:
        points (M, 3) float64 world metres and normals (M, 3) float64 unit vectors.
    """
    if "cloud" in observation and "normals" in observation:
        points = np.asarray(observation["cloud"], dtype=np.float64).reshape(-1, 3)
        normals = np.asarray(observation["normals"], dtype=np.float64).reshape(-1, 3)
        if points.shape != normals.shape:
            raise PolicyError(f"cloud {points.shape} and normals {normals.shape} differ in shape")
        if "cloud_mask" in observation:
            mask = np.asarray(observation["cloud_mask"]).reshape(-1).astype(bool)
            if mask.shape[0] != points.shape[0]:
                raise PolicyError(f"cloud_mask has {mask.shape[0]} rows for {points.shape[0]} points")
            points, normals = points[mask], normals[mask]
    elif "depth" in observation:
        for key in ("intrinsics", "extrinsics"):
            if key not in observation:
                raise PolicyError(f"observation has depth but no {key!r}; keys: {sorted(observation)}")
        points, normals = depth_cloud(
            observation["depth"], observation["intrinsics"], observation["extrinsics"]
        )
    else:
        raise PolicyError(
            f"observation has neither 'cloud'+'normals' nor 'depth'; keys: {sorted(observation)}"
        )
    norm = np.linalg.norm(normals, axis=1)
    keep = np.all(np.isfinite(points), axis=1) & np.isfinite(norm) & (norm > _MIN_NORM)
    keep[keep] &= points[keep, 2] >= table_z_m
    return points[keep], normals[keep] / norm[keep, None]


def depth_cloud(
    depth_m: np.ndarray, intrinsics: np.ndarray, extrinsics: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World points and camera-facing normals of the valid pixels of one depth image.

    Pixels are un-projected through their centres (u + 0.5, v + 0.5), the convention MuJoCo
    renders with. Normals are the cross product of image-space tangents (central differences,
    one-sided where a neighbour is invalid or across a silhouette): exact for planes and free of
    a neighbour search. Pixels with no usable neighbour along an axis are dropped, since a
    guessed normal would mislead an antipodal test.

    Args:
        depth_m: (H, W) metres along the optical axis, 0 or non-finite = invalid.
        intrinsics: (3, 3) pinhole matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]].
        extrinsics: (4, 4) world-from-camera, OpenCV camera axes.

    Returns:
        points (M, 3) and unit normals (M, 3), float64, world frame.
    """
    depth = np.asarray(depth_m, dtype=np.float64)
    k = np.asarray(intrinsics, dtype=np.float64)
    tf = np.asarray(extrinsics, dtype=np.float64)
    if depth.ndim != 2 or k.shape != (3, 3) or tf.shape != (4, 4):
        raise PolicyError(
            f"need depth (H, W), intrinsics (3, 3), extrinsics (4, 4); got "
            f"{depth.shape}, {k.shape}, {tf.shape}"
        )
    h, w = depth.shape
    valid = np.isfinite(depth) & (depth > 0.0)
    z = np.where(valid, depth, 0.0)
    x = ((np.arange(w) + 0.5 - k[0, 2]) / k[0, 0])[None, :] * z
    y = ((np.arange(h) + 0.5 - k[1, 2]) / k[1, 1])[:, None] * z
    cam = np.stack([x, y, z], axis=-1)  # (H, W, 3)
    normals, ok = _image_normals(cam, valid)
    rotation, origin = tf[:3, :3], tf[:3, 3]
    return cam[ok] @ rotation.T + origin, normals[ok] @ rotation.T


def _image_normals(cam: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Camera-frame unit normals (H, W, 3) toward the camera, and where they exist (H, W) bool."""
    h, w = valid.shape
    pad = np.pad(cam, ((1, 1), (1, 1), (0, 0)))
    pad_ok = np.pad(valid, 1)
    z = cam[..., 2]
    ok = valid.copy()
    tangents = []
    for dr, dc in ((0, 1), (1, 0)):  # along columns (u), then along rows (v)
        sides = []
        for sign in (1, -1):
            rows = slice(1 + sign * dr, 1 + sign * dr + h)
            cols = slice(1 + sign * dc, 1 + sign * dc + w)
            nb = pad[rows, cols]
            good = pad_ok[rows, cols] & (np.abs(nb[..., 2] - z) <= NORMAL_DEPTH_JUMP_REL * z)
            sides.append((np.where(good[..., None], nb, cam), good))
        (plus, good_plus), (minus, good_minus) = sides
        tangents.append(plus - minus)
        ok &= good_plus | good_minus
    n = np.cross(tangents[1], tangents[0])  # dv x du faces the camera for x-right, y-down axes
    norm = np.linalg.norm(n, axis=-1)
    ok &= norm > _MIN_NORM
    facing = np.sum(n * cam, axis=-1)
    n *= (np.where(facing > 0.0, -1.0, 1.0) / np.maximum(norm, _MIN_NORM))[..., None]
    return n, ok


def voxel_downsample(
    points: np.ndarray, normals: np.ndarray, voxel_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """One point per occupied voxel: the mean point and the renormalised mean normal.

    Point-count thresholds (an empty grasp, support between the jaws) mean the same at any camera
    distance only on a cloud of known density. Output is in voxel-key order, so it is deterministic;
    voxels whose normals cancel (both sides of a thin wall) are dropped, as they have no direction.

    Args:
        points: (M, 3) metres; normals: (M, 3) unit; voxel_m: voxel edge, > 0.

    Returns:
        points (V, 3) and unit normals (V, 3), V <= M.
    """
    if voxel_m <= 0:
        raise PolicyError(f"voxel_m must be > 0, got {voxel_m}")
    if len(points) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    cells = np.floor(points / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    # One int64 key per voxel: a 1-D unique is much faster than unique(axis=0).
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    columns = np.hstack([points, normals])
    sums = np.stack([np.bincount(inverse, columns[:, k], len(counts)) for k in range(6)], axis=1)
    norm = np.linalg.norm(sums[:, 3:], axis=1)
    ok = norm > _MIN_NORM
    return sums[ok, :3] / counts[ok, None], sums[ok, 3:] / norm[ok, None]


def grasp_nms(
    centres: np.ndarray,
    rotations: np.ndarray,
    scores: np.ndarray,
    max_distance_m: float,
    max_angle_rad: float,
    top_k: int,
    accept: Callable[[np.ndarray], np.ndarray] | None = None,
    batch: int = 64,
) -> list[int]:
    """Greedy grasp NMS as GraspNet's graspnms, over the candidates `accept` admits; best first.

    A candidate is dropped when it lies within `max_distance_m` AND `max_angle_rad` of a kept one;
    a grasp and its 180-degree roll about the approach (the same jaws, swapped) count as one
    rotation. `accept(indices) -> (n,) bool` is an expensive feasibility test (a collision check
    that does not change scores): it runs lazily, in score order and in batches, only on
    candidates no kept grasp suppresses, which gives the same result as filtering first.

    Args:
        centres (C, 3), rotations (C, 3, 3), scores (C,).

    Returns:
        at most `top_k` indices into the candidates, by descending score (ties by index).
    """
    order = np.argsort(-scores, kind="stable")
    alive = np.ones(len(order), dtype=bool)  # by rank
    verdict = np.zeros(len(order), dtype=np.int8)  # by index: 0 unknown, 1 accepted, -1 rejected
    min_trace = 1.0 + 2.0 * math.cos(max_angle_rad)
    kept: list[int] = []
    rank = 0
    while len(kept) < top_k:
        ahead = np.flatnonzero(alive[rank:])
        if len(ahead) == 0:
            break
        rank += int(ahead[0])
        i = int(order[rank])
        if accept is not None and verdict[i] == 0:
            todo = order[rank:][alive[rank:]][:batch]
            todo = todo[verdict[todo] == 0]
            verdict[todo] = np.where(accept(todo), 1, -1)
        rank += 1
        if accept is not None and verdict[i] < 0:
            continue
        kept.append(i)
        rest = order[rank:]
        near = np.linalg.norm(centres[rest] - centres[i], axis=1) < max_distance_m
        cols = np.einsum("njc,jc->nc", rotations[rest], rotations[i])  # column-wise dot products
        trace = np.maximum(cols.sum(axis=1), cols[:, 0] - cols[:, 1] - cols[:, 2])
        alive[rank:] &= ~(near & (trace > min_trace))
    return kept


def count_in_boxes(
    pts: np.ndarray, tree: BallQueryTree, centres: np.ndarray, rotations: np.ndarray, halves: np.ndarray
) -> np.ndarray:
    """(B,) points of `pts` (N, 3) inside each oriented box, boundary included (`OrientedBox.contains`).

    Boxes: centres (B, 3), rotations (B, 3, 3) box -> world, half sizes (B, 3); a ball query of each
    box's half-diagonal narrows the points before the exact test.
    """
    counts = np.zeros(len(centres), dtype=np.int64)
    for start in range(0, len(centres), _BOX_BATCH):
        sl = slice(start, start + _BOX_BATCH)
        owner, idx = flatten_ball_query(
            tree.query_ball_point(centres[sl], np.linalg.norm(halves[sl], axis=1))
        )
        if len(idx) == 0:
            continue
        local = np.einsum("ni,nik->nk", pts[idx] - centres[sl][owner], rotations[sl][owner])
        inside = np.all(np.abs(local) <= halves[sl][owner], axis=1)
        counts[sl] = np.bincount(owner[inside], minlength=len(centres[sl]))
    return counts


def flatten_ball_query(lists: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ball-query results (one index list per query point) -> flat (owner (T,), index (T,)) arrays."""
    lengths = np.fromiter((len(x) for x in lists), dtype=np.intp, count=len(lists))
    if lengths.sum() == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    return np.repeat(np.arange(len(lists)), lengths), np.concatenate([np.asarray(x, np.intp) for x in lists])
