"""The contacts that touch the robot and their normal forces: what a recording draws as arrows."""

from __future__ import annotations

from collections.abc import Set

import mujoco
import numpy as np


def robot_contacts(
    model: mujoco.MjModel, data: mujoco.MjData, robot_bodies: Set[int]
) -> tuple[np.ndarray, np.ndarray]:
    """Positions (K, 3) of the active contacts with a robot body on either side, and their normal
    forces as vectors (K, 3) in newtons along each contact's normal (frame row 0)."""
    points, forces = [], []
    wrench = np.zeros(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        bodies = {int(model.geom_bodyid[contact.geom1]), int(model.geom_bodyid[contact.geom2])}
        if not bodies & robot_bodies:
            continue
        mujoco.mj_contactForce(model, data, i, wrench)
        points.append(np.array(contact.pos))
        forces.append(np.asarray(contact.frame[:3]) * wrench[0])
    return np.reshape(points, (-1, 3)), np.reshape(forces, (-1, 3))
