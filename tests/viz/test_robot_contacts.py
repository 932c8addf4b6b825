"""Contacts touching the robot carry the normal force that holds a resting body up."""

from __future__ import annotations

import mujoco
import numpy as np

from harness.viz.robot_contacts import robot_contacts

_SCENE = """
<mujoco>
  <option timestep="0.002"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="block" pos="0 0 0.05">
      <freejoint/>
      <geom type="box" size="0.05 0.05 0.05" mass="2.0"/>
    </body>
  </worldbody>
</mujoco>
"""


def _resting() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(_SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=500)
    return model, data


def test_normal_forces_of_a_resting_block_balance_its_weight() -> None:
    model, data = _resting()
    block = model.body("block").id
    points, forces = robot_contacts(model, data, {block})
    assert points.shape == forces.shape and points.shape[1] == 3 and len(points) >= 4
    assert np.allclose(points[:, 2], 0.0, atol=1e-3)
    weight = 2.0 * -model.opt.gravity[2]
    assert abs(float(forces[:, 2].sum()) - weight) < 0.01 * weight
    assert np.allclose(forces[:, :2], 0.0, atol=1e-6)


def test_contacts_not_touching_the_robot_are_left_out() -> None:
    model, data = _resting()
    points, forces = robot_contacts(model, data, set())
    assert points.shape == (0, 3) and forces.shape == (0, 3)
