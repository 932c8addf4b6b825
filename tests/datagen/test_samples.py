"""Learning samples: template angles moved into the world, and a scene's blocking applied."""

from __future__ import annotations

import numpy as np

from harness.datagen.samples import scene_mu, template_roll
from harness.labels.object_labels import ObjectLabels
from harness.labels.views import fibonacci_views, grasp_rotations, label_angles
from policies.grasp import Grasp


def test_the_roll_carries_each_object_frame_grasp_to_the_same_world_grasp() -> None:
    views = fibonacci_views(40)
    angles = label_angles()
    rotation = Grasp.from_approach([0.3, -0.4, 0.8], 1.1, np.zeros(3), 0.0, 0.0).rotation
    roll = template_roll(views, rotation)
    object_frame = grasp_rotations(-views, angles)  # (V, A, 3, 3)
    for v in range(len(views)):
        world = grasp_rotations(-views[v : v + 1] @ rotation.T, angles + roll[v])[0]
        np.testing.assert_allclose(world, rotation @ object_frame[v], atol=1e-9)


def test_blocked_labels_are_zeroed_and_the_rest_kept() -> None:
    mu = np.zeros((2, 3, 2, 1), np.uint8)
    mu.reshape(-1)[[1, 4, 5, 9]] = [1, 3, 7, 10]
    labels = ObjectLabels(np.zeros((2, 3), np.float32), mu, np.zeros(mu.shape, np.float16),
                          np.zeros((3, 3)), np.zeros(2), np.zeros(1))  # fmt: skip
    blocked = np.packbits(np.array([False, True, False, True]))  # the 2nd and 4th valid labels
    out = scene_mu(labels, blocked).reshape(-1)
    assert out[[1, 4, 5, 9]].tolist() == [1, 0, 7, 0] and labels.mu.reshape(-1)[4] == 3
