"""remove_and_resettle: the grasped object goes, the rest settle from where they are, strays are dropped."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from tiny_assets import TinyAsset

from harness.scene.build import compile_scene, object_qpos_address
from harness.scene.removal import remove_and_resettle, resettle
from harness.scene.spec import PlacedObject, SceneError, SceneSpec

POSE_TOL_M = 2e-3


def _standing(asset: TinyAsset, instance: str, x: float, y: float, lift_m: float = 0.0) -> PlacedObject:
    """`asset` resting on its largest face (lowest pose) with its COM over (x, y), raised by lift_m."""
    pose = min(asset.stable_poses, key=lambda p: p.z_m)
    tf = pose.transform()
    tf[:3, 3] += (x, y, lift_m)
    return PlacedObject.from_transform(instance, asset.name, tf)


def _compiled(
    objects: tuple[PlacedObject, ...], asset: TinyAsset
) -> tuple[SceneSpec, mujoco.MjModel, mujoco.MjData]:
    scene = SceneSpec(objects=objects, robot="none", seed=7)
    model, data = compile_scene(scene, {asset.name: asset})
    return scene, model, data


def _move(model: mujoco.MjModel, data: mujoco.MjData, instance: str, position_m: tuple[float, ...]) -> None:
    adr = object_qpos_address(model, instance)
    data.qpos[adr : adr + 3] = position_m
    mujoco.mj_forward(model, data)


def test_removed_object_is_gone_and_the_rest_stay(box_asset: TinyAsset) -> None:
    objects = (_standing(box_asset, "a", -0.1, 0.0), _standing(box_asset, "b", 0.1, 0.0))
    scene, model, data = _compiled(objects, box_asset)
    result = resettle(scene, model, data, {"box": box_asset}, remove="a")
    assert [o.instance for o in result.scene.objects] == ["b"]
    assert result.removed == "a" and result.fell_off == () and result.at_rest
    assert np.allclose(result.scene.object("b").position_m, objects[1].position_m, atol=POSE_TOL_M)
    assert (result.scene.robot, result.scene.cell, result.scene.seed) == ("none", scene.cell, 7)


def test_poses_come_from_data_not_from_the_scene(box_asset: TinyAsset) -> None:
    objects = (_standing(box_asset, "a", -0.1, 0.0), _standing(box_asset, "b", 0.1, 0.0))
    scene, model, data = _compiled(objects, box_asset)
    z = objects[1].position_m[2]
    _move(model, data, "b", (0.05, 0.12, z + 0.05))  # pushed aside and lifted: it falls back down
    next_scene = remove_and_resettle(scene, model, data, "a", {"box": box_asset})
    b = next_scene.object("b").position_m
    assert np.allclose(b, (0.05, 0.12, z), atol=POSE_TOL_M), b


def test_objects_off_the_table_are_dropped_and_reported(box_asset: TinyAsset) -> None:
    objects = (
        _standing(box_asset, "a", -0.1, 0.0),
        _standing(box_asset, "b", 0.1, 0.0),
        _standing(box_asset, "c", 0.0, 0.1),
    )
    scene, model, data = _compiled(objects, box_asset)
    _move(model, data, "b", (0.1, 0.0, -0.7))  # on the floor
    _move(model, data, "c", (0.32, 0.1, objects[2].position_m[2]))  # on the table, outside the workspace
    result = resettle(scene, model, data, {"box": box_asset})
    assert result.removed is None
    assert result.fell_off == ("b", "c")
    assert [o.instance for o in result.scene.objects] == ["a"]


def test_removing_the_bottom_of_a_stack_lets_the_top_fall(box_asset: TinyAsset) -> None:
    bottom = _standing(box_asset, "bottom", 0.0, 0.0)
    height = 2 * bottom.position_m[2]  # the lowest pose rests with its COM at mid-height
    top = _standing(box_asset, "top", 0.0, 0.0, lift_m=height + 1e-3)
    scene, model, data = _compiled((bottom, top), box_asset)
    next_scene = remove_and_resettle(scene, model, data, "bottom", {"box": box_asset})
    assert next_scene.object("top").position_m[2] == pytest.approx(bottom.position_m[2], abs=POSE_TOL_M)


def test_removing_the_last_object_gives_an_empty_scene(box_asset: TinyAsset) -> None:
    scene, model, data = _compiled((_standing(box_asset, "a", 0.0, 0.0),), box_asset)
    result = resettle(scene, model, data, {"box": box_asset}, remove="a")
    assert result.scene.objects == () and result.at_rest


def test_unknown_instance_and_diverged_state_raise(box_asset: TinyAsset) -> None:
    scene, model, data = _compiled((_standing(box_asset, "a", 0.0, 0.0),), box_asset)
    with pytest.raises(SceneError, match="cannot remove 'z'"):
        remove_and_resettle(scene, model, data, "z", {"box": box_asset})
    data.xpos[model.body("a").id] = np.nan
    with pytest.raises(SceneError, match="not finite"):
        remove_and_resettle(scene, model, data, None, {"box": box_asset})
