"""Per-point features from a point-voxel network: a dense 3D U-Net on coarse voxels plus a point MLP.

Why not the authors' MinkUNet18: it needs sparse convolutions (MinkowskiEngine, CUDA-built), and a
dense U-Net at its 5 mm resolution over our 0.48 x 0.48 x 0.30 m workspace is 96 x 96 x 60 voxels,
several seconds per training step on this 2-core CPU. Following PVCNN (Liu et al., NeurIPS 2019),
the coarse voxel branch (7.5 mm, 64 x 64 x 40, 3 stride-2 levels: a receptive field of the whole
workspace, as MinkUNet18's 4 levels at 5 mm give) supplies context, and a per-point MLP on each
point's exact position and normal restores what voxelisation loses; the two are summed per point
after trilinear devoxelisation. Both branches are dense torch ops that run on CPU and CUDA alike.
"""

from __future__ import annotations

import itertools

import torch
from torch import nn

from policies.learned.config import DetectorConfig
from policies.learned.grid import normalised_coordinates, sample_grid
from policies.learned.layers import Conv3d, PointwiseMLP

# Point features: xyz relative to the grid centre (3) and the outward normal (3).
POINT_INPUT = 6
# Voxel features: occupancy (1) and the mean normal (3).
VOXEL_INPUT = 4


def _conv_block(cin: int, cout: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(
        Conv3d(cin, cout, 3, stride=stride, padding=1, bias=False),
        nn.BatchNorm3d(cout),
        nn.ReLU(inplace=True),
    )


class UNet3d(nn.Module):
    """Dense U-Net: (B, C_in, X, Y, Z) -> (B, channels[0], X, Y, Z); each level halves the grid."""

    def __init__(self, cin: int, channels: tuple[int, ...]) -> None:
        super().__init__()
        self.stem = nn.Sequential(_conv_block(cin, channels[0]), _conv_block(channels[0], channels[0]))
        self.down = nn.ModuleList(
            nn.Sequential(_conv_block(a, b, stride=2), _conv_block(b, b))
            for a, b in itertools.pairwise(channels)
        )
        self.up = nn.ModuleList(
            nn.ConvTranspose3d(b, a, 2, stride=2) for a, b in itertools.pairwise(channels)
        )
        self.merge = nn.ModuleList(_conv_block(2 * a, a) for a in channels[:-1])

    def forward(self, volume: torch.Tensor) -> torch.Tensor:
        skips = [self.stem(volume)]
        for down in self.down:
            skips.append(down(skips[-1]))
        x = skips.pop()
        for up, merge in zip(reversed(self.up), reversed(self.merge), strict=True):
            x = merge(torch.cat([up(x), skips.pop()], dim=1))
        return x


class PointVoxelBackbone(nn.Module):
    """(B, N, 3) points and (B, N, 3) normals -> (B, N, feature_dim) features (channels last)."""

    def __init__(self, config: DetectorConfig) -> None:
        super().__init__()
        self.config = config
        self.unet = UNet3d(VOXEL_INPUT, config.unet_channels)
        self.point_mlp = PointwiseMLP((POINT_INPUT, *config.point_channels))
        self.fuse = PointwiseMLP((config.unet_channels[0] + config.point_channels[-1], config.feature_dim))

    def grid_frame(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(origin (B, 1, 3), extent (B, 1, 3)) of each cloud's grid: centred on its bounding box."""
        centre = (points.amax(dim=1, keepdim=True) + points.amin(dim=1, keepdim=True)) / 2.0
        extent = (torch.tensor(self.config.grid_shape).to(points) - 1.0) * self.config.voxel_m
        return centre - extent / 2.0, extent.expand_as(centre)

    def voxelise(self, points: torch.Tensor, normals: torch.Tensor, origin: torch.Tensor) -> torch.Tensor:
        """(B, 4, X, Y, Z): occupancy and mean normal of the points nearest each node."""
        b, _n, _ = points.shape
        sx, sy, sz = self.config.grid_shape
        ijk = torch.round((points - origin) / self.config.voxel_m).long()
        inside = ((ijk >= 0) & (ijk < torch.tensor(self.config.grid_shape, device=ijk.device))).all(dim=-1)
        flat = (ijk[..., 0] * sy + ijk[..., 1]) * sz + ijk[..., 2]
        flat = torch.where(inside, flat, torch.zeros_like(flat))
        values = torch.cat([torch.ones_like(points[..., :1]), normals], dim=-1) * inside[..., None]
        volume = points.new_zeros(b, sx * sy * sz, VOXEL_INPUT)
        volume.scatter_add_(1, flat[..., None].expand(-1, -1, VOXEL_INPUT), values)
        count = volume[..., :1]
        mean = torch.cat([count.clamp(max=1.0), volume[..., 1:] / count.clamp(min=1.0)], dim=-1)
        return mean.transpose(1, 2).reshape(b, VOXEL_INPUT, sx, sy, sz)

    def forward(self, points: torch.Tensor, normals: torch.Tensor) -> torch.Tensor:
        origin, extent = self.grid_frame(points)
        voxel = self.unet(self.voxelise(points, normals, origin))
        devoxelised = sample_grid(voxel, normalised_coordinates(points, origin, extent))
        centred = points - (origin + extent / 2.0)
        point = self.point_mlp(torch.cat([centred, normals], dim=-1))  # (B, N, C_p)
        return self.fuse(torch.cat([devoxelised.transpose(1, 2), point], dim=-1))
