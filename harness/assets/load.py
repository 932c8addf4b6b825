"""Load a mesh file and check that it is a usable solid, in metres.

Every failure raises AssetError naming the file, the problem and the fix, so the CLI can print
one line and exit 2 instead of a traceback from deep inside trimesh.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np
import trimesh

from harness.assets.config import ScaleMode
from harness.errors import AssetError

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".glb", ".gltf", ".off")
# Graspable objects in metres have a largest extent in this range; outside it the unit is wrong.
MIN_EXTENT_M = 0.005
MAX_EXTENT_M = 1.0
# auto-scale picks the unit that brings the object closest (log scale) to this typical size.
TYPICAL_EXTENT_M = 0.1
# A mesh thinner than this fraction of its size in every direction is a plane, not a solid.
FLAT_RATIO = 1e-6
_UNIT_SCALES = {"m": 1.0, "cm": 0.01, "mm": 0.001}


def load_mesh_file(path: Path) -> trimesh.Trimesh:
    """Read any trimesh-readable mesh file as one triangle mesh (scenes are concatenated)."""
    source = str(path)
    if not path.exists():
        raise AssetError(source, "file does not exist", "check the path")
    if path.is_dir():
        raise AssetError(
            source, "is a folder, not a mesh file", "pass the files or use assets import on the folder"
        )
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise AssetError(
            source, f"'{path.suffix}' is not a mesh format", f"use one of {', '.join(MESH_SUFFIXES)}"
        )
    if path.stat().st_size == 0:
        raise AssetError(source, "file is empty", "re-export the mesh")
    logging.getLogger("trimesh").setLevel(logging.ERROR)
    try:
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises anything from ValueError to IndexError on junk
        raise AssetError(
            source, f"cannot be parsed as a mesh ({type(exc).__name__}: {exc})", "re-export it"
        ) from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise AssetError(
            source, "contains no triangle mesh (point cloud or empty scene?)", "export a surface mesh"
        )
    return loaded


def check_geometry(mesh: trimesh.Trimesh, source: str) -> None:
    """Refuse meshes with no triangles, non-finite coordinates or no volume to speak of."""
    vertices = np.asarray(mesh.vertices)
    faces = np.asarray(mesh.faces)
    if len(vertices) == 0 or len(faces) == 0:
        raise AssetError(source, "mesh has no triangles", "export a surface mesh, not points or lines")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise AssetError(source, "faces are not triangles", "triangulate the mesh on export")
    if not np.isfinite(vertices).all():
        bad = int((~np.isfinite(vertices)).any(axis=1).sum())
        raise AssetError(
            source, f"{bad} vertices have NaN or infinite coordinates", "repair or re-export the mesh"
        )
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise AssetError(source, "faces index vertices that do not exist", "re-export the mesh")
    extents = np.sort(vertices.max(axis=0) - vertices.min(axis=0))
    if extents[1] <= 0 or not np.any(mesh.area_faces > 0):
        raise AssetError(source, "mesh is degenerate (all points on a line or a point)", "export a 3-D solid")
    if extents[0] <= FLAT_RATIO * extents[2]:
        raise AssetError(
            source, "mesh is flat (all points on a plane), so it has no volume", "export a 3-D solid"
        )


def resolve_scale(extent_largest: float, scale: ScaleMode, source: str) -> float:
    """The factor that turns file units into metres, or an error saying which unit it looks like.

    Args:
        extent_largest: the mesh's largest bounding-box extent in file units.
        scale: a user factor, or "auto" to pick m, cm or mm by plausibility.
    """
    if scale != "auto":
        factor = float(scale)
        _check_extent(extent_largest * factor, source, explicit=factor != 1.0)
        return factor
    plausible = {
        unit: f for unit, f in _UNIT_SCALES.items() if MIN_EXTENT_M <= extent_largest * f <= MAX_EXTENT_M
    }
    if not plausible:
        _check_extent(extent_largest, source, explicit=False)
    best = min(plausible, key=lambda u: abs(math.log(extent_largest * plausible[u] / TYPICAL_EXTENT_M)))
    return plausible[best]


def _check_extent(extent_m: float, source: str, *, explicit: bool) -> None:
    if MIN_EXTENT_M <= extent_m <= MAX_EXTENT_M:
        return
    guesses = [
        f"{unit} (--scale {factor:g})"
        for unit, factor in _UNIT_SCALES.items()
        if MIN_EXTENT_M <= extent_m * factor <= MAX_EXTENT_M and factor != 1.0
    ]
    hint = (
        f"it looks like {' or '.join(guesses)}; or pass --scale auto" if guesses else "pass the right --scale"
    )
    if explicit:
        hint = "check --scale"
    raise AssetError(
        source,
        f"largest extent is {extent_m:g} m after scaling, outside [{MIN_EXTENT_M:g}, {MAX_EXTENT_M:g}] m",
        hint,
    )
