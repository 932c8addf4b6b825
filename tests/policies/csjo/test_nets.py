"""ContactNet and ScoreNet: shapes, the split forward, ScoreNet's invariances and gradients, and the
folded forms refinement runs."""

from __future__ import annotations

import pytest
import torch

from policies.csjo.contactnet import ContactNet, ContactNetConfig
from policies.csjo.scorenet import FoldedScoreNet, ScoreNet, ScoreNetConfig
from policies.learned.rotation import approach_angle_to_matrix

TINY_CONTACT = ContactNetConfig(sa1_points=16, sa1_samples=8, sa2_points=4, sa2_samples=4, feature_dim=8,
                                gripper_dim=8, head_dim=8)  # fmt: skip
TINY_SCORE = ScoreNetConfig(local_points=20, point_dims=(8, 16), gripper_dims=(8,), head_dim=8)


def _object(b: int, n: int) -> tuple[torch.Tensor, torch.Tensor]:
    torch.manual_seed(1)
    points = torch.rand(b, n, 3) * 0.08
    valid = torch.ones(b, n, dtype=torch.bool)
    valid[:, -5:] = False
    return points, valid


def test_contactnet_maps_per_object_point_and_its_split_forward_is_the_same() -> None:
    torch.manual_seed(0)
    net = ContactNet(TINY_CONTACT).eval()
    points, valid = _object(3, 40)
    gripper = torch.rand(3, 64, 3) * 0.1
    with torch.no_grad():
        d_hat, pd_hat = net(points, valid, gripper)
        again = net.maps(*net.encode_object(points, valid), gripper)
    assert d_hat.shape == pd_hat.shape == (3, 40)
    torch.testing.assert_close(again[0], d_hat)
    torch.testing.assert_close(again[1], pd_hat)


def test_contactnet_trains_every_parameter() -> None:
    torch.manual_seed(0)
    net = ContactNet(TINY_CONTACT).train()
    points, valid = _object(2, 40)
    d_hat, pd_hat = net(points, valid, torch.rand(2, 64, 3) * 0.1)
    (d_hat.square().mean() + pd_hat.square().mean()).backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in net.parameters())


def _grasp(b: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    torch.manual_seed(2)
    t = torch.rand(b, 3) * 0.08
    rotation = approach_angle_to_matrix(torch.randn(b, 3), torch.rand(b) * 3.0)
    return t, rotation, torch.full((b,), 0.04), torch.full((b,), 0.02)


def test_scorenet_is_blind_to_point_order_and_to_moving_object_and_grasp_together() -> None:
    torch.manual_seed(0)
    net = ScoreNet(TINY_SCORE).eval()
    points, valid = _object(2, 30)
    t, rotation, width, depth = _grasp(2)
    gripper = torch.rand(2, 64, 3) * 0.1
    with torch.no_grad():
        score = net(points, valid, t, rotation, width, depth, gripper)
        order = torch.randperm(30)
        shuffled = net(points[:, order], valid[:, order], t, rotation, width, depth, gripper)
        turn = approach_angle_to_matrix(torch.tensor([[0.3, -0.2, 0.9]]), torch.tensor([0.7]))[0]
        shift = torch.tensor([0.5, -0.2, 0.1])
        moved = net(
            points @ turn.T + shift, valid, t @ turn.T + shift, turn @ rotation, width, depth, gripper
        )
    assert score.shape == (2,)
    torch.testing.assert_close(shuffled, score)
    torch.testing.assert_close(moved, score, atol=1e-5, rtol=1e-4)


def test_scorenet_gradient_reaches_translation_rotation_and_width() -> None:
    torch.manual_seed(0)
    net = ScoreNet(TINY_SCORE).eval()
    points, valid = _object(2, 30)
    t, rotation, width, depth = (x.clone().requires_grad_(True) for x in _grasp(2))
    net(points, valid, t, rotation, width, depth, torch.rand(2, 64, 3) * 0.1).sum().backward()
    for value in (t, rotation, width):
        assert value.grad is not None and value.grad.abs().sum() > 0


def test_contactnet_projected_heads_match_the_plain_ones_in_eval() -> None:
    torch.manual_seed(0)
    net = ContactNet(TINY_CONTACT)
    points, valid = _object(2, 40)
    gripper = torch.rand(2, 64, 3) * 0.1
    net.train()
    net(points, valid, gripper)  # running statistics away from their initial values
    net.eval()
    with torch.no_grad():
        features, centre = net.encode_object(points, valid)
        plain = net.maps(features, centre, gripper)
        fast = net.maps_projected(net.project_object(features), centre, gripper)
    torch.testing.assert_close(fast[0], plain[0], atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(fast[1], plain[1], atol=1e-5, rtol=1e-4)


def _trained_score_net() -> ScoreNet:
    """A tiny ScoreNet whose BatchNorms hold running statistics away from their initial values."""
    torch.manual_seed(0)
    net = ScoreNet(TINY_SCORE).train()
    points, valid = _object(4, 30)
    for _ in range(3):
        net(points, valid, *_grasp(4), torch.rand(4, 64, 3) * 0.1)
    return net.eval()


def test_folded_scorenet_gives_the_module_scores_and_gradients() -> None:
    net = _trained_score_net()
    folded = FoldedScoreNet(net)
    points, valid = _object(2, 30)
    points[1, 10:20] = points[1, :10]  # duplicated points (a small object's crop) tie in the max-pool
    gripper = torch.rand(2, 64, 3) * 0.1
    results = []
    for score in (net, folded):
        t, rotation, width, depth = (x.clone().requires_grad_(True) for x in _grasp(2))
        value = score(points, valid, t, rotation, width, depth, gripper)
        value.sum().backward()
        results.append((value.detach(), *(x.grad for x in (t, rotation, width))))
    for ours, theirs in zip(*results, strict=True):
        torch.testing.assert_close(ours, theirs, atol=1e-5, rtol=1e-4)


def test_folded_scorenet_scores_an_all_invalid_crop_as_the_module_does() -> None:
    net = _trained_score_net()
    points, valid = _object(2, 30)
    valid[0] = False
    args = (points, valid, *_grasp(2), torch.rand(2, 64, 3) * 0.1)
    with torch.no_grad():
        torch.testing.assert_close(FoldedScoreNet(net)(*args), net(*args), atol=1e-5, rtol=1e-4)


def test_folded_scorenet_refuses_a_net_in_training_mode() -> None:
    with pytest.raises(ValueError, match="eval mode"):
        FoldedScoreNet(ScoreNet(TINY_SCORE).train())
