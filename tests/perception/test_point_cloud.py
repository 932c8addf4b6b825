"""Depth to world clouds: planes stay planar, normals face the camera, downsampling averages."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from harness.perception.camera import INVALID_DEPTH_M, CameraIntrinsics, CameraPose, add_camera
from harness.perception.cloud import PointCloud, camera_points, depth_to_cloud, merge, voxel_downsample
from harness.perception.render import DepthCamera, configure_visual

INTR = CameraIntrinsics(width=160, height=120, fx=150.0, fy=150.0, cx=80.0, cy=60.0)
PLANARITY_TOL_M = 1e-4  # float32 depth at ~1 m carries ~6e-8 m of rounding; this is loose


def _plane_depth(intr: CameraIntrinsics, normal_cam: np.ndarray, offset_m: float) -> np.ndarray:
    """Exact depth (H, W) at pixel centres of the camera-frame plane n . X = offset."""
    u = (np.arange(intr.width) + 0.5 - intr.cx) / intr.fx
    v = (np.arange(intr.height) + 0.5 - intr.cy) / intr.fy
    rays = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.ones((1, 1))), axis=-1)
    return (offset_m / (rays @ normal_cam)).astype(np.float32)


def test_points_reproject_onto_their_pixels() -> None:
    depth = _plane_depth(INTR, np.array([0.0, 0.3, 1.0]) / np.hypot(0.3, 1.0), 0.8)
    pts = camera_points(depth, INTR).reshape(-1, 3)
    uv = INTR.project(pts)
    rows, cols = np.mgrid[: INTR.height, : INTR.width]
    np.testing.assert_allclose(uv, np.c_[cols.ravel() + 0.5, rows.ravel() + 0.5], atol=1e-4)


def test_tilted_plane_cloud_is_planar_with_camera_facing_normals() -> None:
    n_cam = np.array([0.2, -0.4, -1.0])
    n_cam /= np.linalg.norm(n_cam)  # faces the camera (negative z component)
    depth = _plane_depth(INTR, -n_cam, 0.9)
    depth[:10, :10] = INVALID_DEPTH_M
    pose = CameraPose.look_at((0.5, 0.2, 0.7), (0.0, 0.0, 0.0))
    cloud = depth_to_cloud(depth, INTR, pose)
    assert len(cloud) == depth.size - 100
    n_world = pose.rotation @ n_cam
    offsets = cloud.points_m @ n_world
    assert np.ptp(offsets) < PLANARITY_TOL_M
    assert cloud.normals is not None
    assert np.min(cloud.normals @ n_world) > 0.999
    to_camera = pose.position_m - cloud.points_m
    assert (np.sum(cloud.normals * to_camera, axis=1) > 0).all()


def test_voxel_downsample_averages_per_voxel() -> None:
    pts = np.array([[0.001, 0.001, 0.001], [0.003, 0.003, 0.003], [0.012, 0.0, 0.0]])
    nrm = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    down = voxel_downsample(PointCloud(pts, nrm, np.array([4, 5, 6], np.int32)), 0.005)
    np.testing.assert_allclose(down.points_m, [[0.002, 0.002, 0.002], [0.012, 0.0, 0.0]])
    assert down.normals is not None and down.labels is not None
    np.testing.assert_allclose(down.normals[0], [2**-0.5, 2**-0.5, 0.0])
    assert down.labels.tolist() == [4, 6]
    both = merge([down, down])
    assert len(both) == 4 and both.normals is not None


@pytest.mark.render
def test_rendered_floor_cloud_is_planar(gl: None) -> None:
    spec = mujoco.MjSpec()
    configure_visual(spec, 0.1, 3.0, INTR.width, INTR.height)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.1], pos=[0, 0, 0.02])
    pose = CameraPose.look_at((0.6, -0.3, 0.5), (0.0, 0.0, 0.0))
    add_camera(spec.worldbody, "cam", INTR, pose)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with DepthCamera(model, INTR.width, INTR.height) as cam:
        frame = cam.capture(data, "cam")
    cloud = depth_to_cloud(frame.depth_m, frame.intrinsics, frame.pose)
    assert len(cloud) == INTR.width * INTR.height
    np.testing.assert_allclose(cloud.points_m[:, 2], 0.02, atol=5e-4)
    assert cloud.normals is not None
    assert np.median(cloud.normals[:, 2]) > 0.999
