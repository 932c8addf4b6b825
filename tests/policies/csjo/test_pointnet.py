"""PointNet++ grouping and interpolation against what their definitions say."""

from __future__ import annotations

import torch

from policies.csjo.pointnet import FeaturePropagation, SetAbstraction, ball_group


def test_ball_group_takes_the_first_valid_points_in_radius_and_pads_with_the_first() -> None:
    points = torch.tensor([[[0.0, 0, 0], [0.5, 0, 0], [0.01, 0, 0], [0.02, 0, 0], [0.015, 0, 0]]])
    valid = torch.tensor([[True, True, True, False, True]])
    index = ball_group(torch.zeros(1, 1, 3), points, valid, radius_m=0.03, nsample=5)
    assert index.tolist() == [[[0, 2, 4, 0, 0]]]
    far = ball_group(torch.full((1, 1, 3), 9.0), points, valid, radius_m=0.03, nsample=2)
    assert far.tolist() == [[[0, 0]]]


def test_feature_propagation_carries_a_known_points_feature_to_itself() -> None:
    fp = FeaturePropagation((2, 2)).eval()
    known = torch.tensor([[[0.0, 0, 0], [1.0, 0, 0], [0.0, 1, 0]]])
    features = torch.tensor([[[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]]])
    ((linear, norm),) = fp.mlp.layers()
    assert norm.running_var is not None
    with torch.no_grad():
        linear.weight.copy_(torch.eye(2))
        norm.running_var.fill_(1.0 - norm.eps)
        out = fp(known, known, torch.ones(1, 3, dtype=torch.bool), features, None)
    torch.testing.assert_close(out, features, atol=1e-5, rtol=0)


def test_set_abstraction_shapes_and_invalid_points_never_become_centroids() -> None:
    torch.manual_seed(0)
    sa = SetAbstraction(8, 0.2, 4, (3, 16, 32))
    xyz = torch.rand(2, 50, 3)
    valid = torch.ones(2, 50, dtype=torch.bool)
    valid[1, 20:] = False
    centroids, centroid_valid, features = sa(xyz, valid, None)
    assert centroids.shape == (2, 8, 3) and features.shape == (2, 8, 32) and centroid_valid.all()
    inside = (centroids[1, :, None, :] == xyz[1, :20][None]).all(-1).any(-1)
    assert inside.all()
