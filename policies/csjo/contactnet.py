"""ContactNet: the contact maps a good grasp near the current pose would make on the object.

The authors' design (method facts 4.1), narrowed so that 300 refinement steps of 25 grasps fit a
laptop CPU: a PointNet++ encoder of the object points (two set abstractions and two feature
propagations back to every object point, where the authors use four and 256-d features), a shared
MLP and max-pool over the gripper's surface points (`gripper_points`, posed by the grasp), and two
per-point heads on the concatenation that regress D_hat and PD_hat. Both point sets are centred on
the object points' centroid. The object encoding does not depend on the grasp, so refinement
computes it once per object (`encode_object`) and only the gripper branch and heads per step.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch
from torch import nn

from policies.csjo.pointnet import FeaturePropagation, SetAbstraction
from policies.learned.layers import PointwiseMLP, pointwise_head, run_folded


@dataclass(frozen=True)
class ContactNetConfig:
    """Widths and grouping of ContactNet (radii in metres)."""

    object_points: int = 256
    sa1_points: int = 128
    sa1_radius_m: float = 0.04
    sa1_samples: int = 32
    sa2_points: int = 32
    sa2_radius_m: float = 0.1
    sa2_samples: int = 16
    feature_dim: int = 64
    gripper_dim: int = 32
    head_dim: int = 32

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def centroid(points: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """(B, 1, 3) mean of the `valid` (B, N) rows of points (B, N, 3)."""
    weight = valid.to(points.dtype)[..., None]
    return (points * weight).sum(1, keepdim=True) / weight.sum(1, keepdim=True).clamp_min(1.0)


class ContactNet(nn.Module):
    """(object points (B, N, 3), valid (B, N), posed gripper points (B, G, 3)) -> (D_hat, PD_hat),
    each (B, N)."""

    def __init__(self, config: ContactNetConfig | None = None) -> None:
        super().__init__()
        self.config = c = config or ContactNetConfig()
        f = c.feature_dim
        self.sa1 = SetAbstraction(c.sa1_points, c.sa1_radius_m, c.sa1_samples, (3, f // 2, f // 2, f))
        self.sa2 = SetAbstraction(c.sa2_points, c.sa2_radius_m, c.sa2_samples, (3 + f, f, f, 2 * f))
        self.fp2 = FeaturePropagation((2 * f + f, f, f))
        self.fp1 = FeaturePropagation((f + 3, f, f))
        self.gripper = PointwiseMLP((3, c.gripper_dim, c.gripper_dim))
        self.d_head = pointwise_head(f + c.gripper_dim, (c.head_dim, c.head_dim), 1)
        self.pd_head = pointwise_head(f + c.gripper_dim, (c.head_dim, c.head_dim), 1)

    def encode_object(self, points: torch.Tensor, valid: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(features (B, N, F), centroid (B, 1, 3)) of the object points."""
        centre = centroid(points, valid)
        xyz = points - centre
        xyz1, valid1, f1 = self.sa1(xyz, valid, None)
        xyz2, valid2, f2 = self.sa2(xyz1, valid1, f1)
        f1 = self.fp2(xyz1, xyz2, valid2, f2, f1)
        return self.fp1(xyz, xyz1, valid1, f1, xyz), centre

    def maps(
        self, features: torch.Tensor, centre: torch.Tensor, gripper: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(D_hat, PD_hat) (B, N) from an object encoding and posed gripper points (B, G, 3)."""
        grip = self.gripper(gripper - centre).amax(dim=1)  # (B, F_g)
        joint = torch.cat([features, grip[:, None].expand(-1, features.shape[1], -1)], dim=-1)
        return self.d_head(joint)[..., 0], self.pd_head(joint)[..., 0]

    def project_object(self, features: torch.Tensor) -> ProjectedHeads:
        """Both heads folded for eval (BatchNorm into each Linear) with their first layer applied to
        the object part of the input: a step of refinement then adds only the gripper's part."""
        return _project((self.d_head, self.pd_head), self.gripper, features)

    def maps_projected(
        self, projected: ProjectedHeads, centre: torch.Tensor, gripper: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """`maps` in eval mode from `project_object`'s output: the same values, a layer fewer per point."""
        return projected.finish(run_folded(gripper - centre, projected.gripper).amax(dim=1))

    def forward(
        self, points: torch.Tensor, valid: torch.Tensor, gripper: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        features, centre = self.encode_object(points, valid)
        return self.maps(features, centre, gripper)


@dataclass(frozen=True)
class ProjectedHeads:
    """Both heads folded for eval and stacked (index 0: D, 1: PD): `object_part` (2, B, N, H) their
    first layer on the object features (bias included), `gripper_weight` (2, F_g, H) that layer's
    gripper columns, `layers` the (weight (2, H, H'), bias (2, 1, H')) of the hidden layers after
    it, `out` the output layer's (weight (2, H', 1), bias (2, 1, 1)); weights transposed for `bmm`;
    `gripper` the gripper branch's folded layers."""

    object_part: torch.Tensor
    gripper_weight: torch.Tensor
    layers: tuple[tuple[torch.Tensor, torch.Tensor], ...]
    out: tuple[torch.Tensor, torch.Tensor]
    gripper: list[tuple[torch.Tensor, torch.Tensor]]

    def finish(self, grip: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(D_hat, PD_hat), each (B, N), for gripper features (B, F_g): one product per layer for
        both heads."""
        two, b, n, _ = self.object_part.shape
        x = self.object_part + torch.matmul(grip, self.gripper_weight)[:, :, None]
        x = x.relu_().reshape(two, b * n, -1)
        for weight, bias in self.layers:
            x = torch.bmm(x, weight).add_(bias).relu_()
        weight, bias = self.out
        maps = torch.bmm(x, weight).add_(bias).reshape(two, b, n)
        return maps[0], maps[1]


def _project(
    heads: tuple[nn.Sequential, nn.Sequential], gripper: PointwiseMLP, features: torch.Tensor
) -> ProjectedHeads:
    folded, outs = [], []
    for head in heads:
        mlp, out = head[0], head[1]
        assert isinstance(mlp, PointwiseMLP) and isinstance(out, nn.Linear)
        folded.append(mlp.folded())
        outs.append((out.weight.T, out.bias[None]))
    f = features.shape[-1]
    first = [layers[0] for layers in folded]
    object_part = torch.stack([features @ weight[:, :f].T + bias for weight, bias in first])
    gripper_weight = torch.stack([weight[:, f:].T for weight, _ in first])
    hidden = tuple(
        (torch.stack([w.T for w, _ in pair]), torch.stack([b[None] for _, b in pair]))
        for pair in zip(*(layers[1:] for layers in folded), strict=True)
    )
    out = (torch.stack([w for w, _ in outs]), torch.stack([b for _, b in outs]))
    return ProjectedHeads(object_part, gripper_weight, hidden, out, gripper.folded())
