"""Pile and packed scenes: settled, inside the workspace, complete, and reproducible from a seed."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from tiny_assets import TinyAsset

from harness.scene.build import compile_scene
from harness.scene.clutter import PackedConfig, packed_scene, pile_scene, upright_pose_index
from harness.scene.isolated import com_world_m
from harness.scene.spec import Cell, SceneError
from harness.sim.stability import check_stable

REST_CHECK_S = 0.5
# A settled pile rebuilt from its recorded poses moves less than this in REST_CHECK_S.
PILE_DRIFT_M = 2e-3


def _by_name(assets: list[TinyAsset]) -> dict[str, TinyAsset]:
    return {a.name: a for a in assets}


def test_pile_settles_inside_the_workspace_without_warnings(five_assets: list[TinyAsset]) -> None:
    scene = pile_scene(five_assets, np.random.default_rng(0), robot="none", seed=0)
    assert [o.asset for o in scene.objects] == [a.name for a in five_assets]
    by_name = _by_name(five_assets)
    for placed in scene.objects:
        assert scene.cell.contains(com_world_m(by_name[placed.asset], placed.transform()), margin_m=0.005)
    model, data = compile_scene(scene, by_name)
    start = {o.instance: data.xpos[model.body(o.instance).id].copy() for o in scene.objects}
    mujoco.mj_step(model, data, nstep=round(REST_CHECK_S / model.opt.timestep))
    assert check_stable(model, data) is None
    for name, position in start.items():
        assert np.linalg.norm(data.xpos[model.body(name).id] - position) < PILE_DRIFT_M, name


def test_pile_and_packed_are_reproducible(five_assets: list[TinyAsset]) -> None:
    for make in (pile_scene, packed_scene):
        a = make(five_assets, np.random.default_rng(42), robot="none")
        b = make(five_assets, np.random.default_rng(42), robot="none")
        c = make(five_assets, np.random.default_rng(43), robot="none")
        assert a == b, make.__name__
        assert a != c, make.__name__


def test_packed_objects_stand_upright_apart(five_assets: list[TinyAsset]) -> None:
    scene = packed_scene(five_assets, np.random.default_rng(1), robot="none")
    assert len(scene.objects) == len(five_assets)
    by_name = _by_name(five_assets)
    for placed in scene.objects:
        asset = by_name[placed.asset]
        up = asset.stable_poses[upright_pose_index(asset)].rotation_matrix[:, 2]
        assert placed.transform()[:3, 2] @ np.array([0.0, 0.0, 1.0]) == pytest.approx(up[2], abs=0.02)
    model, data = compile_scene(scene, by_name)
    mujoco.mj_forward(model, data)
    bodies = {model.body(o.instance).id for o in scene.objects}
    for contact in data.contact[: data.ncon]:
        pair = {int(model.geom_bodyid[contact.geom1]), int(model.geom_bodyid[contact.geom2])}
        assert not pair <= bodies, "two packed objects touch"


def test_impossible_scenes_raise_scene_error(five_assets: list[TinyAsset]) -> None:
    small = Cell(workspace_low_m=(-0.06, -0.06, 0.0), workspace_high_m=(0.06, 0.06, 0.3))
    with pytest.raises(SceneError, match="packed"):
        packed_scene(
            five_assets, np.random.default_rng(0), cell=small, config=PackedConfig(max_attempts_per_object=5)
        )
