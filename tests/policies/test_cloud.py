"""The one cloud implementation: back-projection with image normals, the fused-cloud path, table
removal from the observation's table height, voxel means."""

from __future__ import annotations

import numpy as np
import pytest

from policies.cloud import (
    TABLE_CLEARANCE_M,
    CloudError,
    depth_cloud,
    farthest_point_indices,
    image_normals,
    voxel_downsample,
)
from policies.observation import TABLE_TOP_Z, ObservationError, observation_cloud

WIDTH, HEIGHT, FOCAL, CAMERA_Z_M = 64, 48, 60.0, 0.5


def _intrinsics() -> np.ndarray:
    return np.array([[FOCAL, 0.0, WIDTH / 2.0], [0.0, FOCAL, HEIGHT / 2.0], [0.0, 0.0, 1.0]])


def _looking_down(tilt_deg: float = 0.0) -> np.ndarray:
    """World-from-camera (4, 4): OpenCV axes, optical axis down (-z), tilted about world x."""
    down = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])  # columns: x_c, y_c, z_c
    t = np.deg2rad(tilt_deg)
    tilt = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(t), -np.sin(t)], [0.0, np.sin(t), np.cos(t)]])
    tf = np.eye(4)
    tf[:3, :3] = tilt @ down
    tf[:3, 3] = [0.0, 0.0, CAMERA_Z_M]
    return tf


def _plane_depth(extrinsics: np.ndarray, normal: np.ndarray, offset_m: float) -> np.ndarray:
    """(H, W) float32 depth of the world plane normal . x = offset seen through pixel centres."""
    u, v = np.meshgrid(np.arange(WIDTH) + 0.5, np.arange(HEIGHT) + 0.5)
    rays = np.stack([(u - WIDTH / 2.0) / FOCAL, (v - HEIGHT / 2.0) / FOCAL, np.ones_like(u)], axis=-1)
    rotation, origin = extrinsics[:3, :3], extrinsics[:3, 3]
    # origin + t R r lies on the plane: t = (offset - n . origin) / (n . R r); depth = t (r_z = 1).
    return ((offset_m - normal @ origin) / ((rays @ rotation.T) @ normal)).astype(np.float32)


def test_back_projected_plane_is_planar_with_upward_normals() -> None:
    extrinsics = _looking_down()
    depth = _plane_depth(extrinsics, np.array([0.0, 0.0, 1.0]), 0.1)
    points, normals = observation_cloud(
        {"depth": depth, "intrinsics": _intrinsics(), "extrinsics": extrinsics}
    )
    assert points.shape == (WIDTH * HEIGHT, 3)
    np.testing.assert_allclose(points[:, 2], 0.1, atol=1e-6)
    np.testing.assert_allclose(normals, np.tile([0.0, 0.0, 1.0], (len(normals), 1)), atol=1e-5)
    # Pixel centres: the middle two columns straddle the optical axis symmetrically.
    assert abs(points[:, 0].mean()) < 1e-6


def test_tilted_view_of_a_tilted_plane_gives_its_normal_toward_the_camera() -> None:
    extrinsics = _looking_down(tilt_deg=20.0)
    normal = np.array([0.0, np.sin(0.3), np.cos(0.3)])
    depth = _plane_depth(extrinsics, normal, 0.08)
    points, normals, kept = depth_cloud(depth, _intrinsics(), extrinsics)
    assert kept.all()
    np.testing.assert_allclose(points @ normal, 0.08, atol=1e-6)
    np.testing.assert_allclose(normals @ normal, 1.0, atol=1e-5)


def test_table_pixels_and_invalid_depth_are_dropped() -> None:
    extrinsics = _looking_down()
    table = _plane_depth(extrinsics, np.array([0.0, 0.0, 1.0]), 0.0)
    depth = table.copy()
    depth[10:30, 20:40] = CAMERA_Z_M - 0.05  # a 5 cm tall block top
    depth[0, 0] = 0.0
    depth[1, 1] = np.nan
    points, normals = observation_cloud(
        {"depth": depth, "intrinsics": _intrinsics(), "extrinsics": extrinsics}
    )
    assert np.all(points[:, 2] >= TABLE_CLEARANCE_M)
    assert len(points) == 20 * 20  # the block top only; its silhouette keeps one-sided normals
    np.testing.assert_allclose(normals[:, 2], 1.0, atol=1e-5)


def test_fused_cloud_respects_mask_table_and_bad_rows() -> None:
    cloud = np.array(
        [[0.0, 0.0, 0.05], [0.1, 0.0, 0.05], [0.2, 0.0, 0.001], [np.nan, 0.0, 0.05], [0.0, 0.1, 0.0]]
    )
    normals = np.array([[0.0, 0.0, 2.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    mask = np.array([True, False, True, True, True])
    points, unit = observation_cloud({"cloud": cloud, "normals": normals, "cloud_mask": mask})
    np.testing.assert_array_equal(points, [[0.0, 0.0, 0.05]])
    np.testing.assert_allclose(unit, [[0.0, 0.0, 1.0]])  # renormalised


def test_observation_errors_name_what_is_missing() -> None:
    with pytest.raises(ObservationError, match="neither"):
        observation_cloud({"rgb": np.zeros((2, 2, 3))})
    with pytest.raises(ObservationError, match="intrinsics"):
        observation_cloud({"depth": np.ones((4, 4), np.float32), "extrinsics": np.eye(4)})
    with pytest.raises(ObservationError, match="cloud_mask"):
        observation_cloud(
            {"cloud": np.zeros((3, 3)), "normals": np.ones((3, 3)), "cloud_mask": np.ones(2, bool)}
        )


def test_voxel_downsample_averages_and_drops_cancelled_normals() -> None:
    points = np.array([[0.001, 0.001, 0.001], [0.002, 0.002, 0.002], [0.011, 0.0, 0.0], [0.012, 0.0, 0.0]])
    normals = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    p, n, first = voxel_downsample(points, normals, 0.005)
    np.testing.assert_allclose(p, [[0.0015, 0.0015, 0.0015]])
    np.testing.assert_allclose(n, [[0.0, 2**-0.5, 2**-0.5]])
    assert first.tolist() == [0]
    with pytest.raises(CloudError, match="voxel_m"):
        voxel_downsample(points, normals, 0.0)


def test_voxel_downsample_without_normals_keeps_every_voxel() -> None:
    points = np.array([[0.011, 0.0, 0.0], [0.001, 0.0, 0.0], [0.012, 0.0, 0.0]])
    p, n, first = voxel_downsample(points, None, 0.005)
    assert n is None
    np.testing.assert_allclose(p, [[0.001, 0.0, 0.0], [0.0115, 0.0, 0.0]])
    assert first.tolist() == [1, 0]


def test_table_removal_follows_the_observation_table_height() -> None:
    cloud = np.array([[0.0, 0.0, 0.702], [0.0, 0.0, 0.72], [0.0, 0.0, 0.004]])
    normals = np.tile([0.0, 0.0, 1.0], (3, 1))
    raised = {"cloud": cloud, "normals": normals, TABLE_TOP_Z: np.array([0.7], np.float32)}
    points, _ = observation_cloud(raised)
    np.testing.assert_allclose(points, [[0.0, 0.0, 0.72]])
    # Without the key the table top is z = 0, so only the point below the clearance goes.
    points, _ = observation_cloud({"cloud": cloud, "normals": normals})
    assert len(points) == 2


def test_isolated_pixel_has_no_normal_and_is_dropped() -> None:
    extrinsics = _looking_down()
    depth = np.zeros((HEIGHT, WIDTH), np.float32)
    depth[5, 5] = 0.4  # no neighbour along either image axis
    depth[20:23, 20:23] = 0.4  # a 3 x 3 patch: every pixel has neighbours
    points, _, kept = depth_cloud(depth, _intrinsics(), extrinsics)
    assert len(points) == 9 and not kept[5, 5]
    cam = np.zeros((HEIGHT, WIDTH, 3))
    normals, ok = image_normals(cam, depth > 0)
    assert not ok.any() and not normals.any()


def _brute_force_fps(points: np.ndarray, count: int) -> list[int]:
    chosen = [0]
    while len(chosen) < count:
        nearest = np.min(np.linalg.norm(points[:, None] - points[chosen][None], axis=2), axis=1)
        chosen.append(int(np.argmax(nearest)))
    return chosen


def test_farthest_points_match_the_definition_and_repeat_past_the_cloud() -> None:
    points = np.random.default_rng(5).normal(size=(200, 3))
    assert farthest_point_indices(points, 30).tolist() == _brute_force_fps(points, 30)
    assert farthest_point_indices(points.astype(np.float32), 30).tolist() == _brute_force_fps(points, 30)
    line = np.array([[0.0, 0, 0], [1.0, 0, 0], [3.0, 0, 0]])
    assert farthest_point_indices(line, 5).tolist() == [0, 2, 1, 0, 2]
    with pytest.raises(CloudError, match="P >= 1"):
        farthest_point_indices(np.zeros((0, 3)), 4)
