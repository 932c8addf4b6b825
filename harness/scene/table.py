"""The cell's furniture and where the robot stands in it.

The UR10e stands on a pedestal beside the table's -x edge, its mounting face level with the table
top, reaching along +x. Its base axis is BASE_TO_WORKSPACE_M short of the workspace's near edge.
Measured with mink (top-down TCP 10 cm above the table, arm kept off the table): the default 0.4 m
workspace spans 0.45-0.87 m from the base axis; the near edge's centre stays reachable 0.22 m
closer in and the far corners 0.33 m further out in both x and y (about 1.29 m, full stretch).
tests/scene/test_table.py checks the corners and the corners pushed 5 cm outward.
"""

from __future__ import annotations

import mujoco
import numpy as np

from harness.scene.spec import Cell
from harness.sim.floating import FloatingConfig
from harness.sim.robot import ArmConfig, ArmHandles

TABLE_NAME = "table"
FLOOR_NAME = "floor"
PEDESTAL_NAME = "pedestal"
BASE_TO_WORKSPACE_M = 0.45
# The UR10e's shoulder capsule reaches 27 mm below its mounting face and would rest in the pedestal.
PEDESTAL_HALF_SIZE_M = (0.1, 0.1)
SHOULDER_BODY = "shoulder_link"
# The floating gripper waits this far above the workspace top, out of the objects' way.
FLOATING_HOME_CLEARANCE_M = 0.1
TABLE_RGBA = (0.55, 0.45, 0.35, 1.0)
PEDESTAL_RGBA = (0.3, 0.3, 0.3, 1.0)
FLOOR_RGBA = (0.6, 0.6, 0.62, 1.0)
# Plane geom size: half extents (x, y) and the rendering grid spacing.
FLOOR_SIZE_M = (3.0, 3.0, 0.1)


def floor_z_m(cell: Cell) -> float:
    return cell.table_top_z_m - cell.table_height_m


def add_table(spec: mujoco.MjSpec, cell: Cell) -> None:
    """Add the floor plane and the table block (top at cell.table_top_z_m) as static world geoms."""
    centre = cell.workspace_centre_m
    spec.worldbody.add_geom(
        name=FLOOR_NAME,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=list(FLOOR_SIZE_M),
        pos=[float(centre[0]), float(centre[1]), floor_z_m(cell)],
        rgba=list(FLOOR_RGBA),
    )
    half_height = cell.table_height_m / 2.0
    spec.worldbody.add_geom(
        name=TABLE_NAME,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[cell.table_size_m[0] / 2.0, cell.table_size_m[1] / 2.0, half_height],
        pos=[float(centre[0]), float(centre[1]), cell.table_top_z_m - half_height],
        rgba=list(TABLE_RGBA),
    )


def arm_config(cell: Cell, prefix: str = "ur10e/") -> ArmConfig:
    """The UR10e's placement for `cell`: beside the table's -x edge, level with its top, facing +x."""
    centre = cell.workspace_centre_m
    base = (cell.workspace_low_m[0] - BASE_TO_WORKSPACE_M, float(centre[1]), cell.table_top_z_m)
    return ArmConfig(base_position_m=base, base_yaw_rad=0.0, prefix=prefix)


def add_pedestal(spec: mujoco.MjSpec, cell: Cell, handles: ArmHandles) -> None:
    """A block from the floor to the arm's mounting face, excluded from contact with the shoulder."""
    base = np.asarray(handles.config.base_position_m)
    height = base[2] - floor_z_m(cell)
    body = spec.worldbody.add_body(name=PEDESTAL_NAME, pos=[float(base[0]), float(base[1]), float(base[2])])
    body.add_geom(
        name=PEDESTAL_NAME,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[PEDESTAL_HALF_SIZE_M[0], PEDESTAL_HALF_SIZE_M[1], height / 2.0],
        pos=[0.0, 0.0, -height / 2.0],
        rgba=list(PEDESTAL_RGBA),
    )
    spec.add_exclude(bodyname1=PEDESTAL_NAME, bodyname2=handles.config.prefix + SHOULDER_BODY)


def floating_config(cell: Cell, prefix: str = "floating/") -> FloatingConfig:
    """The floating gripper's home: top-down above the workspace centre, clear of its top."""
    centre = cell.workspace_centre_m
    home = (float(centre[0]), float(centre[1]), cell.workspace_high_m[2] + FLOATING_HOME_CLEARANCE_M)
    return FloatingConfig(home_position_m=home, home_yaw_rad=0.0, prefix=prefix)
