"""build_mjspec / compile_scene: robots per kind, unique object names, the home keyframe."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from tiny_assets import TinyAsset

from harness.scene.build import HOME_KEY, build_mjspec, compile_scene, robot_handles
from harness.scene.isolated import isolated_scene
from harness.scene.spec import PlacedObject, SceneError, SceneSpec
from harness.sim.floating import GripperHandles
from harness.sim.options import SimOptions
from harness.sim.robot import ArmHandles


def _two_boxes(robot: str) -> SceneSpec:
    a, b = np.eye(4), np.eye(4)
    a[:3, 3] = (0.1, 0.0, 0.05)
    b[:3, 3] = (-0.1, 0.05, 0.05)
    objects = (PlacedObject.from_transform("box", "box", a), PlacedObject.from_transform("box_2", "box", b))
    return SceneSpec(objects=objects, robot=robot)  # type: ignore[arg-type]


@pytest.mark.usefixtures("menagerie")
@pytest.mark.parametrize(
    ("robot", "kind"), [("arm", ArmHandles), ("floating", GripperHandles), ("none", None)]
)
def test_each_robot_kind_compiles_and_resets_to_home(
    box_asset: TinyAsset, robot: str, kind: type | None
) -> None:
    scene = _two_boxes(robot)
    model, data = compile_scene(scene, {"box": box_asset}, SimOptions(timestep_s=0.005))
    assert model.opt.timestep == 0.005
    handles = robot_handles(scene)
    assert (handles is None) if kind is None else isinstance(handles, kind)
    for name in ("box/hull0", "box_2/hull0", "table", "floor"):
        model.geom(name)
    home = data.qpos.copy()
    mujoco.mj_step(model, data, nstep=50)
    mujoco.mj_resetDataKeyframe(model, data, model.key(HOME_KEY).id)
    np.testing.assert_array_equal(data.qpos, home)
    if handles is not None:
        np.testing.assert_allclose(
            data.qpos[handles.qpos_indices(model)], data.ctrl[handles.actuator_ids(model)]
        )


def test_missing_assets_are_named(box_asset: TinyAsset) -> None:
    scene = isolated_scene(box_asset, 0, np.random.default_rng(0), robot="none")
    with pytest.raises(SceneError, match="'box'"):
        build_mjspec(scene, {})
