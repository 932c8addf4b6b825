"""Points on the gripper's surface, as ContactNet and ScoreNet see the gripper.

The authors sample 64 points uniformly on their gripper mesh (`plot_gripper_pro_max`). Here the
surface is the single `GripperSpec`'s three boxes (the two fingers and the palm, as collision
checks use them) at the grasp's own width and depth, sampled uniformly by area: a face is drawn
with probability proportional to its area, then a point uniformly on it. Points are in the grasp
frame (x approach, y closing, z height, origin at the grasp point); `pose_points` puts them in the
world, differentiably in the pose.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from policies.gripper import ROBOTIQ_2F85, GripperSpec

# The authors' gripper point count.
GRIPPER_POINTS = 64
# A box's 6 faces: (normal axis, sign); the two other axes span the face.
_FACES = [(axis, sign) for axis in range(3) for sign in (-1.0, 1.0)]


def _face_areas(half: np.ndarray) -> np.ndarray:
    """(..., 6) face areas of boxes with half sizes (..., 3), in `_FACES` order."""
    full = 2.0 * half
    spans = [full[..., (axis + 1) % 3] * full[..., (axis + 2) % 3] for axis, _ in _FACES]
    return np.stack(spans, axis=-1)


def gripper_points(
    width_m: np.ndarray,
    depth_m: np.ndarray,
    uniform: np.ndarray,
    gripper: GripperSpec = ROBOTIQ_2F85,
) -> np.ndarray:
    """(G, P, 3) points on the surfaces of G grippers opened to `width_m` (G,) at `depth_m` (G,),
    in each grasp's frame, from `uniform` (G, P, 4) draws in [0, 1) (`surface_draws`): the first
    picks the face, the other three place the point on it."""
    width_m, depth_m = np.atleast_1d(width_m).astype(np.float64), np.atleast_1d(depth_m).astype(np.float64)
    g = len(width_m)
    boxes = gripper.grasp_boxes(np.zeros((g, 3)), np.broadcast_to(np.eye(3), (g, 3, 3)), width_m, depth_m)
    centres = np.stack([c for c, _ in boxes], axis=1)  # (G, 3 boxes, 3)
    halves = np.stack([h for _, h in boxes], axis=1)
    areas = _face_areas(halves).reshape(g, -1)  # (G, 18)
    cumulative = np.cumsum(areas, axis=1) / areas.sum(axis=1, keepdims=True)
    pick = (uniform[..., :1] > cumulative[:, None, :]).sum(-1).clip(max=areas.shape[1] - 1)
    box, face = pick // len(_FACES), pick % len(_FACES)
    axis = np.array([a for a, _ in _FACES])[face]
    sign = np.array([s for _, s in _FACES])[face]
    rows = np.arange(g)[:, None]
    half = halves[rows, box]  # (G, P, 3)
    local = (2.0 * uniform[..., 1:] - 1.0) * half
    on_face = np.take_along_axis(half, axis[..., None], axis=-1)[..., 0] * sign
    np.put_along_axis(local, axis[..., None], on_face[..., None], axis=-1)
    return centres[rows, box] + local


def surface_draws(
    streams: Sequence[np.random.Generator], count: int = GRIPPER_POINTS, steps: int | None = None
) -> np.ndarray:
    """(G, count, 4) uniform draws for `gripper_points`, grasp g's from its own stream, so a grasp's
    points do not depend on which other grasps share its batch; with `steps`, (steps, G, count, 4):
    the same values as `steps` calls in a row, drawn at once."""
    if steps is None:
        return np.stack([stream.random((count, 4)) for stream in streams])
    return np.stack([stream.random((steps, count, 4)) for stream in streams], axis=1)


def pose_points(points: torch.Tensor, translation: torch.Tensor, rotation: torch.Tensor) -> torch.Tensor:
    """(G, P, 3) grasp-frame points posed by t (G, 3) and R (G, 3, 3): t + R p."""
    return translation[:, None, :] + points @ rotation.transpose(1, 2)
