"""Jaws closing on a sphere's SDF grid: contacts where the geometry puts them, misses and overlaps."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from harness.assets.sdf import compute_sdf_grid
from harness.labels.jaws import SdfField, close_jaws, trace_first_hit

RADIUS_M = 0.03
MIN_STEP_M = 0.002
# Regula falsi on the trilinear field puts the crossing well inside a grid cell (0.9 mm here).
CONTACT_TOLERANCE_M = 3e-4


@pytest.fixture(scope="module")
def sphere() -> SdfField:
    mesh = trimesh.creation.icosphere(radius=RADIUS_M, subdivisions=4)
    return SdfField(compute_sdf_grid(mesh, samples_longest_axis=96, padding_m=0.03))


def test_jaws_meet_a_sphere_at_the_chord_ends(sphere: SdfField) -> None:
    """Lines at distance e from the centre cut the sphere at +-sqrt(r^2 - e^2)."""
    offsets = np.array([0.0, 0.01, 0.02, 0.025])
    centre = np.stack([np.zeros(4), offsets, np.zeros(4)], axis=1)
    axis = np.tile([1.0, 0.0, 0.0], (4, 1))
    closed, right, left = close_jaws(sphere, centre, axis, np.full(4, 0.085), MIN_STEP_M)
    half_chord = np.sqrt(RADIUS_M**2 - offsets**2)
    assert closed.all()
    np.testing.assert_allclose(right, half_chord, atol=CONTACT_TOLERANCE_M)
    np.testing.assert_allclose(left, -half_chord, atol=CONTACT_TOLERANCE_M)


def test_a_line_past_the_sphere_or_jaws_starting_inside_do_not_close(sphere: SdfField) -> None:
    centre = np.array([[0.0, 0.035, 0.0], [0.0, 0.0, 0.0]])
    axis = np.tile([1.0, 0.0, 0.0], (2, 1))
    closed, _, _ = close_jaws(sphere, centre, axis, np.array([0.085, 0.04]), MIN_STEP_M)
    assert not closed.any()  # missed; 4 cm opening inside a 6 cm sphere


def test_contacts_match_a_dense_raster_of_the_trilinear_field(sphere: SdfField) -> None:
    """Walk plus refinement put the right jaw's contact where a 0.05 mm raster of the trilinear
    field first crosses the surface (random lines; a grazing line may differ in whether it hits)."""
    rng = np.random.default_rng(0)
    n = 300
    centre = rng.uniform(-0.035, 0.035, (n, 3))
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    closed, right, _ = close_jaws(sphere, centre, axis, np.full(n, 0.085), MIN_STEP_M)
    steps = np.arange(0.0425, -0.0425, -5e-5)
    inside = sphere.trilinear(centre[:, None, :] + steps[:, None] * axis[:, None, :]) <= 0.0
    dense = inside.any(axis=1) & ~inside[:, 0] & ~inside[:, -1]
    entry = np.argmax(inside, axis=1)
    first = steps[entry]
    # The first inside run's length along the line: a walk may step over one shorter than its step.
    after = [row[i:] for row, i in zip(inside, entry, strict=True)]
    run = np.array([len(rest) if rest.all() else int(np.argmin(rest)) for rest in after])
    solid = run * 5e-5 > 2 * MIN_STEP_M
    assert (closed == dense)[solid | ~dense].mean() > 0.97
    both = closed & dense & solid
    assert both.sum() > 100
    np.testing.assert_allclose(right[both], first[both], atol=2e-4)


def test_a_walk_reports_where_it_entered_and_the_sample_before(sphere: SdfField) -> None:
    centre = np.zeros((1, 3))
    axis = np.array([[1.0, 0.0, 0.0]])
    hit, s_in, s_out = trace_first_hit(sphere, centre, axis, np.array([0.05]), np.array([-0.05]), MIN_STEP_M)
    assert hit[0] and s_out[0] > s_in[0]
    assert sphere.nearest(centre + s_in[0] * axis)[0] <= 0.0 < sphere.nearest(centre + s_out[0] * axis)[0]
