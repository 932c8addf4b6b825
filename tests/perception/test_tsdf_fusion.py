"""TSDF fusion: a sphere seen from six wrist views comes back with its radius and outward normals."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from harness.errors import ConfigError
from harness.perception.camera import CameraIntrinsics, CameraPose, add_camera
from harness.perception.render import DepthCamera, configure_visual
from harness.perception.tsdf import TSDFVolume, wrist_sweep_poses

CENTRE_M = np.array([0.15, 0.15, 0.08])
RADIUS_M = 0.04
RADIUS_TOL_M = 3e-3
WORKSPACE_M = 0.3
INTR = CameraIntrinsics()


def _fit_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares centre (3,) and radius: |p|^2 = 2 c . p + (r^2 - |c|^2) is linear in c."""
    a = np.c_[2.0 * points, np.ones(len(points))]
    sol = np.linalg.lstsq(a, np.sum(points**2, axis=1), rcond=None)[0]
    centre = sol[:3]
    return centre, float(np.sqrt(sol[3] + centre @ centre))


def test_sweep_poses_look_at_the_centre() -> None:
    poses = wrist_sweep_poses(CENTRE_M, radius_m=0.3, height_m=0.52, n_views=6)
    assert len(poses) == 6
    eyes = np.array([p.position_m for p in poses])
    np.testing.assert_allclose(eyes[:, 2], CENTRE_M[2] + 0.52)
    np.testing.assert_allclose(np.linalg.norm(eyes[:, :2] - CENTRE_M[:2], axis=1), 0.3)
    for p in poses:
        np.testing.assert_allclose(p.to_camera(CENTRE_M[None])[0, :2], 0.0, atol=1e-12)
    arc = wrist_sweep_poses(CENTRE_M, 0.3, 0.4, 3, arc_deg=90.0, start_deg=-45.0)
    ends = [np.degrees(np.arctan2(*(p.position_m - CENTRE_M)[1::-1])) for p in arc]
    np.testing.assert_allclose(ends, [-45.0, 0.0, 45.0], atol=1e-9)
    with pytest.raises(ConfigError):
        wrist_sweep_poses(CENTRE_M, 0.3, 0.4, 0)


def test_fused_plane_extracts_onto_the_plane() -> None:
    intr = CameraIntrinsics(width=80, height=60, fx=70.0, fy=70.0, cx=40.0, cy=30.0)
    pose = CameraPose.look_at((0.15, 0.15, 0.6), (0.15, 0.15, 0.0))
    depth = np.full((60, 80), 0.6 - 0.1, np.float32)  # a plane at z = 0.1 seen from above
    vol = TSDFVolume((0.0, 0.0, 0.0), 0.3)
    vol.integrate(depth, intr, pose)
    cloud = vol.extract_cloud()
    assert len(cloud) > 100
    np.testing.assert_allclose(cloud.points_m[:, 2], 0.1, atol=1e-5)
    assert cloud.normals is not None
    np.testing.assert_allclose(cloud.normals[:, 2], 1.0, atol=1e-5)


@pytest.mark.render
def test_six_views_recover_a_sphere(gl: None) -> None:
    spec = mujoco.MjSpec()
    configure_visual(spec, 0.1, 3.0, INTR.width, INTR.height)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[RADIUS_M, 0, 0], pos=CENTRE_M.tolist())
    add_camera(spec.worldbody, "wrist", INTR, CameraPose.look_at((0.5, 0.5, 0.5), CENTRE_M))
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    vol = TSDFVolume(CENTRE_M - WORKSPACE_M / 2, WORKSPACE_M)
    with DepthCamera(model) as cam:
        for pose in wrist_sweep_poses(CENTRE_M, radius_m=0.3, height_m=0.3, n_views=6):
            frame = cam.capture(data, "wrist", pose)
            vol.integrate(frame.depth_m, frame.intrinsics, frame.pose)
    cloud = vol.extract_cloud()
    assert len(cloud) > 500
    centre, radius = _fit_sphere(cloud.points_m)
    assert abs(radius - RADIUS_M) < RADIUS_TOL_M
    np.testing.assert_allclose(centre, CENTRE_M, atol=RADIUS_TOL_M)
    outward = (cloud.points_m - centre) / np.linalg.norm(cloud.points_m - centre, axis=1, keepdims=True)
    assert cloud.normals is not None
    cosines = np.sum(outward * cloud.normals, axis=1)
    assert cosines.min() > 0.5 and np.median(cosines) > 0.98
    verts, faces, vnormals = vol.extract_mesh()
    assert len(faces) > 0
    # Grazing views leave a few voxel-scale bumps at the equator; the bulk sits on the sphere.
    off = np.abs(np.linalg.norm(verts - centre, axis=1) - radius)
    assert np.percentile(off, 95) < RADIUS_TOL_M and off.max() < 2 * vol.voxel_m
    assert np.median(np.sum((verts - centre) * vnormals, axis=1)) > 0
