"""The robot's recording meshes: every arm link and both pads, small, in their body frames."""

from __future__ import annotations

import mujoco
import numpy as np

from harness.scene.spec import DEFAULT_CELL
from harness.scene.table import arm_config
from harness.sim.robot import add_arm
from harness.viz.robot_meshes import body_meshes, robot_bodies


def test_the_arm_and_gripper_have_decimated_visual_meshes_on_their_bodies() -> None:
    spec = mujoco.MjSpec()
    add_arm(spec, arm_config(DEFAULT_CELL))
    model = spec.compile()
    meshes = body_meshes(model)
    entities = {m.entity for m in meshes}
    for link in (
        "shoulder_link",
        "upper_arm_link",
        "forearm_link",
        "wrist_1_link",
        "wrist_2_link",
        "wrist_3_link",
    ):
        assert f"ur10e_{link}" in entities
    assert {"ur10e_gripper_left_pad", "ur10e_gripper_right_pad"} <= entities
    assert all("/" not in e for e in entities)  # flat: body poses are logged in the world frame
    assert {m.body for m in meshes} <= set(robot_bodies(model))
    assert sum(len(m.faces) for m in meshes) < 60_000  # of about 200,000 visual triangles
    for m in meshes:
        assert m.faces.max() < len(m.vertices) and np.isfinite(m.vertices).all()
        assert np.abs(m.vertices).max() < 0.75  # in the body frame (the upper arm is 61 cm), not the world
