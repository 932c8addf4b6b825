"""Scene labels on hand-made scenes: the table and a neighbour block grasps; graspness."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from harness.assets.sdf import compute_sdf_grid, sample_surface
from harness.labels.jaws import SdfField
from harness.labels.object_labels import LabelConfig, ObjectLabels, build_object_labels
from harness.labels.scene_labels import SceneLabelConfig, SceneLabels, scene_labels
from harness.scene.spec import PlacedObject, SceneSpec
from policies.gripper import ROBOTIQ_2F85

BOX_M = (0.04, 0.04, 0.08)
CONFIG = SceneLabelConfig()


@pytest.fixture(scope="module")
def box() -> tuple[ObjectLabels, SdfField]:
    mesh = trimesh.creation.box(BOX_M)
    sdf = compute_sdf_grid(mesh, samples_longest_axis=96, padding_m=0.03)
    points, _ = sample_surface(mesh, 4096)
    return build_object_labels(sdf, points, LabelConfig(n_points=48)), SdfField(sdf)


def _scene(*positions: tuple[float, float]) -> SceneSpec:
    objects = []
    for k, (x, y) in enumerate(positions):
        pose = np.eye(4)
        pose[:3, 3] = (x, y, BOX_M[2] / 2.0)  # standing on the table top (z = 0)
        objects.append(PlacedObject.from_transform(f"box{k}", "box", pose))
    return SceneSpec(objects=tuple(objects))


def _labels(box: tuple[ObjectLabels, SdfField], *positions: tuple[float, float]) -> SceneLabels:
    return scene_labels(_scene(*positions), {"box": box[0]}, {"box": box[1]}, CONFIG)


def test_the_table_blocks_grasps_from_below(box: tuple[ObjectLabels, SdfField]) -> None:
    labels = _labels(box, (0.0, 0.0))
    grasps, blocked = labels.grasps[0], labels.blocked[0]
    from_below = grasps.rotation[:, 2, 0] > 0.5  # approach pointing up
    assert np.any(from_below) and np.all(blocked[from_below])
    from_above = grasps.rotation[:, 2, 0] < -0.9
    assert np.any(from_above & ~blocked)


def test_a_close_neighbour_blocks_more_grasps_than_a_far_one(box: tuple[ObjectLabels, SdfField]) -> None:
    """A box 1 cm beside the first leaves no room for a finger on that side; one 60 cm away (beyond the palm
    and the approach volume) none."""
    alone = _labels(box, (0.0, 0.0)).blocked[0]
    far = _labels(box, (0.0, 0.0), (0.6, 0.0)).blocked[0]
    near = _labels(box, (0.0, 0.0), (0.05, 0.0))
    np.testing.assert_array_equal(alone, far)
    assert near.blocked[0].sum() > alone.sum()
    grasps = near.grasps[0]
    # Grasps closing along x low on the box: the +x finger's outer face passes the neighbour's
    # face at x = 3 cm (a box face is 2 cm from the first box's centre) by more than a millimetre.
    closing_x = np.abs(grasps.rotation[:, 0, 1]) > 0.999
    low = grasps.translation[:, 2] < 0.05
    outer = grasps.translation[:, 0] + grasps.width_m / 2.0 + ROBOTIQ_2F85.pad_thickness_m
    enters = closing_x & low & (outer > 0.03 + 2 * CONFIG.collision_tolerance_m)
    assert np.any(enters) and np.all(near.blocked[0][enters])
    assert np.all(near.blocked[0] >= alone)  # a neighbour only ever removes grasps


def test_graspness_is_a_normalised_share_higher_at_face_centres(box: tuple[ObjectLabels, SdfField]) -> None:
    labels = _labels(box, (0.0, 0.0))
    points, owners, graspness = labels.graspness()
    assert np.all((graspness >= 0.0) & (graspness <= 1.0)) and graspness.max() == 1.0
    assert np.all(owners == 0)
    local = points - np.array([0.0, 0.0, BOX_M[2] / 2.0])
    # Distance to the nearest box edge: 0 on an edge, half a face's side at a face centre.
    depth_in = np.sort(np.asarray(BOX_M) / 2.0 - np.abs(local), axis=1)[:, 1]
    central, edge = depth_in > 0.012, depth_in < 0.004
    assert graspness[central].mean() > graspness[edge].mean()


def test_observed_points_take_their_nearest_label_point(box: tuple[ObjectLabels, SdfField]) -> None:
    labels = _labels(box, (0.0, 0.0))
    points, _, graspness = labels.graspness()
    cloud = np.vstack([points[:5] + 1e-4, [[0.5, 0.5, 0.0]]])
    instance = np.array([0, 0, 0, 0, 0, -1])
    transferred = labels.transfer_graspness(cloud, instance, CONFIG)
    np.testing.assert_allclose(transferred[:5], graspness[:5])
    assert transferred[5] == 0.0
