"""Observer: the fixed view and the fused cloud, with the shapes, values and determinism promised."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import pytest
import trimesh

from harness.assets.decompose import Hull
from harness.assets.physics import PhysicalProperties, mass_properties
from harness.assets.stable_poses import StablePose
from harness.errors import ConfigError
from harness.perception.camera import CameraIntrinsics
from harness.perception.observation import (
    OBSERVATION_CAMERA,
    ObservationConfig,
    Observer,
    fixed_camera_pose,
    observation_space,
    prepare_spec,
)
from harness.scene.build import build_mjspec, set_scene_state
from harness.scene.spec import DEFAULT_CELL, PlacedObject, SceneSpec

BOX_M = (0.06, 0.06, 0.08)
SMALL = CameraIntrinsics().scaled(160, 120)
# Fused surface points on the box top lie within a TSDF voxel of it.
SURFACE_TOL_M = 0.005


@dataclass(frozen=True, eq=False)
class _Box:
    """The part of an ObjectAsset a scene reads; no stable poses are needed to place it by hand."""

    name: str
    vertices: np.ndarray
    hulls: tuple[Hull, ...]
    physics: PhysicalProperties
    stable_poses: tuple[StablePose, ...] = ()


def _box() -> _Box:
    mesh = trimesh.creation.box(BOX_M)
    vertices = np.asarray(mesh.vertices, np.float64)
    return _Box(
        "box",
        vertices,
        ((vertices, np.asarray(mesh.faces)),),
        mass_properties(mesh, "box", density_kg_m3=500.0),
    )


def _observer(
    config: ObservationConfig, xy: tuple[float, float] = (0.0, 0.0)
) -> tuple[Observer, mujoco.MjData]:
    tf = np.eye(4)
    tf[:3, 3] = (*xy, BOX_M[2] / 2)
    scene = SceneSpec(objects=(PlacedObject.from_transform("a", "box", tf),), robot="none")
    spec = build_mjspec(scene, {"box": _box()})
    prepare_spec(spec, config)
    model = spec.compile()
    data = mujoco.MjData(model)
    set_scene_state(model, data, scene)
    return Observer(model, config, {"a": 0}), data


def test_config_is_validated() -> None:
    with pytest.raises(ConfigError, match="fused"):
        ObservationConfig(mode="fused", cloud=False)
    with pytest.raises(ConfigError, match="noise model"):
        ObservationConfig(noise="kinect")
    with pytest.raises(ConfigError, match="mode"):
        ObservationConfig(mode="stereo")  # pyright: ignore[reportArgumentType]


def test_fixed_camera_looks_at_the_workspace_from_the_front_top() -> None:
    pose = fixed_camera_pose(ObservationConfig())
    centre = DEFAULT_CELL.workspace_centre_m
    assert np.linalg.norm(pose.position_m - centre) == pytest.approx(0.6)
    optical_axis = pose.rotation[:, 2]
    assert np.allclose(optical_axis, (centre - pose.position_m) / 0.6)
    assert math.degrees(math.asin(-optical_axis[2])) == pytest.approx(45.0)
    assert pose.position_m[0] > 0  # opposite the arm, which stands at -x


@pytest.mark.render
@pytest.mark.parametrize("mode", ["single", "fused"])
def test_observation_matches_its_space(gl: None, mode: str) -> None:
    config = ObservationConfig(
        mode=mode,  # pyright: ignore[reportArgumentType]
        intrinsics=SMALL,
        rgb=True,
        max_points=512,
    )
    observer, data = _observer(config)
    with observer:
        obs = observer.observe(data, np.random.default_rng(0))
    space = observation_space(config, max_instances=1)
    assert set(obs) == set(space.spaces)
    for key, sub in space.spaces.items():
        assert obs[key].shape == sub.shape and obs[key].dtype == sub.dtype, key
    assert obs in space
    assert obs["cloud_mask"].all()  # more surface than 512 points: sampled, no padding
    assert np.allclose(obs["extrinsics"], fixed_camera_pose(config).world_from_camera, atol=1e-6)
    assert np.allclose(obs["intrinsics"], SMALL.matrix, atol=1e-3)


@pytest.mark.render
def test_single_view_depth_segmentation_and_cloud(gl: None) -> None:
    config = ObservationConfig(intrinsics=SMALL, max_points=20000)
    observer, data = _observer(config, xy=(0.0, 0.1))
    with observer:
        obs = observer.observe(data, np.random.default_rng(0))
    h, w = obs["depth"].shape
    # The principal ray hits the table at the workspace centre, 0.6 m away along the optical axis.
    assert obs["depth"][h // 2, w // 2] == pytest.approx(0.6, abs=2e-3)
    assert set(np.unique(obs["segmentation"]).tolist()) == {-1, 0}
    n = int(obs["cloud_mask"].sum())
    assert 0 < n < config.max_points  # fewer points than N: padded
    assert not obs["cloud"][n:].any() and not obs["cloud_mask"][n:].any()
    cloud = obs["cloud"][:n]
    low = np.asarray(DEFAULT_CELL.workspace_low_m) - config.crop_margin_m
    assert np.all(cloud >= low - 1e-6) and np.all(cloud <= np.asarray(DEFAULT_CELL.workspace_high_m) + 0.02)
    top = cloud[:, 2] > BOX_M[2] - 0.002
    assert top.any() and np.allclose(cloud[top, 2], BOX_M[2], atol=2e-3)
    inner = top & np.all(np.abs(cloud[:, :2] - (0.0, 0.1)) < np.array(BOX_M[:2]) / 2 - 0.01, axis=1)
    assert inner.sum() > 20 and np.all(obs["normals"][:n][inner, 2] > 0.9)  # edges mix top and side


@pytest.mark.render
def test_fused_cloud_covers_the_box_with_outward_normals(gl: None) -> None:
    config = ObservationConfig(mode="fused", intrinsics=SMALL, max_points=20000)
    observer, data = _observer(config)
    with observer:
        obs = observer.observe(data, np.random.default_rng(0))
    cloud, normals = obs["cloud"][obs["cloud_mask"]], obs["normals"][obs["cloud_mask"]]
    half = np.array(BOX_M[:2]) / 2
    on_top = np.all(np.abs(cloud[:, :2]) < half - 0.01, axis=1) & (cloud[:, 2] > 0.02)
    assert on_top.sum() > 20
    assert np.allclose(cloud[on_top, 2], BOX_M[2], atol=SURFACE_TOL_M)
    assert np.all(normals[on_top, 2] > 0.8)
    # Every side of the box was seen by some sweep view: points on all four faces.
    for axis in (0, 1):
        for sign in (-1.0, 1.0):
            face = np.abs(cloud[:, axis] - sign * half[axis]) < SURFACE_TOL_M
            face &= (cloud[:, 2] > 0.02) & (np.abs(cloud[:, 1 - axis]) < half[1 - axis] - 0.01)
            assert face.sum() > 5, (axis, sign)


@pytest.mark.render
def test_same_generator_same_observation_and_noise_is_drawn_from_it(gl: None) -> None:
    config = ObservationConfig(mode="fused", intrinsics=SMALL, noise="realsense", n_views=3, max_points=256)
    observer, data = _observer(config)
    with observer:
        a = observer.observe(data, np.random.default_rng(1))
        b = observer.observe(data, np.random.default_rng(1))
        c = observer.observe(data, np.random.default_rng(2))
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    assert not np.array_equal(a["depth"], c["depth"])
    assert observer.model.camera(OBSERVATION_CAMERA).id >= 0


@pytest.mark.parametrize("mode", ["single", "fused"])
def test_cloud_instances_label_the_box_and_change_nothing_else(gl: None, mode: str) -> None:
    plain = ObservationConfig(mode=mode, intrinsics=SMALL, noise="realsense", n_views=3, max_points=4000)  # type: ignore[arg-type]
    labelled = ObservationConfig(**{**plain.__dict__, "cloud_instances": True})
    observer, data = _observer(plain)
    with observer:
        a = observer.observe(data, np.random.default_rng(1))
    observer, data = _observer(labelled)
    with observer:
        b = observer.observe(data, np.random.default_rng(1))
    assert observation_space(labelled, 1).contains(b)
    for key in a:  # the labels draw nothing from the generator
        assert np.array_equal(a[key], b[key]), key
    cloud, instance = b["cloud"][b["cloud_mask"]], b["cloud_instance"][b["cloud_mask"]]
    assert np.all(b["cloud_instance"][~b["cloud_mask"]] == -1)
    half = np.array(BOX_M) / 2 + SURFACE_TOL_M
    on_box = np.all(np.abs(cloud - [0.0, 0.0, BOX_M[2] / 2]) < half, axis=1) & (cloud[:, 2] > 0.01)
    assert on_box.sum() > 20
    assert (instance[on_box] == 0).mean() > 0.9  # the box's points are the box's
    assert np.all(instance[cloud[:, 2] < -0.005] == -1)  # nothing under the table top is an object
    assert (instance[~on_box & (np.linalg.norm(cloud[:, :2], axis=1) > 0.1)] == -1).all()
