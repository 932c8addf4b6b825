"""Simplification keeps large meshes within the stated tolerance and leaves small ones alone."""

from __future__ import annotations

import pytest
import trimesh

from harness.assets.simplify import hausdorff_distance, simplify_mesh


def test_small_mesh_untouched(box_mesh: trimesh.Trimesh) -> None:
    out, report = simplify_mesh(box_mesh, max_faces=1000, tolerance_m=0.001)
    assert out is box_mesh and not report.simplified


def test_dense_sphere_simplified_within_tolerance() -> None:
    dense = trimesh.creation.icosphere(subdivisions=6, radius=0.05)  # 81920 faces
    out, report = simplify_mesh(dense, max_faces=4000, tolerance_m=0.001)
    assert report.simplified and len(out.faces) < len(dense.faces) / 4
    assert out.is_volume
    assert hausdorff_distance(dense, out) <= 0.001
    assert out.volume == pytest.approx(dense.volume, rel=0.02)


def test_hausdorff_of_offset_sphere() -> None:
    a = trimesh.creation.icosphere(subdivisions=4, radius=0.05)
    b = a.copy()
    b.apply_translation((0.002, 0, 0))
    assert hausdorff_distance(a, b) == pytest.approx(0.002, abs=2e-4)
