"""SDF grids follow the authors' layout and measure distance with the right sign."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from harness.assets.sdf import compute_sdf_grid, sample_surface, sdf_layout


@pytest.fixture(scope="module")
def sphere() -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=4, radius=0.04)


def test_grid_layout_matches_authors(sphere: trimesh.Trimesh) -> None:
    origin, step, counts = sdf_layout(np.asarray(sphere.bounds), samples_longest_axis=128, padding_m=0.03)
    assert step == pytest.approx((0.08 + 0.06) / 128, rel=1e-6)
    assert np.allclose(origin, -0.07, atol=1e-6)
    assert max(counts) in (128, 129)
    # The grid is built on that layout (at a coarser resolution here: the same arithmetic).
    grid = compute_sdf_grid(sphere, samples_longest_axis=32, padding_m=0.03)
    layout = sdf_layout(np.asarray(sphere.bounds), samples_longest_axis=32, padding_m=0.03)
    assert grid.shape == layout[2] and grid.step_m == layout[1] and np.allclose(grid.origin_m, layout[0])
    assert grid.values.dtype == np.float32


def test_values_match_analytic_sphere(sphere: trimesh.Trimesh) -> None:
    grid = compute_sdf_grid(sphere, samples_longest_axis=48, padding_m=0.03)
    pts = grid.points().reshape(-1, 3)
    analytic = np.linalg.norm(pts, axis=1) - 0.04
    # The icosphere is inscribed in the true sphere: faceting error under 0.3 mm.
    assert np.max(np.abs(grid.values.reshape(-1) - analytic)) < 3e-4
    assert grid.values.min() < -0.039  # the centre is inside, negative


def test_query_interpolates_between_samples(sphere: trimesh.Trimesh) -> None:
    grid = compute_sdf_grid(sphere, samples_longest_axis=64, padding_m=0.03)
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.06, 0.06, size=(500, 3))
    err = grid.query(pts) - (np.linalg.norm(pts, axis=1) - 0.04)
    assert np.max(np.abs(err)) < grid.step_m


def test_surface_samples_are_seeded_and_outward(sphere: trimesh.Trimesh) -> None:
    p1, n1 = sample_surface(sphere, 500, seed=0)
    p2, n2 = sample_surface(sphere, 500, seed=0)
    assert np.array_equal(p1, p2) and np.array_equal(n1, n2)
    assert np.all(np.einsum("ij,ij->i", p1, n1) > 0)
    assert np.allclose(np.linalg.norm(n1, axis=1), 1.0)
