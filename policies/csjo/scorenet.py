"""ScoreNet: a grasp's score ln(u_max / mu) from the object points around the posed gripper.

The authors (method facts 4.2) pool a PointNet++ over the object points concatenated with the
posed gripper points (detached), add a 128-d feature of the posed gripper points alone and score
their concatenation with a head that has no nonlinearity. The pose gradient then reaches the score
only through the gripper-only feature, additively: it moves every grasp the same way whatever the
object looks like near it. Here the object points are expressed in the frame of the posed gripper
((p - t) R, differentiable in t and R) with the opening and depth beside them, a shared MLP and
max-pool encode them, a second one encodes the gripper's own surface points (`gripper_points`), and
an MLP head scores the pair; so the gradient in t, R and the width says which way the local
geometry improves. The head is linear at its output: scores are regressed with Smooth L1 to the
labels' ln(1 / mu) (0 for a failed grasp), as the authors train theirs.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch
from torch import nn

from policies.learned.layers import PointwiseMLP

# Point coordinates in the grasp frame are divided by this, so inputs are of order one.
LOCAL_SCALE_M = 0.05


@dataclass(frozen=True)
class ScoreNetConfig:
    """Widths of ScoreNet; it scores the `local_points` object points nearest the grasp point
    (of the `object_points` a crop has), the ones a grasp touches or collides with."""

    object_points: int = 256
    local_points: int = 128
    point_dims: tuple[int, ...] = (32, 64, 128)
    gripper_dims: tuple[int, ...] = (32, 64)
    head_dim: int = 128

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


class ScoreNet(nn.Module):
    """(object points (B, N, 3) world, valid (B, N), t (B, 3), R (B, 3, 3), width (B,), depth (B,),
    gripper points (B, G, 3) in the grasp frame) -> scores (B,)."""

    def __init__(self, config: ScoreNetConfig | None = None) -> None:
        super().__init__()
        self.config = c = config or ScoreNetConfig()
        self.points = PointwiseMLP((5, *c.point_dims))
        self.gripper = PointwiseMLP((3, *c.gripper_dims))
        joint = c.point_dims[-1] + c.gripper_dims[-1]
        self.head = nn.Sequential(
            nn.Linear(joint, c.head_dim), nn.BatchNorm1d(c.head_dim), nn.ReLU(), nn.Linear(c.head_dim, 1)
        )

    def forward(
        self,
        points: torch.Tensor,
        valid: torch.Tensor,
        translation: torch.Tensor,
        rotation: torch.Tensor,
        width: torch.Tensor,
        depth: torch.Tensor,
        gripper: torch.Tensor,
    ) -> torch.Tensor:
        k = min(self.config.local_points, points.shape[1])
        with torch.no_grad():
            gap = (points - translation[:, None, :]).square().sum(-1).masked_fill(~valid, torch.inf)
            nearest = torch.topk(gap, k, dim=1, largest=False).indices  # (B, k)
        points = torch.gather(points, 1, nearest[..., None].expand(-1, -1, 3))
        valid = torch.gather(valid, 1, nearest)
        local = (points - translation[:, None, :]) @ rotation / LOCAL_SCALE_M
        n = points.shape[1]
        opening = torch.stack([width, depth], dim=-1)[:, None, :].expand(-1, n, -1) / LOCAL_SCALE_M
        encoded = self.points(torch.cat([local, opening], dim=-1))
        if not bool(valid.all()):  # refinement's crops are all valid: the mask would copy for nothing
            encoded = encoded.masked_fill(~valid[..., None], -torch.inf)
        encoded = encoded.amax(dim=1)
        encoded = torch.where(torch.isfinite(encoded), encoded, torch.zeros_like(encoded))
        grip = self.gripper(gripper / LOCAL_SCALE_M).amax(dim=1)
        return self.head(torch.cat([encoded, grip], dim=-1))[:, 0]
