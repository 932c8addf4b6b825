"""`sample_grid` reads a grid in (X, Y, Z) order exactly as `SdfGrid.query` does."""

from __future__ import annotations

import numpy as np
import torch

from harness.assets.sdf import SdfGrid
from policies.learned.grid import normalised_coordinates, sample_grid


def test_trilinear_values_match_sdf_grid_query_on_a_non_cubic_grid() -> None:
    rng = np.random.default_rng(1)
    grid = SdfGrid(rng.normal(size=(7, 5, 9)).astype(np.float32), np.array([0.1, -0.2, 0.05]), 0.01)
    extent = (np.array(grid.shape) - 1) * grid.step_m
    # Points inside the grid and a few beyond it (both clamp to the border).
    points = grid.origin_m + rng.uniform(-0.1, 1.1, size=(200, 3)) * extent
    unit = normalised_coordinates(
        torch.from_numpy(points), torch.from_numpy(grid.origin_m), torch.from_numpy(extent)
    )
    volume = torch.from_numpy(grid.values.astype(np.float64))[None, None]
    got = sample_grid(volume, unit[None])[0, 0].numpy()
    np.testing.assert_allclose(got, grid.query(points), atol=1e-9)
