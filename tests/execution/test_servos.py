"""robot_contact reads the contacts as arrays and applies each rule as the phases need it."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from harness.execution.servos import ContactRule, contact_masks, robot_contact, subtree_geoms

# A table, an object resting on it and a robot block placed by `pos`.
_SCENE = """
<mujoco><worldbody>
  <geom name="table" type="plane" size="1 1 0.1"/>
  <body name="object" pos="0 0 0.05"><freejoint/><geom type="box" size="0.05 0.05 0.05"/></body>
  <body name="robot" pos="{pos}"><joint type="slide"/><geom type="box" size="0.02 0.02 0.02"/></body>
</worldbody></mujoco>
"""


def _contacts(robot_pos: str) -> tuple[mujoco.MjData, tuple[np.ndarray, np.ndarray]]:
    model = mujoco.MjModel.from_xml_string(_SCENE.format(pos=robot_pos))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    robot = subtree_geoms(model, model.body("robot").id)
    return data, contact_masks(model, robot, {model.body("object").id})


@pytest.mark.parametrize(
    ("robot_pos", "expected"),
    [
        ("0.5 0.5 0.5", {ContactRule.ANY: False, ContactRule.NOT_OBJECTS: False}),  # touching nothing
        ("0 0 0.115", {ContactRule.ANY: True, ContactRule.NOT_OBJECTS: False}),  # on the object
        ("0.5 0 0.015", {ContactRule.ANY: True, ContactRule.NOT_OBJECTS: True}),  # on the table
    ],
)
def test_each_rule_counts_the_contacts_it_forbids(robot_pos: str, expected: dict[ContactRule, bool]) -> None:
    data, masks = _contacts(robot_pos)
    assert data.ncon >= 1  # the object always rests on the table: not the robot's contact
    for rule, broken in expected.items():
        assert robot_contact(data, *masks, rule) is broken
    assert robot_contact(data, *masks, ContactRule.NONE) is False
