"""PointNet++ pieces for ContactNet and ScoreNet: set abstraction and feature propagation.

As votenet's modules, on which the authors build theirs: a set abstraction picks centroids by
farthest-point sampling, groups the first `nsample` points within `radius` of each (in index order,
padded by repeating the first), feeds their offsets (divided by the radius, `normalize_xyz`) and
features through a shared MLP and max-pools; feature propagation carries features back to denser
points by inverse-distance weighting of the 3 nearest. Object crops are small (hundreds of points),
so grouping is one dense (B, M, N) distance matrix.
"""

from __future__ import annotations

import torch
from torch import nn

from policies.learned.grouping import farthest_point_sample, squared_distances
from policies.learned.layers import PointwiseMLP

# Inverse-distance weights are 1 / (d + eps), as votenet's three_interpolate.
_IDW_EPS_M = 1e-8


def ball_group(
    centroids: torch.Tensor, points: torch.Tensor, valid: torch.Tensor, radius_m: float, nsample: int
) -> torch.Tensor:
    """(B, M, nsample) indices of the first `nsample` `valid` points (B, N) of `points` (B, N, 3)
    within `radius_m` of each centroid (B, M, 3), padded by repeating the first; a centroid with no
    such point takes point 0."""
    n = points.shape[1]
    inside = (squared_distances(centroids, points) < radius_m**2) & valid[:, None, :]
    order = torch.arange(n, device=points.device).expand_as(inside)
    key = torch.where(inside, order, order + n)
    top, index = torch.topk(key, min(nsample, n), dim=-1, largest=False, sorted=True)
    found = top < n
    first = torch.where(found[..., :1], index[..., :1], torch.zeros_like(index[..., :1]))
    index = torch.where(found, index, first)
    if index.shape[-1] < nsample:
        index = torch.cat([index, first.expand(-1, -1, nsample - index.shape[-1])], dim=-1)
    return index


def gather_rows(values: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """values (B, N, C) at index (B, ...) -> (B, ..., C)."""
    b, c = values.shape[0], values.shape[-1]
    flat = index.reshape(b, -1)
    out = torch.gather(values, 1, flat[..., None].expand(-1, -1, c))
    return out.reshape(*index.shape, c)


class SetAbstraction(nn.Module):
    """(xyz (B, N, 3), valid (B, N), features (B, N, C) or None) -> (centroids (B, M, 3), their
    valid (B, M), features (B, M, C_out))."""

    def __init__(self, npoint: int, radius_m: float, nsample: int, channels: tuple[int, ...]) -> None:
        super().__init__()
        self.npoint, self.radius_m, self.nsample = npoint, radius_m, nsample
        self.mlp = PointwiseMLP(channels)

    def forward(
        self, xyz: torch.Tensor, valid: torch.Tensor, features: torch.Tensor | None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        chosen = farthest_point_sample(xyz, valid, self.npoint)  # (B, M)
        centroids = gather_rows(xyz, chosen)
        index = ball_group(centroids, xyz, valid, self.radius_m, self.nsample)  # (B, M, S)
        grouped = (gather_rows(xyz, index) - centroids[:, :, None]) / self.radius_m
        if features is not None:
            grouped = torch.cat([grouped, gather_rows(features, index)], dim=-1)
        centroid_valid = torch.gather(valid, 1, chosen)
        return centroids, centroid_valid, self.mlp(grouped).amax(dim=2)


class FeaturePropagation(nn.Module):
    """Features (B, M, C) of `known` (B, M, 3) points carried to `unknown` (B, N, 3) points by the
    inverse-distance weights of their 3 nearest valid known points, concatenated with the unknown
    points' own features (B, N, C') and passed through a shared MLP."""

    def __init__(self, channels: tuple[int, ...]) -> None:
        super().__init__()
        self.mlp = PointwiseMLP(channels)

    def forward(
        self,
        unknown: torch.Tensor,
        known: torch.Tensor,
        known_valid: torch.Tensor,
        known_features: torch.Tensor,
        skip: torch.Tensor | None,
    ) -> torch.Tensor:
        distance_sq = squared_distances(unknown, known).clamp_min(0.0)
        distance_sq = distance_sq.masked_fill(~known_valid[:, None, :], torch.inf)
        k = min(3, known.shape[1])
        nearest_sq, index = torch.topk(distance_sq, k, dim=-1, largest=False)
        weight = 1.0 / (nearest_sq.sqrt() + _IDW_EPS_M)
        weight = torch.where(torch.isfinite(nearest_sq), weight, torch.zeros_like(weight))
        weight = weight / weight.sum(-1, keepdim=True).clamp_min(_IDW_EPS_M)
        carried = (gather_rows(known_features, index) * weight[..., None]).sum(dim=2)
        inputs = carried if skip is None else torch.cat([carried, skip], dim=-1)
        return self.mlp(inputs)
