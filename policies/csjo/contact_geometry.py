"""Every distance a refinement step needs, from one product of the object points with the grasp.

A step needs, for each object point p, its distance delta to the nearer contact and its distance
delta sin phi to the closing line (the contact maps), and for the grasp point and both contacts
their distance to the nearest object point (the centre and contact-distance terms). Forming each
difference p - q as a (G, N, 3) tensor costs a pass per difference, forward and backward; here one
batched product gives every p . q, and |p - q|^2 = |p|^2 - 2 p . q + |q|^2 with |p|^2 computed once
per refinement. The points are centred on their crop's centroid first, so the expansion loses no
more than about 1e-9 m^2 to float32 rounding (|p| is centimetres, not the table's metre), and every
square root has a floor of `DISTANCE_FLOOR_M` (0.05 mm) so a point that rounds onto a contact gives
a bounded gradient.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

# The square roots' floor: far below the maps' millimetre scale, far above the expansion's rounding.
DISTANCE_FLOOR_M = 5e-5


@dataclass(frozen=True)
class CentredPoints:
    """Object points (G, N, 3) less their `origin` (G, 1, 3), their squared norms (G, N) and
    `valid` (G, N) or None where all are valid."""

    points: torch.Tensor
    origin: torch.Tensor
    squared: torch.Tensor
    valid: torch.Tensor | None

    @classmethod
    def of(cls, points: torch.Tensor, origin: torch.Tensor, valid: torch.Tensor) -> CentredPoints:
        centred = points - origin
        return cls(centred, origin, centred.square().sum(-1), None if bool(valid.all()) else valid)


@dataclass(frozen=True)
class ContactGeometry:
    """delta (G, N) and delta sin phi (G, N) per object point; the distance (G, 3) from the grasp
    point, the left and the right contact to the nearest valid object point."""

    delta: torch.Tensor
    projected: torch.Tensor
    nearest: torch.Tensor


def _root(squared: torch.Tensor) -> torch.Tensor:
    return torch.sqrt(squared.clamp_min(0.0) + DISTANCE_FLOOR_M**2)


def contact_geometry(
    cloud: CentredPoints, translation: torch.Tensor, left: torch.Tensor, right: torch.Tensor,
    closing: torch.Tensor,
) -> ContactGeometry:  # fmt: skip
    """The distances of grasps with grasp point t (G, 3), contacts (G, 3) and unit closing axis
    (G, 3), all in the world frame, differentiable in each."""
    queries = torch.stack([left, right, translation], dim=2) - cloud.origin.transpose(1, 2)  # (G, 3, 3)
    dots = torch.bmm(cloud.points, torch.cat([queries, closing[:, :, None]], dim=2))  # (G, N, 4)
    squared = cloud.squared[..., None] - 2.0 * dots[..., :3] + queries.square().sum(1)[:, None]
    to_left_sq = squared[..., 0]
    along = dots[..., 3] - (queries[:, :, 0] * closing).sum(-1)[:, None]  # (p - left) . axis
    delta = _root(torch.minimum(to_left_sq, squared[..., 1]))
    projected = _root(to_left_sq - along.square())
    if cloud.valid is not None:
        squared = squared.masked_fill(~cloud.valid[..., None], torch.inf)
    nearest = _root(squared.amin(dim=1))  # (G, 3): left, right, grasp point
    return ContactGeometry(delta, projected, nearest[:, [2, 0, 1]])
