"""Loading and validation: every kind of bad input gets its own clear AssetError."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from harness.assets.load import check_geometry, load_mesh_file, resolve_scale
from harness.errors import AssetError


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(AssetError, match="does not exist"):
        load_mesh_file(tmp_path / "nope.obj")


def test_folder_is_not_a_mesh(tmp_path: Path) -> None:
    with pytest.raises(AssetError, match="is a folder"):
        load_mesh_file(tmp_path)


def test_wrong_format_lists_valid_ones(tmp_path: Path) -> None:
    path = tmp_path / "notes.txt"
    path.write_text("hello")
    with pytest.raises(AssetError, match=r"not a mesh format.*\.obj"):
        load_mesh_file(path)


def test_empty_file(tmp_path: Path) -> None:
    path = tmp_path / "empty.obj"
    path.write_bytes(b"")
    with pytest.raises(AssetError, match="empty"):
        load_mesh_file(path)


def test_obj_with_no_faces(tmp_path: Path) -> None:
    path = tmp_path / "points.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(AssetError, match=r"no triangle mesh|no triangles"):
        check_geometry(load_mesh_file(path), str(path))


def test_binary_garbage(tmp_path: Path) -> None:
    path = tmp_path / "junk.stl"
    path.write_bytes(np.random.default_rng(0).bytes(300))
    with pytest.raises(AssetError, match=str(path.name)):
        check_geometry(load_mesh_file(path), str(path))


def test_non_finite_vertices(box_mesh: trimesh.Trimesh) -> None:
    v = box_mesh.vertices.copy()
    v[0, 0] = np.nan
    with pytest.raises(AssetError, match="NaN or infinite"):
        check_geometry(trimesh.Trimesh(v, box_mesh.faces, process=False), "box.obj")


def test_degenerate_collinear() -> None:
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], float)
    f = np.array([[0, 1, 2], [1, 2, 3]])
    with pytest.raises(AssetError, match="degenerate"):
        check_geometry(trimesh.Trimesh(v, f, process=False), "line.obj")


def test_error_message_names_file_problem_and_fix(tmp_path: Path) -> None:
    path = tmp_path / "empty.stl"
    path.write_bytes(b"")
    with pytest.raises(AssetError) as info:
        load_mesh_file(path)
    text = str(info.value)
    assert str(path) in text and "Fix:" in text and "\n" not in text


@pytest.mark.parametrize(
    ("extent", "expected"),
    [(0.12, 1.0), (120.0, 0.001), (12.0, 0.01), (250.0, 0.001), (0.02, 1.0)],
)
def test_auto_scale_picks_plausible_unit(extent: float, expected: float) -> None:
    assert resolve_scale(extent, "auto", "m.obj") == expected


def test_millimetre_mesh_refused_with_hint() -> None:
    with pytest.raises(AssetError, match=r"mm \(--scale 0.001\).*--scale auto"):
        resolve_scale(120.0, 1.0, "mug_mm.stl")


def test_explicit_scale_checked() -> None:
    with pytest.raises(AssetError, match="check --scale"):
        resolve_scale(0.1, 100.0, "x.obj")
    assert resolve_scale(100.0, 0.001, "x.obj") == 0.001


def test_absurd_size_has_no_unit_guess() -> None:
    with pytest.raises(AssetError, match="pass the right --scale"):
        resolve_scale(1e9, "auto", "planet.obj")
