"""Grasps drawn as the gripper they command: the 2F-85's finger and palm boxes as line strips.

The boxes are `GripperSpec`'s (the ones collision checks use), so a wireframe shows exactly the
volume a policy's grasp claims; candidates are coloured by score across those shown.
"""

from __future__ import annotations

import numpy as np

from policies.grasp import Grasp
from policies.gripper import GripperSpec


def gripper_wireframe(grasp: Grasp, gripper: GripperSpec) -> list[np.ndarray]:
    """Line strips (each (k, 3)) outlining the fingers and the palm of `grasp` in the world."""
    strips = []
    for box in (*gripper.finger_boxes(grasp), gripper.palm_box(grasp)):
        c = box.corners()  # (8, 3)
        order = [0, 1, 3, 2, 0, 4, 5, 7, 6, 4]
        strips.append(c[order])
        strips.extend(c[[a, b]] for a, b in ((1, 5), (3, 7), (2, 6)))
    return strips


def score_colour(score: float, low: float, high: float) -> tuple[int, int, int]:
    """Red (worst) to green (best) across the shown candidates."""
    t = 0.5 if high <= low else (score - low) / (high - low)
    return int(255 * (1 - t)), int(255 * t), 40
