"""The torch rotation builder is GraspNet's convention, the same as `Grasp.from_approach`."""

from __future__ import annotations

import numpy as np
import torch

from policies.grasp import Grasp
from policies.learned.rotation import approach_angle_to_matrix


def test_matches_grasp_from_approach_including_the_vertical_fallback() -> None:
    rng = np.random.default_rng(0)
    approaches = np.vstack([rng.normal(size=(20, 3)), [[0.0, 0.0, -1.0], [0.0, 0.0, 2.0]]])
    angles = rng.uniform(-np.pi, np.pi, size=len(approaches))
    got = approach_angle_to_matrix(torch.from_numpy(approaches), torch.from_numpy(angles)).numpy()
    for a, angle, rotation in zip(approaches, angles, got, strict=True):
        expected = Grasp.from_approach(a, float(angle), np.zeros(3), 0.05, 0.02).rotation
        np.testing.assert_allclose(rotation, expected, atol=1e-12)


def test_gradients_reach_approach_and_angle() -> None:
    approach = torch.tensor([[0.3, -0.2, -0.9]], requires_grad=True)
    angle = torch.tensor([0.4], requires_grad=True)
    approach_angle_to_matrix(approach, angle)[..., 1].sum().backward()
    assert approach.grad is not None and angle.grad is not None
    assert approach.grad.abs().sum() > 0 and angle.grad.abs().sum() > 0
