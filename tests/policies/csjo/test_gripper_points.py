"""Gripper surface points: on the GripperSpec's boxes, uniform by area, posed as the grasp."""

from __future__ import annotations

import numpy as np
import torch

from policies.csjo.gripper_points import gripper_points, pose_points, surface_draws
from policies.gripper import ROBOTIQ_2F85

WIDTH_M, DEPTH_M = 0.05, 0.02


def _boxes() -> list[tuple[np.ndarray, np.ndarray]]:
    centres_halves = ROBOTIQ_2F85.grasp_boxes(
        np.zeros((1, 3)), np.eye(3)[None], np.array([WIDTH_M]), np.array([DEPTH_M])
    )
    return [(c[0], h[0]) for c, h in centres_halves]


def test_points_lie_on_the_box_surfaces_and_fill_them_by_area() -> None:
    points = gripper_points(
        np.array([WIDTH_M]), np.array([DEPTH_M]), np.random.default_rng(0).random((1, 20000, 4))
    )
    assert points.shape == (1, 20000, 3)
    on_box = []
    for centre, half in _boxes():
        local = np.abs(points[0] - centre)
        inside = (local <= half + 1e-9).all(axis=1)
        on_face = (np.abs(local - half) < 1e-9).any(axis=1)
        on_box.append(inside & on_face)
    assert np.logical_or.reduce(on_box).all()
    areas = [2 * (h[0] * h[1] + h[1] * h[2] + h[0] * h[2]) * 4 for _, h in _boxes()]
    shares = [float(m.mean()) for m in on_box]
    np.testing.assert_allclose(shares, np.array(areas) / sum(areas), atol=0.01)
    # The fingers' inner faces sit at -+ width / 2.
    assert np.isclose(np.abs(points[0, :, 1]), WIDTH_M / 2).sum() > 100


def test_each_grasp_draws_from_its_own_stream() -> None:
    draws = surface_draws([np.random.default_rng(1), np.random.default_rng(2)])
    alone = surface_draws([np.random.default_rng(2)])
    np.testing.assert_array_equal(draws[1], alone[0])
    widths, depths = np.array([0.03, 0.07]), np.array([0.01, 0.04])
    both = gripper_points(widths, depths, draws)
    np.testing.assert_array_equal(both[1], gripper_points(widths[1:], depths[1:], alone)[0])


def test_pose_points_is_t_plus_r_p() -> None:
    rng = np.random.default_rng(3)
    points = torch.from_numpy(rng.normal(size=(2, 5, 3)))
    rotation = torch.from_numpy(np.linalg.qr(rng.normal(size=(2, 3, 3)))[0])
    translation = torch.from_numpy(rng.normal(size=(2, 3)))
    expected = np.einsum("gij,gpj->gpi", rotation.numpy(), points.numpy()) + translation.numpy()[:, None]
    np.testing.assert_allclose(pose_points(points, translation, rotation).numpy(), expected, atol=1e-12)
