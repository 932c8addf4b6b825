"""The cell: a box rests on the table top, and the UR10e reaches the whole workspace top-down."""

from __future__ import annotations

import itertools

import mink
import mujoco
import numpy as np
import pytest
from tiny_assets import TinyAsset

from harness.scene.build import compile_scene, robot_handles
from harness.scene.settle import settle_objects
from harness.scene.spec import Cell, PlacedObject, SceneSpec
from harness.scene.table import TABLE_NAME
from harness.sim.floating import TOP_DOWN
from harness.sim.robot import ArmHandles
from harness.sim.stability import check_stable

# The box rests within this of half its height above the table (contact softness is ~0.1 mm).
REST_TOLERANCE_M = 5e-4
# Corners 10 cm above the table, and the same corners pushed 5 cm further out in x and y.
REACH_HEIGHT_M = 0.1
REACH_MARGIN_M = 0.05
IK_POSITION_TOLERANCE_M = 1e-3
IK_ORIENTATION_TOLERANCE_RAD = 1e-2
JOINT_LIMIT_MARGIN_RAD = 0.1
IK_ITERATIONS = 300
IK_DT_S = 0.05
IK_MAX_JOINT_SPEED_RAD_S = 3.0
IK_COLLISION_DETECTION_M = 0.05
# Rotation by pi about the approach axis: the same grasp for a symmetric two-finger gripper.
FLIP_CLOSING = np.diag([1.0, -1.0, -1.0])


@pytest.mark.parametrize("table_top_z_m", [0.0, 0.75])
def test_box_settles_at_half_height_on_the_table(box_asset: TinyAsset, table_top_z_m: float) -> None:
    cell = Cell(
        table_top_z_m=table_top_z_m,
        workspace_low_m=(-0.2, -0.2, table_top_z_m),
        workspace_high_m=(0.2, 0.2, table_top_z_m + 0.3),
    )
    tf = np.eye(4)
    tf[:3, 3] = (0.05, -0.03, table_top_z_m + 0.05 + 0.01)  # 10 cm tall box, dropped from 1 cm
    outcome = settle_objects([PlacedObject.from_transform("box", "box", tf)], {"box": box_asset}, cell)
    assert outcome.ok
    z = outcome.objects[0].position_m[2]
    assert z == pytest.approx(table_top_z_m + 0.05, abs=REST_TOLERANCE_M)


def _solve(
    model: mujoco.MjModel, handles: ArmHandles, position: np.ndarray, rotation: np.ndarray
) -> np.ndarray:
    """Arm joint angles (6,) putting the TCP site at the target, from home."""
    q = model.qpos0.copy()
    q[handles.qpos_indices(model)] = handles.config.home_joint_rad
    configuration = mink.Configuration(model, q)
    task = mink.FrameTask(
        handles.gripper.tcp_site, "site", position_cost=1.0, orientation_cost=1.0, lm_damping=1e-3
    )
    task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(rotation), position))
    posture = mink.PostureTask(model, cost=1e-6)
    posture.set_target_from_configuration(configuration)
    # A joint speed limit keeps the first steps of a large reorientation from jumping branches.
    speeds = dict.fromkeys(handles.joints, IK_MAX_JOINT_SPEED_RAD_S)
    # Keep the arm out of the table: without it, some corners converge elbow-down through it.
    robot_geoms = mink.get_subtree_geom_ids(model, model.body(handles.base_body).id)
    avoid = mink.CollisionAvoidanceLimit(
        model, [(robot_geoms, [TABLE_NAME])], collision_detection_distance=IK_COLLISION_DETECTION_M
    )
    limits = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, speeds), avoid]
    for _ in range(IK_ITERATIONS):
        velocity = mink.solve_ik(configuration, [task, posture], IK_DT_S, "daqp", 1e-3, limits=limits)
        configuration.integrate_inplace(velocity, IK_DT_S)
        if np.linalg.norm(task.compute_error(configuration)) < 1e-6:
            break
    return configuration.q[handles.qpos_indices(model)]


@pytest.mark.usefixtures("menagerie")
def test_workspace_corners_are_reachable_top_down_with_margin() -> None:
    scene = SceneSpec(objects=(), robot="arm")
    model, data = compile_scene(scene, {})
    handles = robot_handles(scene)
    assert isinstance(handles, ArmHandles)
    assert data.ncon == 0  # nothing touches at home: pedestal excluded from the shoulder
    cell = scene.cell
    low, high = np.asarray(cell.workspace_low_m), np.asarray(cell.workspace_high_m)
    tcp = model.site(handles.gripper.tcp_site).id
    robot_bodies = {b for b in range(model.nbody) if model.body(b).name.startswith(handles.config.prefix)}
    ranges = np.array([model.joint(j).range for j in handles.joints])
    home_rotation = data.site_xmat[tcp].reshape(3, 3).copy()
    for margin, (ix, iy), yaw in itertools.product(
        (0.0, REACH_MARGIN_M), itertools.product((0, 1), (0, 1)), (0.0, np.pi / 2)
    ):
        x = (low[0] - margin, high[0] + margin)[ix]
        y = (low[1] - margin, high[1] + margin)[iy]
        target = np.array([x, y, cell.table_top_z_m + REACH_HEIGHT_M])
        c, s = np.cos(yaw), np.sin(yaw)
        rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ TOP_DOWN
        # A parallel jaw is symmetric: take the closing sign nearer the home wrist, as an executor would.
        flipped = rotation @ FLIP_CLOSING
        if np.trace(home_rotation.T @ flipped) > np.trace(home_rotation.T @ rotation):
            rotation = flipped
        q = _solve(model, handles, target, rotation)
        data.qpos[:] = model.qpos0
        data.qpos[handles.qpos_indices(model)] = q
        mujoco.mj_forward(model, data)
        where = f"corner {target.round(3)} yaw {yaw:.2f}"
        assert np.linalg.norm(data.site_xpos[tcp] - target) < IK_POSITION_TOLERANCE_M, where
        error = data.site_xmat[tcp].reshape(3, 3).T @ rotation
        angle = np.arccos(np.clip((np.trace(error) - 1) / 2, -1, 1))
        assert angle < IK_ORIENTATION_TOLERANCE_RAD, where
        assert np.all(q > ranges[:, 0] + JOINT_LIMIT_MARGIN_RAD), where
        assert np.all(q < ranges[:, 1] - JOINT_LIMIT_MARGIN_RAD), where
        touching = [
            (
                model.body(int(model.geom_bodyid[c.geom1])).name,
                model.body(int(model.geom_bodyid[c.geom2])).name,
                round(float(c.dist), 4),
            )
            for c in data.contact[: data.ncon]
            if {int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])} & robot_bodies
        ]
        assert not touching, f"{where}: robot in contact {touching}"
    assert check_stable(model, data) is None
