"""PCR's differentiable kinematic map against the simulated 2F-85: its contacts lie on the pads.

The map t + R [d - h/2, -+w/2, 0] (method facts 1.2) is what PCR scores; the gripper the benchmark
executes is Menagerie's 2F-85 driven to `GripperSpec.tcp_pose`. If the two disagreed, PCR would
shape grasps for a gripper that is not the one that runs. Posed at a grasp and opened to its width,
the model's pads must hold both contacts: on the inner face, within the pad's length and height.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch

from harness.sim.floating import FloatingConfig, add_floating_gripper
from harness.sim.gripper_measure import box_geom_corners, ctrl_for_opening
from harness.sim.options import SimOptions
from harness.sim.robotiq_2f85 import LEFT_PADS, RIGHT_PADS
from policies.grasp import Grasp
from policies.gripper import ROBOTIQ_2F85
from policies.learned.pcr import contact_points

pytestmark = pytest.mark.usefixtures("menagerie")

SETTLE_S = 1.0
# The pad gap tracks the opening table to about a millimetre (the stroke is 85.2 vs 85.3 mm).
FACE_TOLERANCE_M = 1.5e-3


@pytest.mark.parametrize("width_m", [0.08, 0.05, 0.02])
def test_contacts_lie_on_the_simulated_pads(width_m: float) -> None:
    spec = mujoco.MjSpec()
    SimOptions().apply(spec)
    handles = add_floating_gripper(spec, FloatingConfig())
    model = spec.compile()
    data = mujoco.MjData(model)
    grasp = Grasp.from_approach([0.2, -0.3, -1.0], 1.1, [0.05, -0.1, 0.3], width_m, 0.02)
    position, rotation = ROBOTIQ_2F85.tcp_pose(grasp)
    handles.set_home(model, data)
    targets = handles.joint_targets(position, rotation)
    data.qpos[handles.qpos_indices(model)] = targets
    data.ctrl[handles.actuator_ids(model)] = targets
    data.ctrl[model.actuator(handles.gripper.actuator).id] = ctrl_for_opening(width_m)
    while data.time < SETTLE_S:
        mujoco.mj_step(model, data)

    as_tensor = {k: torch.tensor(v) for k, v in (("t", grasp.translation), ("r", grasp.rotation))}
    left, right = contact_points(
        as_tensor["t"], as_tensor["r"], torch.tensor(width_m), torch.tensor(grasp.depth_m)
    )
    prefix = handles.config.prefix + "gripper/"
    for contact, names, sign in ((left, LEFT_PADS, -1.0), (right, RIGHT_PADS, 1.0)):
        corners = np.concatenate([box_geom_corners(model, data, model.geom(prefix + n).id) for n in names])
        pad = (corners - grasp.translation) @ grasp.rotation  # grasp frame
        c = (contact.numpy() - grasp.translation) @ grasp.rotation
        inner_face = pad[:, 1].max() if sign < 0 else pad[:, 1].min()
        assert c[1] == pytest.approx(inner_face, abs=FACE_TOLERANCE_M)
        assert pad[:, 0].min() < c[0] < pad[:, 0].max()  # along the approach, on the pad
        assert pad[:, 2].min() < c[2] < pad[:, 2].max()  # across its height
