"""Seeds and cylinders: FPS over the valid points, and crops against a brute-force reference."""

from __future__ import annotations

import numpy as np
import torch

from policies.learned.grouping import (
    ball_neighbours,
    crop_prefixes,
    cylinder_ball_sq,
    cylinder_crop,
    farthest_point_sample,
    squared_distances,
)
from policies.learned.rotation import approach_angle_to_matrix


def test_fps_spreads_over_valid_points_only_and_repeats_when_short() -> None:
    square = torch.tensor([[x, y, 0.0] for x in range(5) for y in range(5)], dtype=torch.float64)[None]
    valid = torch.ones(1, 25, dtype=torch.bool)
    corners = {0, 4, 20, 24}
    assert set(farthest_point_sample(square, valid, 4)[0].tolist()) == corners
    valid[0, :5] = False  # the first row of the square is not graspable
    picked = farthest_point_sample(square, valid, 4)[0].tolist()
    assert picked[0] == 5 and all(valid[0, i] for i in picked)
    few = torch.zeros(1, 25, dtype=torch.bool)
    few[0, [3, 7]] = True
    assert farthest_point_sample(square, few, 5)[0].tolist() == [3, 7, 3, 7, 3]


def _reference(points: np.ndarray, seed: np.ndarray, rotation: np.ndarray, r: float, hmin: float, hmax: float,
               samples: int) -> np.ndarray:  # fmt: skip
    local = (points - seed) @ rotation
    inside = (local[:, 0] > hmin) & (local[:, 0] < hmax) & (local[:, 1] ** 2 + local[:, 2] ** 2 < r**2)
    rows = np.flatnonzero(inside)[:samples]
    if len(rows) == 0:
        return np.zeros((samples, 3))
    rows = np.concatenate([rows, np.full(samples - len(rows), rows[0])])
    return local[rows]


def test_cylinder_crop_keeps_the_first_points_in_index_order_padded_by_the_first() -> None:
    rng = np.random.default_rng(3)
    points = rng.uniform(-0.06, 0.06, size=(2, 3000, 3))
    seeds = points[:, :6] + rng.normal(scale=0.005, size=(2, 6, 3))
    seeds[0, 5] = [1.0, 1.0, 1.0]  # nothing near: all zeros
    seeds[1, 0] = points[1, 0] * 4.0  # near the edge: few points, padded
    rotation = approach_angle_to_matrix(
        torch.from_numpy(rng.normal(size=(2, 6, 3))), torch.zeros(2, 6, dtype=torch.float64)
    )
    pts, sds = torch.from_numpy(points), torch.from_numpy(seeds)
    sq = squared_distances(sds, pts)
    np.testing.assert_allclose(sq.numpy(), torch.cdist(sds, pts).square().numpy(), atol=1e-12)
    scales = ((3000, 0.02, 0.01), (700, 0.04, 0.03))
    balls = [cylinder_ball_sq(r, -0.02, hmax) for _, r, hmax in scales]
    pairs = ball_neighbours(sds, pts, balls, [prefix for prefix, _, _ in scales], tile=256)
    for (prefix, r, hmax), scale_pairs in zip(scales, pairs, strict=True):
        crop = cylinder_crop(pts, sds, rotation, scale_pairs, r, -0.02, hmax, 16)
        for b in range(2):
            for m in range(6):
                expected = _reference(
                    points[b, :prefix], seeds[b, m], rotation[b, m].numpy(), r, -0.02, hmax, 16
                )
                np.testing.assert_allclose(crop[b, m].numpy(), expected, atol=1e-12)


def test_wider_scales_search_shorter_prefixes() -> None:
    assert crop_prefixes(20_000, (0.02, 0.04, 0.06, 0.08), 2.0) == [20_000, 10_000, 4445, 2500]
