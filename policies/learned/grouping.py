"""Seeds and their cylinders: farthest-point sampling and the authors' multi-scale cylinder crops.

A cylinder (method facts 3.2, `CloudCrop`) is centred on a seed, runs along its approach and holds
the points with local x in (hmin, hmax) and y^2 + z^2 < r^2; the first `nsample` of them in cloud
index order are kept, padded by repeating the first, centred and rotated into the gripper frame.
The cloud is in random order (the detector samples it so), so the first points in index order are
a uniform random subset, and they lie in a prefix of the cloud: scale i looks only at the first
N * min(1, factor * (r0 / r_i)^2) points, where a wide cylinder still finds enough of them. Within
its prefix the rule is the authors' exactly: every point of the ball around the cylinder is tested.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from policies.cloud import farthest_point_indices

# The ball prefilter is widened by this factor, so rounding in the squared distances can never drop
# a point that the exact cylinder test (in the gripper frame) would keep.
_BALL_MARGIN = 1.01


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
    chosen = np.stack([farthest_point_indices(candidates[i, : counts[i]], count) for i in range(b)])
    return torch.gather(members, 1, torch.from_numpy(chosen).to(members.device))


def _first_k(mask: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Indices of the first k True entries of (..., L) `mask` in order, and which of them exist."""
    length = mask.shape[-1]
    order = torch.arange(length, device=mask.device).expand_as(mask)
    key = torch.where(mask, order, order + length)
    top, index = torch.topk(key, min(k, length), dim=-1, largest=False, sorted=True)
    return index, top < length


def squared_distances(seeds: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
    """(B, M, P) squared distances between seeds (B, M, 3) and points (B, P, 3): |s|^2 + |p|^2 -
    2 s.p as one batched product of augmented (B, M, 5) and (B, 5, P) matrices. Accurate to float32
    rounding of the coordinates' magnitude: callers pass coordinates centred near the cloud."""
    s_aug = torch.cat(
        [-2.0 * seeds, seeds.square().sum(-1, keepdim=True), torch.ones_like(seeds[..., :1])], -1
    )
    p_aug = torch.cat([points, torch.ones_like(points[..., :1]), points.square().sum(-1, keepdim=True)], -1)
    return s_aug @ p_aug.transpose(1, 2)


def cylinder_ball_sq(radius_m: float, hmin_m: float, hmax_m: float) -> float:
    """Squared radius of a ball around the seed that holds its cylinder, widened by the margin."""
    return (radius_m**2 + max(hmin_m**2, hmax_m**2)) * _BALL_MARGIN


def ball_neighbours(
    seeds: torch.Tensor, points: torch.Tensor, balls_sq: list[float], prefixes: list[int], tile: int = 2048
) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """Per ball i: (row, column), the (seed row b * M + m, point index < prefixes[i]) pairs with
    squared distance under balls_sq[i], ordered by row then column. Seeds (B, M, 3), points
    (B, N, 3). The distances are computed once per tile of points for all balls, so each block
    stays in cache (1.3 to 1.5x faster here than one (B, M, N) matrix)."""
    centre = points.mean(dim=1, keepdim=True)
    seeds, points = seeds - centre, points - centre
    found: list[list[tuple[torch.Tensor, torch.Tensor]]] = [[] for _ in balls_sq]
    for start in range(0, max(prefixes), tile):
        block = squared_distances(seeds, points[:, start : start + tile])  # (B, M, T)
        for i, (ball, prefix) in enumerate(zip(balls_sq, prefixes, strict=True)):
            width = min(block.shape[2], prefix - start)
            if width <= 0:
                continue
            flat = torch.flatten(block[:, :, :width] < ball).nonzero()[:, 0]
            found[i].append((flat // width, flat % width + start))
    pairs = []
    for parts in found:
        row, column = torch.cat([p[0] for p in parts]), torch.cat([p[1] for p in parts])
        order = torch.sort(row, stable=True).indices  # tiles come in column order: stable keeps it
        pairs.append((row[order], column[order]))
    return pairs


def cylinder_members(
    points: torch.Tensor,
    seeds: torch.Tensor,
    rotations: torch.Tensor,
    pairs: tuple[torch.Tensor, torch.Tensor],
    radius_m: float,
    hmin_m: float,
    hmax_m: float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """(row (E,), centred (E, 3)): the candidate pairs inside the cylinder, by row then column, and
    each point minus its seed (world axes). Arguments as `cylinder_crop`."""
    b, m, _ = seeds.shape
    n = points.shape[1]
    row, column = pairs
    centred = points.reshape(b * n, 3).index_select(0, (row // m) * n + column)
    centred = centred - seeds.reshape(b * m, 3).index_select(0, row)
    axial = (centred * rotations[..., 0].reshape(b * m, 3).index_select(0, row)).sum(-1)
    radial_sq = centred.square().sum(-1) - axial.square()
    inside = torch.nonzero((axial > hmin_m) & (axial < hmax_m) & (radial_sq < radius_m**2))[:, 0]
    return row[inside], centred[inside]


def cylinder_crop(
    points: torch.Tensor,
    seeds: torch.Tensor,
    rotations: torch.Tensor,
    pairs: tuple[torch.Tensor, torch.Tensor],
    radius_m: float,
    hmin_m: float,
    hmax_m: float,
    samples: int,
) -> torch.Tensor:
    """(B, M, samples, 3) gripper-frame coordinates of each seed's cylinder points.

    Args:
        points (B, N, 3) in random order; seeds (B, M, 3); rotations (B, M, 3, 3) grasp frame ->
        world (columns approach, closing, height); pairs: the candidate (row, column) pairs of a
        ball that holds the cylinder, by row then column (`ball_neighbours`).
    """
    b, m, _ = seeds.shape
    row, centred = cylinder_members(points, seeds, rotations, pairs, radius_m, hmin_m, hmax_m)
    count = torch.bincount(row, minlength=b * m)
    rank = torch.arange(len(row), device=row.device) - (torch.cumsum(count, 0) - count)[row]
    first = torch.nonzero(rank < samples)[:, 0]
    crop = centred.new_zeros(b * m, samples, 3)
    crop[row[first], rank[first]] = centred[first]
    # Pad by repeating the first point; a seed with no point in its cylinder keeps zeros.
    pad = torch.arange(samples, device=crop.device)[None, :] >= count[:, None]
    crop = torch.where(pad[..., None], crop[:, :1], crop)
    crop = torch.bmm(crop, rotations.reshape(b * m, 3, 3))  # rows (p - c)^T R: the gripper frame
    return crop.reshape(b, m, samples, 3)


def crop_prefixes(n_points: int, radii_m: tuple[float, ...], factor: float) -> list[int]:
    """The leading point count each scale searches (the smallest radius searches them all)."""
    r0 = radii_m[0]
    return [min(n_points, max(1, math.ceil(n_points * factor * (r0 / r) ** 2))) for r in radii_m]
