"""The grasp sequence on the arm, in tiny scenes with known answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from harness.assets.asset import ObjectAsset
from harness.assets.config import ObjectOptions, PipelineConfig
from harness.assets.pipeline import FileSource, process_mesh
from harness.execution.executor import ArmExecutor
from harness.execution.ik import ArmIK
from harness.execution.outcome import Cause
from harness.scene.build import compile_scene, robot_handles
from harness.scene.spec import PlacedObject, SceneSpec
from harness.sim.robot import ArmHandles
from policies.grasp import Grasp
from policies.gripper import ROBOTIQ_2F85

BOX_M = (0.05, 0.05, 0.08)
TOP_DOWN = np.array(
    [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
)  # columns: approach, closing, height


@pytest.fixture(scope="module")
def box(tmp_path_factory: pytest.TempPathFactory) -> ObjectAsset:
    path = Path(tmp_path_factory.mktemp("box")) / "box.stl"
    trimesh.creation.box(BOX_M).export(path)
    asset = process_mesh(
        FileSource(path),
        "box",
        ObjectOptions(mass_kg=0.2),
        PipelineConfig(sdf_samples_longest_axis=16, surface_samples=64),
    )
    return asset.renamed("box")


def _upright(asset: ObjectAsset, x: float, y: float) -> np.ndarray:
    pose = max(asset.stable_poses, key=lambda p: p.z_m)  # standing on its 5 x 5 face
    tf = pose.transform()
    tf[:2, 3] += (x, y)
    return tf


@pytest.fixture(scope="module")
def ik() -> ArmIK:
    scene = SceneSpec(objects=())
    handles = robot_handles(scene)
    assert isinstance(handles, ArmHandles)
    return ArmIK(handles.config)


def _executor(box: ObjectAsset, ik: ArmIK, placements: dict[str, tuple[float, float]]) -> ArmExecutor:
    objects = tuple(PlacedObject.from_transform(n, "box", _upright(box, *xy)) for n, xy in placements.items())
    scene = SceneSpec(objects=objects, robot="arm")
    model, data = compile_scene(scene, {"box": box})
    handles = robot_handles(scene)
    assert isinstance(handles, ArmHandles)
    instances = {n: model.body(n).id for n in placements}
    return ArmExecutor(
        model, data, handles, instances, ROBOTIQ_2F85, table_z_m=scene.cell.table_top_z_m, ik=ik
    )


def _top_down(x: float, y: float, width_m: float = 0.05) -> Grasp:
    return Grasp(
        translation=np.array([x, y, BOX_M[2]]), rotation=TOP_DOWN, width_m=width_m, depth_m=0.03, score=1.0
    )


def test_centred_top_down_grasp_succeeds(box: ObjectAsset, ik: ArmIK) -> None:
    outcome = _executor(box, ik, {"a": (0.0, 0.0)}).execute(_top_down(0.0, 0.0), "a")
    assert outcome.cause is Cause.SUCCESS, outcome
    assert outcome.held == "a" and outcome.lift_m > 0.18 and outcome.slip_m < 0.005


def test_grasp_beside_the_object_misses(box: ObjectAsset, ik: ArmIK) -> None:
    outcome = _executor(box, ik, {"a": (0.0, 0.0)}).execute(_top_down(0.0, 0.1), "a")
    assert outcome.cause is Cause.MISSED, outcome


def test_out_of_reach_is_unreachable(box: ObjectAsset, ik: ArmIK) -> None:
    outcome = _executor(box, ik, {"a": (0.0, 0.0)}).execute(_top_down(2.5, 0.0), "a")
    assert outcome.cause is Cause.UNREACHABLE and "reach" in outcome.detail


def test_lifting_the_other_object_is_wrong_object(box: ObjectAsset, ik: ArmIK) -> None:
    outcome = _executor(box, ik, {"a": (-0.1, 0.0), "b": (0.1, 0.0)}).execute(_top_down(0.1, 0.0), "a")
    assert outcome.cause is Cause.WRONG_OBJECT, outcome
