"""Seeds and their cylinders: farthest-point sampling and the authors' multi-scale cylinder crops.

A cylinder (method facts 3.2, `CloudCrop`) is centred on a seed, runs along its approach and holds
the points with local x in (hmin, hmax) and y^2 + z^2 < r^2; the first `nsample` of them in cloud
index order are kept, padded by repeating the first, centred and rotated into the gripper frame.
The cloud is in random order (the detector samples it so), so the first points in index order are
a uniform random subset, and they lie in a prefix of the cloud: scale i looks only at the first
N * min(1, factor * (r0 / r_i)^2) points, where a wide cylinder still finds enough of them. The
`candidates` nearest points of that prefix are tested against the cylinder; where the ball around
the cylinder holds no more than that (the prefixes are sized so), this is exactly the authors' rule.
"""

from __future__ import annotations

import math

import numpy as np
import torch


def farthest_point_sample(
    points: torch.Tensor, valid: torch.Tensor, count: int, pool: int | None = None
) -> torch.Tensor:
    """(B, count) indices into (B, N, 3) `points`, spread by farthest-point sampling over the `valid`
    (B, N) rows, starting at the first valid row. Rows with fewer valid points than `count` repeat
    their samples cyclically; a row with none samples from all its points. With `pool`, only the
    first `pool` valid rows in index order take part (in a randomly ordered cloud, a uniform subset
    of them: FPS of 4096 spreads 1024 seeds as well as FPS of all, at a fraction of the cost)."""
    b, n, _ = points.shape
    valid = valid | ~valid.any(dim=1, keepdim=True)
    members, exists = _first_k(valid, pool or n)  # (B, P)
    candidates = torch.gather(points, 1, members[..., None].expand(-1, -1, 3)).detach().cpu().numpy()
    counts = exists.sum(dim=1).cpu().numpy()
    chosen = np.stack([_fps(candidates[i, : counts[i]], count) for i in range(b)])
    return torch.gather(members, 1, torch.from_numpy(chosen).to(members.device))


def _fps(points: np.ndarray, count: int) -> np.ndarray:
    """(count,) FPS indices into (P, 3) points from row 0, repeating cyclically past P. In numpy:
    a loop of small steps costs several times less than in torch on CPU."""
    chosen = np.empty(min(count, len(points)), dtype=np.int64)
    distance = np.full(len(points), np.inf, dtype=points.dtype)
    current = 0
    for i in range(len(chosen)):
        chosen[i] = current
        diff = points - points[current]
        np.minimum(distance, np.einsum("ij,ij->i", diff, diff), out=distance)
        current = int(distance.argmax())
    return chosen[np.arange(count) % len(chosen)]


def _first_k(mask: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Indices of the first k True entries of (..., L) `mask` in order, and which of them exist."""
    length = mask.shape[-1]
    order = torch.arange(length, device=mask.device).expand_as(mask)
    key = torch.where(mask, order, order + length)
    top, index = torch.topk(key, min(k, length), dim=-1, largest=False, sorted=True)
    return index, top < length


def cylinder_crop(
    points: torch.Tensor,
    seeds: torch.Tensor,
    rotations: torch.Tensor,
    sq_distance: torch.Tensor,
    radius_m: float,
    hmin_m: float,
    hmax_m: float,
    samples: int,
    candidates: int,
    prefix: int,
) -> torch.Tensor:
    """(B, M, samples, 3) gripper-frame coordinates of each seed's cylinder points.

    Args:
        points (B, N, 3) in random order; seeds (B, M, 3); rotations (B, M, 3, 3) grasp frame ->
        world (columns approach, closing, height); sq_distance (B, M, N) squared seed-point
        distances (shared by the scales); prefix: how many leading points to search.
    """
    cloud = points[:, :prefix]
    ball = radius_m**2 + max(hmin_m**2, hmax_m**2)
    near, index = torch.topk(sq_distance[:, :, :prefix], min(candidates, prefix), dim=-1, largest=False)
    found = near < ball  # (B, M, K): the nearest candidates, those in the ball
    b, m, k = index.shape
    gathered = torch.gather(cloud, 1, index.reshape(b, m * k, 1).expand(-1, -1, 3)).reshape(b, m, k, 3)
    local = (gathered - seeds[:, :, None, :]) @ rotations  # (p - c) R = (R^T (p - c))^T
    inside = found & (local[..., 0] > hmin_m) & (local[..., 0] < hmax_m)
    inside &= local[..., 1].square() + local[..., 2].square() < radius_m**2
    # The first `samples` inside points in cloud index order (not nearest first).
    key = torch.where(inside, index, index + prefix)
    first, slot = torch.topk(key, min(samples, k), dim=-1, largest=False, sorted=True)
    exists = first < prefix
    slot = torch.where(exists, slot, slot[..., :1])
    crop = torch.gather(local, 2, slot[..., None].expand(-1, -1, -1, 3))
    empty = ~exists[..., :1]  # a seed with no point in its cylinder gets zeros
    crop = torch.where(empty[..., None], torch.zeros_like(crop), crop)
    if crop.shape[2] < samples:
        crop = torch.cat([crop, crop[:, :, :1].expand(-1, -1, samples - crop.shape[2], -1)], dim=2)
    return crop


def crop_prefixes(n_points: int, radii_m: tuple[float, ...], factor: float) -> list[int]:
    """The leading point count each scale searches (the smallest radius searches them all)."""
    r0 = radii_m[0]
    return [min(n_points, max(1, math.ceil(n_points * factor * (r0 / r) ** 2))) for r in radii_m]
