"""The robot as the grasp sequence sees it: position servos, waypoints for them, what it touches.

Kept apart from the sequence (harness.execution.phases) so that it stays about phases and timing;
everything here is data or a pure function of (model, data).
"""

from __future__ import annotations

import enum
from collections.abc import Collection, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from harness.sim.gripper_measure import box_geom_corners
from harness.sim.robot import GripperNames


@dataclass(frozen=True, eq=False)
class MotionPlan:
    """Servo targets, each (n,) in the robot's joint units, for the three moves of an attempt.

    Attributes:
        move: to the pre-grasp through the safe height; the last entry is the pre-grasp.
        approach: the straight approach, one entry per waypoint after the pre-grasp.
        lift: straight up from the grasp by the criteria's lift height.
    """

    move: tuple[np.ndarray, ...]
    approach: tuple[np.ndarray, ...]
    lift: tuple[np.ndarray, ...]


@dataclass(frozen=True, eq=False)
class RobotServos:
    """The robot as the sequence sees it: its position servos, their joints, its bodies.

    Attributes:
        actuators: (n,) int actuator ids of the servos, in joint-target order.
        qpos: (n,) int qpos addresses of the joints those servos drive.
        root_body: the body whose subtree is the robot (for contact checks).
        gripper: names of the 2F-85's elements.
    """

    actuators: np.ndarray
    qpos: np.ndarray
    root_body: str
    gripper: GripperNames


class SimUnstable(Exception):
    """Raised by a step when `check_stable` reports a problem; ends the attempt as sim_unstable."""


def straight_line(start: np.ndarray, end: np.ndarray, spacing_m: float) -> list[np.ndarray]:
    """Points (3,) from start to end at most `spacing_m` apart, excluding start, including end."""
    n = max(2, int(np.ceil(np.linalg.norm(end - start) / spacing_m)) + 1)
    return [start + s * (end - start) for s in np.linspace(0.0, 1.0, n)[1:]]


class ContactRule(enum.Enum):
    """Which robot contacts end a move as `approach_collision`."""

    ANY = "any"
    NOT_OBJECTS = "not_objects"
    NONE = "none"


def subtree_geoms(model: mujoco.MjModel, root: int) -> set[int]:
    """Ids of the geoms on body `root` and all its descendants (the robot's geoms)."""
    bodies = {root}
    for body in range(root + 1, model.nbody):  # a child's id is always above its parent's
        if int(model.body_parentid[body]) in bodies:
            bodies.add(body)
    return {g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in bodies}


def contact_masks(
    model: mujoco.MjModel, robot_geoms: Collection[int], object_bodies: Collection[int]
) -> tuple[np.ndarray, np.ndarray]:
    """(robot, objects), each (ngeom,) bool: the robot's geoms, and the geoms of the object bodies,
    the form `robot_contact` reads every physics step."""
    robot = np.zeros(model.ngeom, bool)
    robot[list(robot_geoms)] = True
    return robot, np.isin(model.geom_bodyid, np.fromiter(object_bodies, int, len(object_bodies)))


def robot_contact(data: mujoco.MjData, robot: np.ndarray, objects: np.ndarray, rule: ContactRule) -> bool:
    """Whether a contact between the robot and something else breaks `rule`; `robot` and `objects`
    from `contact_masks`.

    ANY: every such contact does. NOT_OBJECTS: only contacts with non-object geoms (the table,
    the pedestal) do; pushing an object is physics. NONE: nothing does. Read as arrays, not contact
    by contact: a settled pile holds a few hundred contacts at every step.
    """
    if rule is ContactRule.NONE or data.ncon == 0:
        return False
    pairs = data.contact.geom  # (ncon, 2); -1 on a flex contact's side, neither robot nor object
    mine = robot[pairs] & (pairs >= 0)
    crossing = mine[:, 0] != mine[:, 1]
    if rule is ContactRule.ANY or not crossing.any():
        return bool(crossing.any())
    other = np.where(mine[:, 0], pairs[:, 1], pairs[:, 0])[crossing]
    return bool(((other < 0) | ~objects[other]).any())


def check_box_geoms(model: mujoco.MjModel, geoms: Sequence[int]) -> None:
    """Raise ValueError unless every geom is a box (what `fingertip_plane_m` can read)."""
    if any(model.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX for g in geoms):
        names = [model.geom(g).name for g in geoms]
        raise ValueError(f"pad geoms {names} must be boxes (the fingertip check reads their corners)")


def fingertip_plane_m(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    left_pads: Sequence[int],
    right_pads: Sequence[int],
    axis: np.ndarray,
) -> float:
    """How far along unit `axis` (the approach) the pad tips reach: the mean of both fingers'."""
    tips = [
        max(float((box_geom_corners(model, data, g) @ axis).max()) for g in side)
        for side in (left_pads, right_pads)
    ]
    return float(np.mean(tips))
