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

from policies.csjo.pooled_mlp import pooled_mlp
from policies.learned.layers import PointwiseMLP, fold, run_folded

# Point coordinates in the grasp frame are divided by this, so inputs are of order one.
LOCAL_SCALE_M = 0.05


@dataclass(frozen=True)
class ScoreNetConfig:
    """Widths of ScoreNet; it scores the `local_points` object points nearest the grasp point
    (of the `object_points` a crop has), the ones a grasp touches or collides with."""

    object_points: int = 256
    local_points: int = 64
    point_dims: tuple[int, ...] = (32, 64, 64)
    gripper_dims: tuple[int, ...] = (32, 64)
    head_dim: int = 64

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

    def local(
        self, points: torch.Tensor, valid: torch.Tensor, translation: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The `local_points` (B, k, 3) nearest each grasp point t (B, 3) and their valid (B, k)."""
        k = min(self.config.local_points, points.shape[1])
        with torch.no_grad():
            gap = (points - translation[:, None, :]).square().sum(-1).masked_fill(~valid, torch.inf)
            nearest = torch.topk(gap, k, dim=1, largest=False).indices  # (B, k)
        points = torch.gather(points, 1, nearest[..., None].expand(-1, -1, 3))
        valid = torch.gather(valid, 1, nearest)
        return points, valid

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
        points, valid = self.local(points, valid, translation)
        local = (points - translation[:, None, :]) @ rotation / LOCAL_SCALE_M
        n = points.shape[1]
        opening = torch.stack([width, depth], dim=-1)[:, None, :].expand(-1, n, -1) / LOCAL_SCALE_M
        encoded = self.points(torch.cat([local, opening], dim=-1))
        if not bool(valid.all()):
            encoded = encoded.masked_fill(~valid[..., None], -torch.inf)
        encoded = encoded.amax(dim=1)
        encoded = torch.where(torch.isfinite(encoded), encoded, torch.zeros_like(encoded))
        grip = self.gripper(gripper / LOCAL_SCALE_M).amax(dim=1)
        return self.head(torch.cat([encoded, grip], dim=-1))[:, 0]


class FoldedScoreNet:
    """A trained ScoreNet in eval mode, restated for the 300 steps of test-time refinement: the
    same scores and gradients (to float32 rounding) in fewer passes over the (B, k, C) activations.

    Every BatchNorm is folded once; the grasp frame is applied to the first layer's weights
    (((p - t) R / s) W = (p - t) (R W / s), a (3, C) product per grasp instead of rotating every
    point); the max-pool is taken before the last layer's bias and ReLU (both monotonic in each
    channel, so the pooled values are the same), and its backward runs on the winning points only
    (`pooled_mlp`).
    """

    def __init__(self, net: ScoreNet) -> None:
        if net.training:
            raise ValueError("FoldedScoreNet needs a ScoreNet in eval mode (call .eval() first)")
        self.net = net
        with torch.no_grad():
            self.points = net.points.folded()
            self.gripper = net.gripper.folded()
            first, norm, _, out = net.head
            assert isinstance(first, nn.Linear) and isinstance(norm, nn.BatchNorm1d)
            assert isinstance(out, nn.Linear)
            self.head = fold(first, norm)
            self.out = (out.weight, out.bias)

    def __call__(
        self,
        points: torch.Tensor,
        valid: torch.Tensor,
        translation: torch.Tensor,
        rotation: torch.Tensor,
        width: torch.Tensor,
        depth: torch.Tensor,
        gripper: torch.Tensor,
    ) -> torch.Tensor:
        """Scores (B,), as `ScoreNet.forward`."""
        points, valid = self.net.local(points, valid, translation)
        (w1, b1), *middle, (w_last, b_last) = self.points
        frame = rotation @ (w1[:, :3].T / LOCAL_SCALE_M)  # (B, 3, C1)
        offset = torch.stack([width, depth], dim=-1) @ (w1[:, 3:].T / LOCAL_SCALE_M) + b1  # (B, C1)
        first = torch.baddbmm(offset[:, None], points - translation[:, None, :], frame)  # (B, k, C1)
        pooled = pooled_mlp(first, middle, w_last, None if bool(valid.all()) else valid)
        encoded = (pooled + b_last).relu()  # an all-invalid crop pools to 0, as ScoreNet
        with torch.no_grad():
            grip = run_folded(gripper / LOCAL_SCALE_M, self.gripper).amax(dim=1)
        hidden = (torch.cat([encoded, grip], dim=-1) @ self.head[0].T + self.head[1]).relu()
        return (hidden @ self.out[0].T + self.out[1])[:, 0]
