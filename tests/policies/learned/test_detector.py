"""The detector on a tiny config: output shapes, seeds on graspable points, decoded grasps valid."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tiny_models import TINY_DETECTOR  # pyright: ignore[reportMissingImports]

from policies.learned.config import DetectorConfig
from policies.learned.decode import decode, ranked_grasps
from policies.learned.detector import GraspDetector

TINY = TINY_DETECTOR


def _cloud(batch: int = 2, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    points = torch.rand(batch, TINY.n_points, 3, generator=g) * torch.tensor([0.3, 0.3, 0.1])
    normals = torch.nn.functional.normalize(torch.randn(batch, TINY.n_points, 3, generator=g), dim=-1)
    return points, normals


def test_output_shapes_and_ranges() -> None:
    torch.manual_seed(0)
    net = GraspDetector(TINY).eval()
    points, normals = _cloud()
    with torch.no_grad():
        out = net(points, normals)
    b, n, m, d = 2, TINY.n_points, TINY.n_seeds, len(TINY.depths_m)
    assert out.objectness.shape == (b, 2, n) and out.graspness.shape == (b, n)
    assert out.seed_index.shape == (b, m) and out.seed_xyz.shape == (b, m, 3) and out.view.shape == (b, m, 3)
    for name in ("score", "sin2", "cos2", "width", "angle"):
        assert getattr(out, name).shape == (b, m, d), name
    assert torch.all((out.width >= 0) & (out.width <= 0.1))
    assert torch.all((out.angle >= 0) & (out.angle < torch.pi))
    torch.testing.assert_close(
        out.seed_xyz, torch.gather(points, 1, out.seed_index[..., None].expand(-1, -1, 3))
    )


def test_seeds_are_graspable_object_points_when_there_are_enough() -> None:
    net = GraspDetector(TINY)
    points, _ = _cloud(batch=1)
    objectness = torch.zeros(1, 2, TINY.n_points)
    objectness[0, 1, :500] = 1.0  # the first 500 points are objects
    graspness = torch.zeros(1, TINY.n_points)
    graspness[0, 100:400] = 0.5  # of which 300 are graspable
    seeds = net.seeds(points, objectness, graspness)[0]
    assert torch.all((seeds >= 100) & (seeds < 400)) and len(set(seeds.tolist())) == TINY.n_seeds


def test_training_crops_follow_the_given_views_and_gradients_reach_the_heads() -> None:
    torch.manual_seed(0)
    net = GraspDetector(TINY).train()
    points, normals = _cloud()
    views = torch.nn.functional.normalize(torch.randn(2, TINY.n_seeds, 3), dim=-1)
    out = net(points, normals, crop_views=views)
    torch.testing.assert_close(out.crop_rotation[..., 0], -views)
    (out.score.sum() + out.width.sum() + out.view.sum() + out.graspness.sum()).backward()
    for name in ("operation", "approach", "graspable", "backbone", "crops"):
        grads = [p.grad for p in getattr(net, name).parameters()]
        assert all(g is not None for g in grads) and any(g.abs().sum() > 0 for g in grads if g is not None), (
            name
        )


def test_decoded_grasps_are_valid_ranked_and_deterministic() -> None:
    torch.manual_seed(0)
    net = GraspDetector(TINY).eval()
    points, normals = _cloud()
    with torch.no_grad():
        first = decode(net(points, normals), TINY)
        again = decode(net(points, normals), TINY)
    assert len(first) == 2
    grasps = ranked_grasps(first[0], TINY, top_k=10)
    assert 0 < len(grasps) <= 10
    scores = [g.score for g in grasps]
    assert scores == sorted(scores, reverse=True)
    assert all(g.depth_m in TINY.depths_m for g in grasps)
    np.testing.assert_array_equal(first[1].translation, again[1].translation)
    np.testing.assert_array_equal(first[1].score, again[1].score)


def test_config_round_trips_and_rejects_bad_shapes() -> None:
    assert DetectorConfig.from_json(TINY.to_json()) == TINY
    with pytest.raises(ValueError, match="divisible"):
        DetectorConfig(grid_shape=(64, 64, 41))
    with pytest.raises(ValueError, match="unknown detector config fields"):
        DetectorConfig.from_json({"n_point": 3})
