"""Intrinsics, poses and MuJoCo cameras: a rendered point lands where the pinhole model says."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from harness.errors import ConfigError
from harness.perception.camera import (
    CameraIntrinsics,
    CameraPose,
    add_camera,
    intrinsics_from_model,
)
from harness.perception.render import DepthCamera, configure_visual, instance_lookup

# Marker spheres: 8 mm radius at ~0.9 m is ~5 px (~100 pixels). A digitised disc's centroid
# wanders by up to ~0.2 px (measured), so single markers get a loose bound and the intrinsics
# are fitted by least squares over many markers, where that error averages out.
MARKER_RADIUS_M = 0.008
N_MARKERS = 24
MARKER_TOL_PX = 0.3
PRINCIPAL_TOL_PX = 0.1
FOCAL_TOL_PX = 0.5
OFF_CENTRE = CameraIntrinsics(width=640, height=480, fx=600.0, fy=630.0, cx=300.25, cy=251.5)


def test_defaults_are_d435_colour() -> None:
    k = CameraIntrinsics()
    assert (k.width, k.height, k.fx, k.fy, k.cx, k.cy) == (640, 480, 615.0, 615.0, 320.0, 240.0)
    np.testing.assert_allclose(k.matrix, [[615, 0, 320], [0, 615, 240], [0, 0, 1]])


def test_from_fovy_round_trips() -> None:
    k = CameraIntrinsics.from_fovy(CameraIntrinsics().fovy_deg, 640, 480)
    assert k.fx == pytest.approx(615.0) and k.fy == pytest.approx(615.0)
    assert (k.cx, k.cy) == (320.0, 240.0)
    half = k.scaled(320, 240)
    assert (half.fx, half.cx, half.cy) == pytest.approx((307.5, 160.0, 120.0))


@pytest.mark.parametrize("bad", [dict(width=0), dict(fx=-1.0)])
def test_invalid_intrinsics_rejected(bad: dict[str, float]) -> None:
    with pytest.raises(ConfigError):
        CameraIntrinsics(**bad)  # type: ignore[arg-type]


def test_look_at_is_opencv() -> None:
    eye, target = np.array([1.0, 0.0, 0.5]), np.array([0.0, 0.0, 0.5])
    pose = CameraPose.look_at(eye, target)
    r = pose.rotation
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(r[:, 2], [-1, 0, 0], atol=1e-12)  # z forward, toward the target
    np.testing.assert_allclose(r[:, 1], [0, 0, -1], atol=1e-12)  # y down = world -z
    np.testing.assert_allclose(pose.to_camera(target[None])[0], [0, 0, 1.0], atol=1e-12)
    down = CameraPose.look_at((0, 0, 1), (0, 0, 0))  # degenerate with z-up: falls back to +y
    np.testing.assert_allclose(down.rotation[:, 2], [0, 0, -1], atol=1e-12)
    assert np.isclose(np.linalg.det(down.rotation), 1.0)


def test_mujoco_frame_round_trip() -> None:
    pose = CameraPose.look_at((0.3, -0.2, 0.6), (0.05, 0.1, 0.0))
    xmat = pose.mujoco_xmat()
    np.testing.assert_allclose(xmat[:, 2], -pose.rotation[:, 2])  # MuJoCo looks along -z
    np.testing.assert_allclose(xmat[:, 1], -pose.rotation[:, 1])  # and has y up
    back = CameraPose.from_mujoco(pose.position_m, xmat.ravel())
    np.testing.assert_allclose(back.world_from_camera, pose.world_from_camera, atol=1e-12)
    np.testing.assert_allclose(pose.camera_from_world() @ pose.world_from_camera, np.eye(4), atol=1e-12)


def test_non_rigid_pose_rejected() -> None:
    with pytest.raises(ConfigError, match="orthonormal"):
        CameraPose(np.diag([1.0, 1.0, -1.0, 1.0]))


def _marker_scene(intr: CameraIntrinsics, points_w: np.ndarray, pose: CameraPose) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    configure_visual(spec, 0.1, 3.0, intr.width, intr.height)
    for i, p in enumerate(points_w):
        body = spec.worldbody.add_body(name=f"m{i}", pos=p.tolist())
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[MARKER_RADIUS_M, 0, 0])
    add_camera(spec.worldbody, "cam", intr, pose)
    return spec


def test_add_camera_records_intrinsics_and_pose() -> None:
    pose = CameraPose.look_at((0.4, 0.1, 0.7), (0.0, 0.0, 0.0))
    model = _marker_scene(OFF_CENTRE, np.zeros((1, 3)), pose).compile()
    got = intrinsics_from_model(model, "cam", 640, 480)
    for field in ("fx", "fy", "cx", "cy"):
        assert getattr(got, field) == pytest.approx(getattr(OFF_CENTRE, field), abs=1e-3)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(CameraPose.from_data(model, data, "cam").world_from_camera,
                               pose.world_from_camera, atol=1e-6)  # fmt: skip


@pytest.mark.render
@pytest.mark.parametrize("intr", [CameraIntrinsics(), OFF_CENTRE], ids=["d435", "off_centre"])
def test_rendered_points_land_on_projection(gl: None, intr: CameraIntrinsics) -> None:
    pose = CameraPose.look_at((0.35, -0.25, 0.8), (0.0, 0.0, 0.0))
    rng = np.random.default_rng(0)
    gx, gy = np.meshgrid(np.linspace(-0.4, 0.4, 6), np.linspace(-0.3, 0.3, 4))  # apart: no occlusion
    z = rng.uniform(0.8, 1.0, N_MARKERS)
    cam_pts = np.c_[gx.ravel() * z, gy.ravel() * z, z]
    world = pose.to_world(cam_pts)
    model = _marker_scene(intr, world, pose).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    lookup = instance_lookup(model, {f"m{i}": i for i in range(N_MARKERS)})
    with DepthCamera(model, intr.width, intr.height) as cam:
        inst = cam.render_instances(data, "cam", lookup)
    measured = np.zeros((N_MARKERS, 2))
    for i in range(N_MARKERS):
        rows, cols = np.nonzero(inst == i)
        assert len(rows) >= 50, f"marker {i} is hidden or off-image"
        measured[i] = cols.mean() + 0.5, rows.mean() + 0.5  # pixel centres at +0.5
    np.testing.assert_allclose(measured, intr.project(cam_pts), atol=MARKER_TOL_PX)
    for axis, (f, c) in enumerate([(intr.fx, intr.cx), (intr.fy, intr.cy)]):
        normalised = cam_pts[:, axis] / cam_pts[:, 2]
        f_fit, c_fit = np.linalg.lstsq(np.c_[normalised, np.ones(N_MARKERS)], measured[:, axis], rcond=None)[
            0
        ]
        assert f_fit == pytest.approx(f, abs=FOCAL_TOL_PX)
        assert c_fit == pytest.approx(c, abs=PRINCIPAL_TOL_PX)


def test_fovy_camera_intrinsics() -> None:
    spec = mujoco.MjSpec()
    spec.worldbody.add_camera(name="plain", fovy=45.0)
    model = spec.compile()
    k = intrinsics_from_model(model, "plain", 320, 240)
    assert k.fy == pytest.approx(120.0 / math.tan(math.radians(22.5)))
    assert (k.fx, k.cx, k.cy) == (k.fy, 160.0, 120.0)
    with pytest.raises(ConfigError, match="plain"):
        intrinsics_from_model(model, "missing", 320, 240)
