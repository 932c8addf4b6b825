"""CoACD decomposition: deterministic for a fixed seed, and only MuJoCo-safe hulls survive."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
import trimesh

from harness.assets.config import PipelineConfig
from harness.assets.decompose import decompose
from harness.errors import AssetError


def _l_shape() -> trimesh.Trimesh:
    a = trimesh.creation.box((0.08, 0.02, 0.02))
    b = trimesh.creation.box((0.02, 0.06, 0.02))
    b.apply_translation((0.03, 0.04, 0.0))
    return trimesh.boolean.union([a, b], engine="manifold")


def _digest(hulls: list[tuple[np.ndarray, np.ndarray]]) -> str:
    h = hashlib.sha1()
    for v, f in hulls:
        h.update(np.ascontiguousarray(v).tobytes())
        h.update(np.ascontiguousarray(f).tobytes())
    return h.hexdigest()


def test_fixed_seed_is_bit_identical() -> None:
    mesh = _l_shape()
    first, _ = decompose(mesh, PipelineConfig())
    second, _ = decompose(mesh, PipelineConfig())
    assert _digest(first) == _digest(second)


def test_l_shape_needs_two_hulls_that_cover_it() -> None:
    hulls, report = decompose(_l_shape(), PipelineConfig())
    assert report.hull_count == len(hulls) >= 2
    assert report.inflation >= 0.99  # hulls cover the solid
    assert report.inflation < 1.3
    for v, _ in hulls:
        assert trimesh.Trimesh(v).convex_hull.volume > 0


def test_convex_box_is_one_hull(box_mesh: trimesh.Trimesh) -> None:
    _, report = decompose(box_mesh, PipelineConfig())
    assert report.hull_count == 1 and report.inflation == np.float64(report.inflation)
    assert abs(report.inflation - 1.0) < 0.01


def test_slow_runs_are_flagged_not_redone() -> None:
    # A budget no CoACD run can meet: the result is still the configured threshold's, flagged.
    mesh = _l_shape()
    hulls, report = decompose(mesh, PipelineConfig(coacd_time_budget_s=0.001))
    reference, _ = decompose(mesh, PipelineConfig())
    assert report.over_budget and report.attempts == 1 and report.threshold == 0.05
    assert not report.fallback_convex_hull
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(hulls, reference, strict=True))


def test_time_limit_stops_the_import_naming_a_threshold() -> None:
    with pytest.raises(AssetError, match=r"did not finish within .* --coacd-threshold"):
        decompose(_l_shape(), PipelineConfig(coacd_time_limit_s=0.01), "ell.stl")
