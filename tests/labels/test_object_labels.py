"""Object labels against hand-computed friction requirements, collisions and the label grid."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from harness.assets.sdf import compute_sdf_grid, sample_surface
from harness.labels.jaws import SdfField
from harness.labels.object_labels import LabelConfig, build_object_labels, judge_grasps
from harness.labels.views import GRASPNET_VIEWS, fibonacci_views, grasp_rotations, label_angles
from policies.gripper import ROBOTIQ_2F85

CONFIG = LabelConfig()
H = ROBOTIQ_2F85.contact_h_m
# Contact positions are refined to well under a millimetre.
WIDTH_TOLERANCE_M = 0.001


_FIELDS: dict[str, SdfField] = {}


def _field(mesh: trimesh.Trimesh) -> SdfField:
    """The SDF field of a test mesh, computed once per mesh (a 128-sample grid costs seconds)."""
    key = mesh.identifier_hash
    if key not in _FIELDS:
        _FIELDS[key] = SdfField(compute_sdf_grid(mesh, samples_longest_axis=128, padding_m=0.03))
    return _FIELDS[key]


def _frame(approach: np.ndarray, closing: np.ndarray) -> np.ndarray:
    a, c = approach / np.linalg.norm(approach), closing / np.linalg.norm(closing)
    return np.stack([a, c, np.cross(a, c)], axis=1)


def _judge(
    field: SdfField, line_centre: np.ndarray, rotation: np.ndarray, depth: float
) -> tuple[float, float]:
    """Label one grasp given the centre of its contact line (t = centre - (d - h/2) a)."""
    t = line_centre - (depth - H / 2.0) * rotation[:, 0]
    mu, width = judge_grasps(field, t[None], rotation[None], np.array([depth]), CONFIG)
    return float(mu[0]), float(width[0])


BOX = trimesh.creation.box((0.05, 0.05, 0.08))


@pytest.mark.parametrize(("tilt_deg", "expected_mu"), [(0.0, 0.1), (20.0, 0.4), (40.0, 0.9)])
def test_box_grasp_needs_tan_of_its_tilt(tilt_deg: float, expected_mu: float) -> None:
    """Top-down across the box's x faces, the closing axis turned by alpha about the vertical: the
    contact normals meet the closing line at alpha, so mu >= tan(alpha) (0.364 -> 0.4, 0.839 -> 0.9)."""
    alpha = math.radians(tilt_deg)
    closing = np.array([math.cos(alpha), math.sin(alpha), 0.0])
    approach = np.array([0.0, 0.0, -1.0])
    mu, width = _judge(_field(BOX), np.array([0.0, 0.0, 0.02]), _frame(approach, closing), 0.02)
    assert mu == pytest.approx(expected_mu)
    if expected_mu > 0:
        assert math.tan(alpha) <= mu + 1e-9
        assert width == pytest.approx(0.05 / math.cos(alpha) + CONFIG.width_margin_m, abs=WIDTH_TOLERANCE_M)


@pytest.mark.parametrize(("offset_m", "expected_mu"), [(0.0, 0.1), (0.01, 0.4), (0.02, 0.9), (0.025, 0.0)])
def test_sphere_grasp_off_the_centre_needs_tan_of_the_contact_angle(
    offset_m: float, expected_mu: float
) -> None:
    """A line at distance e from a sphere's centre meets its normals at asin(e / r), so mu = tan of it:
    1 cm of 3 cm -> 0.354, 2 cm -> 0.894, 2.5 cm -> 1.51 (beyond the grid)."""
    sphere = trimesh.creation.icosphere(radius=0.03, subdivisions=4)
    rotation = _frame(np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]))
    centre = np.array([0.0, 0.0, 0.0]) + offset_m * rotation[:, 2]
    mu, _ = _judge(_field(sphere), centre, rotation, 0.02)
    assert mu == pytest.approx(expected_mu)


def test_too_wide_or_missed_objects_are_no_grasp() -> None:
    wide = trimesh.creation.box((0.10, 0.05, 0.05))
    rotation = _frame(np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]))
    assert _judge(_field(wide), np.zeros(3), rotation, 0.02)[0] == 0.0  # wider than the 85 mm stroke
    assert _judge(_field(BOX), np.array([0.0, 0.0, 0.06]), rotation, 0.02)[0] == 0.0  # line above the box


def test_fingers_that_reach_a_wider_base_collide() -> None:
    """A 5 cm block on a 12 cm plinth: fingertips 4 cm down enter the plinth; 1 cm down they do not."""
    top = trimesh.creation.box((0.05, 0.05, 0.03))
    top.apply_translation((0.0, 0.0, 0.03))
    plinth = trimesh.creation.box((0.12, 0.12, 0.03))
    stepped = trimesh.boolean.union([top, plinth], engine="manifold")
    field = _field(stepped)
    rotation = _frame(np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]))
    t = np.array([0.0, 0.0, 0.045])
    for depth, expected in ((0.01, 0.1), (0.04, 0.0)):
        mu, _ = judge_grasps(field, t[None], rotation[None], np.array([depth]), CONFIG)
        assert float(mu[0]) == pytest.approx(expected), depth


def test_label_grid_matches_graspnet() -> None:
    views = fibonacci_views()
    assert views.shape == (GRASPNET_VIEWS, 3)
    np.testing.assert_allclose(np.linalg.norm(views, axis=1), 1.0)
    rotations = grasp_rotations(-views, label_angles())
    assert rotations.shape == (300, 12, 3, 3)
    gram = np.einsum("vaji,vajk->vaik", rotations, rotations)
    np.testing.assert_allclose(gram, np.broadcast_to(np.eye(3), gram.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rotations), 1.0)
    np.testing.assert_allclose(rotations[:, 0, :, 0], -views)  # approach = -view
    assert np.all(rotations[:, 0, 2, 1] == 0.0)  # angle 0: the closing axis is horizontal


def test_dense_labels_of_a_box_hold_good_grasps_and_are_deterministic() -> None:
    sdf = compute_sdf_grid(BOX, samples_longest_axis=128, padding_m=0.03)
    points, _ = sample_surface(BOX, 4096)
    config = LabelConfig(n_points=3)
    first = build_object_labels(sdf, points, config)
    second = build_object_labels(sdf, points, config)
    assert first.mu.shape == (3, 300, 12, 4) and first.width_m.shape == first.mu.shape
    np.testing.assert_array_equal(first.mu, second.mu)
    counts = first.counts_per_mu()
    assert counts.get(0.1, 0) > 0 and 0.0 in counts
    valid = first.mu > 0
    assert np.all(first.width_m[valid] > 0) and np.all(first.width_m[~valid] == 0)
    assert float(first.width_m.max()) <= ROBOTIQ_2F85.max_width_m + 1e-3
