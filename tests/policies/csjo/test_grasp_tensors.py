"""GraspTensors' copies and row writes, and the angle code's round trip."""

from __future__ import annotations

import math

import torch

from policies.csjo.grasp_tensors import GraspTensors, angle_code, angle_from_code


def _grasps(g: int, start: float) -> GraspTensors:
    values = torch.arange(g, dtype=torch.float32) + start
    return GraspTensors(
        translation=values[:, None].repeat(1, 3),
        approach=values[:, None].repeat(1, 3),
        angle=values.clone(),
        width=values.clone(),
        depth=values.clone(),
        score=values.clone(),
    )


def test_the_angle_code_starts_at_the_grasps_angle_without_the_authors_tanh_shift() -> None:
    angle = torch.tensor([0.0, 0.1, math.pi / 6, math.pi / 2, 3.0])
    torch.testing.assert_close(angle_from_code(angle_code(angle)), angle)


def test_an_angle_and_the_same_angle_plus_pi_share_a_code() -> None:
    angle = torch.tensor([0.3, 1.2])
    torch.testing.assert_close(angle_code(angle + math.pi), angle_code(angle), atol=1e-6, rtol=0)
    assert bool((angle_from_code(angle_code(angle + math.pi)) < math.pi).all())


def test_an_unnormalised_code_gives_the_same_angle() -> None:
    angle = torch.tensor([0.4, 2.5])
    torch.testing.assert_close(angle_from_code(3.0 * angle_code(angle)), angle)


def test_map_copies_every_field_and_put_writes_only_the_given_rows() -> None:
    grasps = _grasps(4, 0.0)
    copy = grasps.map(torch.clone)
    copy.put(torch.tensor([1, 3]), _grasps(2, 10.0))
    assert copy.width.tolist() == [0.0, 10.0, 2.0, 11.0]
    assert copy.translation[:, 0].tolist() == [0.0, 10.0, 2.0, 11.0]
    assert grasps.width.tolist() == [0.0, 1.0, 2.0, 3.0]  # the original is untouched
    subset = grasps.map(lambda t: t[torch.tensor([2])])
    assert subset.score.tolist() == [2.0] and subset.approach.shape == (1, 3)
