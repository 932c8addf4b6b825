"""Repair turns slightly broken meshes into closed, outward solids with the right volume."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from harness.assets.repair import repair_mesh
from harness.errors import AssetError


def test_clean_mesh_unchanged(box_mesh: trimesh.Trimesh) -> None:
    fixed, report = repair_mesh(box_mesh, "box")
    assert fixed.is_volume
    assert fixed.volume == pytest.approx(box_mesh.volume, rel=1e-12)
    assert report.output_faces == 12 and not report.remeshed


def test_unmerged_vertices_are_merged(box_mesh: trimesh.Trimesh) -> None:
    soup = trimesh.Trimesh(box_mesh.triangles.reshape(-1, 3), np.arange(36).reshape(-1, 3), process=False)
    assert not soup.is_watertight
    fixed, report = repair_mesh(soup, "soup")
    assert fixed.is_watertight and report.merged_vertices == 36 - 8


def test_inverted_mesh_turned_outward(box_mesh: trimesh.Trimesh) -> None:
    inverted = box_mesh.copy()
    inverted.invert()
    fixed, _ = repair_mesh(inverted, "inverted")
    assert fixed.volume == pytest.approx(box_mesh.volume)


def test_inconsistent_winding_fixed() -> None:
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.05)
    faces = sphere.faces.copy()
    faces[::7] = faces[::7, ::-1]
    broken = trimesh.Trimesh(sphere.vertices, faces, process=False)
    assert not broken.is_winding_consistent
    fixed, report = repair_mesh(broken, "sphere")
    assert fixed.is_volume and report.flipped_winding
    assert fixed.volume == pytest.approx(sphere.volume, rel=1e-9)


def test_small_hole_filled() -> None:
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.05)
    holed = trimesh.Trimesh(sphere.vertices, sphere.faces[1:], process=False)
    fixed, report = repair_mesh(holed, "holed")
    assert fixed.is_volume and report.filled_holes
    assert fixed.volume == pytest.approx(sphere.volume, rel=1e-9)


def test_sliver_pieces_removed(box_mesh: trimesh.Trimesh) -> None:
    sliver = trimesh.Trimesh([[1, 1, 1], [1.001, 1, 1], [1, 1.001, 1]], [[0, 1, 2]])
    joined = trimesh.Trimesh(
        np.concatenate([box_mesh.vertices, sliver.vertices]),
        np.concatenate([box_mesh.faces, sliver.faces + len(box_mesh.vertices)]),
        process=False,
    )
    fixed, report = repair_mesh(joined, "box+sliver")
    assert report.removed_pieces == 1 and fixed.volume == pytest.approx(box_mesh.volume)


def test_open_cup_falls_back_to_winding_remesh() -> None:
    # A box with its whole top missing: fill_holes may not close it
    # reliably, so the stated fallback (winding-number remesh) must yield a closed solid of similar size.
    cup = trimesh.creation.box((0.06, 0.06, 0.08))
    top = np.where(cup.face_normals[:, 2] > 0.9)[0]
    opened = trimesh.Trimesh(cup.vertices, np.delete(cup.faces, top, axis=0), process=False)
    fixed, report = repair_mesh(opened, "cup")
    assert fixed.is_volume
    assert report.filled_holes or report.remeshed
    assert np.allclose(fixed.extents, cup.extents, atol=0.003)


def test_nothing_but_slivers() -> None:
    tri = trimesh.Trimesh([[0, 0, 0], [1e-3, 0, 0], [0, 1e-3, 0]], [[0, 1, 2]])
    with pytest.raises(AssetError, match=r"slivers|fewer than 4"):
        repair_mesh(tri, "tri.obj")
