"""Grasp wireframes are the gripper's own boxes; candidate colours run red to green by score."""

from __future__ import annotations

import numpy as np

from harness.viz.wireframes import gripper_wireframe, score_colour
from policies.grasp import Grasp
from policies.gripper import ROBOTIQ_2F85

TOP_DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])


def test_a_wireframe_outlines_both_fingers_and_the_palm_at_the_grasp() -> None:
    grasp = Grasp(np.array([0.5, 0.0, 0.1]), TOP_DOWN, 0.04, 0.02, 1.0)
    strips = gripper_wireframe(grasp, ROBOTIQ_2F85)
    assert len(strips) == 3 * 4  # per box: one loop through both faces and three connecting edges
    corners = np.concatenate(
        [box.corners() for box in (*ROBOTIQ_2F85.finger_boxes(grasp), ROBOTIQ_2F85.palm_box(grasp))]
    )
    points = np.concatenate(strips)
    assert all(np.min(np.linalg.norm(corners - p, axis=1)) < 1e-12 for p in points)
    fingers = ROBOTIQ_2F85.finger_boxes(grasp)
    gap = abs(fingers[0].centre_m[1] - fingers[1].centre_m[1])
    assert gap > grasp.width_m  # the fingers sit outside the jaw opening


def test_scores_colour_from_red_to_green() -> None:
    assert score_colour(0.0, 0.0, 1.0) == (255, 0, 40)
    assert score_colour(1.0, 0.0, 1.0) == (0, 255, 40)
    assert score_colour(0.3, 0.3, 0.3) == (127, 127, 40)  # one candidate: the middle
