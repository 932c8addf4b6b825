"""CoACD decomposition: deterministic for a fixed seed, and only MuJoCo-safe hulls survive."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
import trimesh

from harness.assets.config import PipelineConfig
from harness.assets.decompose import decompose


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


def test_timeout_retries_at_a_coarser_threshold() -> None:
    # A budget no CoACD run can meet: every attempt times out and the stated fallback is used.
    mesh = _l_shape()
    hulls, report = decompose(mesh, PipelineConfig(coacd_time_budget_s=0.01))
    assert report.attempts == 4 and report.threshold == pytest.approx(0.2, abs=0.01)
    assert report.fallback_convex_hull and len(hulls) == 1
