"""A batch of grasps as tensors, the form C-SJO optimises, and the angle code it optimises in.

The refinement moves each grasp's in-plane angle through a code (sin 2 theta, cos 2 theta) rather
than theta itself: the code has no wrap-around at 0 and pi (a two-finger grasp is the same at theta
and theta + pi), so Adam's steps stay continuous. The authors start from a tanh-shifted code; here
the code starts exactly at the grasp's angle (`angle_code`, `angle_from_code`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields

import torch


@dataclass
class GraspTensors:
    """G grasps: translation (G, 3), approach (G, 3), angle (G,) radians, width (G,), depth (G,)
    metres, score (G,)."""

    translation: torch.Tensor
    approach: torch.Tensor
    angle: torch.Tensor
    width: torch.Tensor
    depth: torch.Tensor
    score: torch.Tensor

    def map(self, fn: Callable[[torch.Tensor], torch.Tensor]) -> GraspTensors:
        """The same grasps with `fn` applied to every field (a copy, a subset by index)."""
        return GraspTensors(*(fn(getattr(self, f.name)) for f in fields(self)))

    def put(self, index: torch.Tensor, other: GraspTensors) -> None:
        """Write `other`'s grasps (K,) into rows `index` (K,) of these, in place."""
        for f in fields(self):
            getattr(self, f.name)[index] = getattr(other, f.name)


def angle_code(angle: torch.Tensor) -> torch.Tensor:
    """The code (..., 2) = (sin 2 theta, cos 2 theta) of angles (...,) in radians."""
    return torch.stack([torch.sin(2 * angle), torch.cos(2 * angle)], dim=-1)


def angle_from_code(code: torch.Tensor) -> torch.Tensor:
    """theta in [0, pi) from the code (..., 2) = (sin 2 theta, cos 2 theta), unnormalised."""
    theta = 0.5 * torch.atan2(code[..., 0], code[..., 1])
    return torch.where(theta < 0, theta + math.pi, theta)
