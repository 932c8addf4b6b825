"""Trilinear sampling of a dense grid at world points: one place for grid_sample's axis order.

A grid stored as (..., X, Y, Z) with node (i, j, k) at origin + (i, j, k) * step is sampled with
`torch.nn.functional.grid_sample(align_corners=True)`, which indexes the last volume axis with the
first grid coordinate: the normalised (x, y, z) must be passed as (z, y, x). The detector's
devoxelisation and PCR's SDF both go through `sample_grid`; a test checks it against
`harness.assets.sdf.SdfGrid.query`.
"""

from __future__ import annotations

import torch


def normalised_coordinates(points: torch.Tensor, origin: torch.Tensor, extent: torch.Tensor) -> torch.Tensor:
    """(..., 3) points to [-1, 1] per axis: origin -> -1, origin + extent -> +1 (node centres)."""
    return 2.0 * (points - origin) / extent - 1.0


def sample_grid(volume: torch.Tensor, unit: torch.Tensor, padding_mode: str = "border") -> torch.Tensor:
    """Trilinear values of `volume` (B, C, X, Y, Z) at `unit` (B, N, 3) in [-1, 1] (x, y, z order).

    Returns (B, C, N). Differentiable in both the volume and the coordinates.
    """
    grid = unit.flip(-1)[:, :, None, None, :]  # (B, N, 1, 1, 3) as (z, y, x)
    values = torch.nn.functional.grid_sample(
        volume, grid, mode="bilinear", padding_mode=padding_mode, align_corners=True
    )
    return values[:, :, :, 0, 0]
