"""GraspNet's `batch_viewpoint_params_to_matrix` in torch, differentiable in approach and angle.

The same convention as `policies.grasp.Grasp.from_approach` (a test checks them against each other):
R = [a | y0 | a x y0] . Rx(angle), a the normalised approach, y0 = (-a_y, a_x, 0) normalised, or
(0, 1, 0) for a vertical approach.
"""

from __future__ import annotations

import torch

# |y0| below this is a vertical approach: y0 falls back to (0, 1, 0).
VERTICAL_EPS = 1e-8


def approach_angle_to_matrix(approach: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Rotations (..., 3, 3) from approach vectors (..., 3) and in-plane angles (...,) in radians."""
    a = torch.nn.functional.normalize(approach, dim=-1)
    zero = torch.zeros_like(a[..., 0])
    y0 = torch.stack([-a[..., 1], a[..., 0], zero], dim=-1)
    norm = torch.linalg.vector_norm(y0, dim=-1, keepdim=True)
    vertical = norm < VERTICAL_EPS
    fallback = torch.stack([zero, torch.ones_like(zero), zero], dim=-1)
    y0 = torch.where(vertical, fallback, y0 / norm.clamp_min(VERTICAL_EPS))
    z0 = torch.linalg.cross(a, y0, dim=-1)
    base = torch.stack([a, y0, z0], dim=-1)  # columns
    c, s = torch.cos(angle), torch.sin(angle)
    one, nil = torch.ones_like(c), torch.zeros_like(c)
    rx = torch.stack(
        [torch.stack([one, nil, nil], -1), torch.stack([nil, c, -s], -1), torch.stack([nil, s, c], -1)], -2
    )
    return base @ rx
