"""SceneSpec -> MjSpec -> (MjModel, MjData): table, robot and objects under one set of SimOptions."""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np

from harness.assets.mjcf import add_object_body
from harness.scene.spec import SceneAsset, SceneError, SceneSpec
from harness.scene.table import add_pedestal, add_table, arm_config, floating_config
from harness.sim.floating import GripperHandles, add_floating_gripper, floating_handles
from harness.sim.options import SimOptions
from harness.sim.robot import ArmHandles, add_arm, arm_handles

HOME_KEY = "home"
RobotHandles = ArmHandles | GripperHandles


def pose_to_pos_quat(transform: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(4, 4) transform -> (pos (3,), quat wxyz (4,))."""
    tf = np.asarray(transform, dtype=np.float64)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(tf[:3, :3]).reshape(-1))
    return tf[:3, 3].copy(), quat


def robot_handles(scene: SceneSpec) -> RobotHandles | None:
    """The names of the scene's robot in a model built by `build_mjspec`, or None for "none"."""
    if scene.robot == "arm":
        return arm_handles(arm_config(scene.cell))
    if scene.robot == "floating":
        return floating_handles(floating_config(scene.cell))
    return None


def build_mjspec(
    scene: SceneSpec, assets_by_name: Mapping[str, SceneAsset], options: SimOptions | None = None
) -> mujoco.MjSpec:
    """A spec holding the table, the scene's robot and its objects at their recorded poses.

    Each object is a free body named by its instance (its geoms "{instance}/hull{i}"). The spec has
    an empty "home" keyframe that `compile_scene` fills with the scene's initial state.
    """
    missing = sorted({o.asset for o in scene.objects} - set(assets_by_name))
    if missing:
        raise SceneError(f"assets not given for this scene: {missing}; pass them in assets_by_name")
    spec = mujoco.MjSpec()
    (options or SimOptions()).apply(spec)
    add_table(spec, scene.cell)
    if scene.robot == "arm":
        handles = add_arm(spec, arm_config(scene.cell))
        add_pedestal(spec, scene.cell, handles)
    elif scene.robot == "floating":
        add_floating_gripper(spec, floating_config(scene.cell))
    for placed in scene.objects:
        asset = assets_by_name[placed.asset]
        pos, quat = pose_to_pos_quat(placed.transform())
        add_object_body(
            spec,
            spec.worldbody,
            name=placed.instance,
            hulls=asset.hulls,
            physics=asset.physics,
            pos=pos,
            quat_wxyz=quat,
        )
    spec.add_key(name=HOME_KEY)
    return spec


def object_qpos_address(model: mujoco.MjModel, instance: str) -> int:
    """qpos address of an object's free joint (7 values: position, quaternion wxyz)."""
    return int(model.joint(f"{instance}/free").qposadr[0])


def set_scene_state(model: mujoco.MjModel, data: mujoco.MjData, scene: SceneSpec) -> None:
    """Objects at their recorded poses at rest, robot at home with open gripper; runs mj_forward."""
    mujoco.mj_resetData(model, data)
    for placed in scene.objects:
        adr = object_qpos_address(model, placed.instance)
        pos, quat = pose_to_pos_quat(placed.transform())
        data.qpos[adr : adr + 3] = pos
        data.qpos[adr + 3 : adr + 7] = quat
    handles = robot_handles(scene)
    if handles is not None:
        handles.set_home(model, data)
    mujoco.mj_forward(model, data)


def compile_scene(
    scene: SceneSpec, assets_by_name: Mapping[str, SceneAsset], options: SimOptions | None = None
) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Compile the scene and put it in its initial state, also stored as keyframe "home".

    `mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)` restores that state.
    """
    model = build_mjspec(scene, assets_by_name, options).compile()
    data = mujoco.MjData(model)
    set_scene_state(model, data, scene)
    mujoco.mj_setKeyframe(model, data, model.key(HOME_KEY).id)
    return model, data
