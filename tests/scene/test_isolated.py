"""Isolated scenes: one object, in a stable pose, at rest where the scene says."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from tiny_assets import TinyAsset

from harness.scene.build import compile_scene
from harness.scene.isolated import com_world_m, isolated_scene
from harness.scene.spec import Cell, SceneError

# At rest: under 0.5 mm and 0.5 degrees of motion in half a second of simulated time.
REST_DRIFT_M = 5e-4
REST_DRIFT_RAD = np.deg2rad(0.5)
REST_CHECK_S = 0.5


@pytest.mark.usefixtures("menagerie")
@pytest.mark.parametrize("pose_index", [0, 1, 2])
def test_isolated_object_is_at_rest_in_its_pose(box_asset: TinyAsset, pose_index: int) -> None:
    scene = isolated_scene(box_asset, pose_index, np.random.default_rng(pose_index), seed=pose_index)
    assert scene.seed == pose_index and len(scene.objects) == 1
    placed = scene.objects[0]
    assert scene.cell.contains(com_world_m(box_asset, placed.transform()))
    model, data = compile_scene(scene, {box_asset.name: box_asset})
    body = model.body(placed.instance).id
    np.testing.assert_allclose(data.xpos[body], placed.position_m, atol=1e-9)
    mujoco.mj_step(model, data, nstep=round(REST_CHECK_S / model.opt.timestep))
    assert not any(data.warning[i].number for i in range(len(data.warning)))
    assert np.linalg.norm(data.xpos[body] - placed.position_m) < REST_DRIFT_M
    relative = data.xmat[body].reshape(3, 3).T @ placed.transform()[:3, :3]
    assert np.arccos(np.clip((np.trace(relative) - 1) / 2, -1, 1)) < REST_DRIFT_RAD


def test_same_seed_same_scene_and_yaw_varies(box_asset: TinyAsset) -> None:
    a = isolated_scene(box_asset, 0, np.random.default_rng(11))
    b = isolated_scene(box_asset, 0, np.random.default_rng(11))
    c = isolated_scene(box_asset, 0, np.random.default_rng(12))
    assert a == b
    assert a != c


def test_footprint_stays_inside_the_workspace(box_asset: TinyAsset) -> None:
    rng = np.random.default_rng(5)
    cell = Cell()
    for _ in range(50):
        placed = isolated_scene(box_asset, 0, rng, robot="none").objects[0]
        tf = placed.transform()
        world = box_asset.vertices @ tf[:3, :3].T + tf[:3, 3]
        assert np.all(world[:, :2] >= np.asarray(cell.workspace_low_m[:2]) - 1e-9)
        assert np.all(world[:, :2] <= np.asarray(cell.workspace_high_m[:2]) + 1e-9)


def test_bad_pose_index_and_oversized_objects_raise(box_asset: TinyAsset) -> None:
    with pytest.raises(SceneError, match="pose_index"):
        isolated_scene(box_asset, 7, np.random.default_rng(0))
    tiny = Cell(workspace_low_m=(-0.02, -0.02, 0.0), workspace_high_m=(0.02, 0.02, 0.3))
    with pytest.raises(SceneError, match="does not fit"):
        isolated_scene(box_asset, 0, np.random.default_rng(0), cell=tiny)
