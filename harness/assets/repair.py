"""Clean a mesh into a closed, outward-facing solid that volumes, inertia and SDFs can trust.

Steps: merge duplicate vertices, drop degenerate and duplicate faces, drop tiny disconnected
slivers, fix winding and normals, fill holes. If the mesh is still open after that (missing
patches, not just small holes), it is rebuilt as the 0.5 level set of its generalised winding
number on a grid of 1/96 of its largest extent: the winding number tells inside from outside
even through holes, so the result is the solid the surface meant, not a hollow shell. That is
the stated fallback; its surface error is about half a grid step (0.5 mm for a 10 cm object).
"""

from __future__ import annotations

from dataclasses import dataclass

import igl
import numpy as np
import trimesh
from skimage.measure import marching_cubes

from harness.errors import AssetError

# Disconnected pieces with fewer faces than this, or less than this share of the area, are slivers.
SLIVER_MAX_FACES = 10
SLIVER_MAX_AREA_FRACTION = 0.01
# Vertices closer than this fraction of the largest extent are merged.
MERGE_TOLERANCE_FRACTION = 1e-6
# Winding-number remeshing fallback: grid samples on the longest axis, and margin in samples.
REMESH_SAMPLES_LONGEST_AXIS = 96
REMESH_MARGIN_SAMPLES = 2


@dataclass(frozen=True)
class RepairReport:
    """What repair changed, for `assets show` and for honest reporting."""

    input_faces: int
    output_faces: int
    merged_vertices: int
    removed_faces: int
    removed_pieces: int
    flipped_winding: bool
    filled_holes: bool
    remeshed: bool
    input_watertight: bool


def repair_mesh(mesh: trimesh.Trimesh, source: str) -> tuple[trimesh.Trimesh, RepairReport]:
    """Return a watertight, winding-consistent, outward-facing copy of `mesh`, or raise AssetError."""
    input_faces = len(mesh.faces)
    input_watertight = bool(mesh.is_watertight)
    m = trimesh.Trimesh(
        vertices=np.asarray(mesh.vertices, dtype=np.float64), faces=np.asarray(mesh.faces), process=False
    )
    n_vertices = len(m.vertices)
    extent = float(np.max(m.extents))
    m.merge_vertices(digits_vertex=max(0, int(-np.floor(np.log10(extent * MERGE_TOLERANCE_FRACTION)))))
    merged = n_vertices - len(m.vertices)
    m.update_faces(m.nondegenerate_faces(height=extent * 1e-9))
    m.update_faces(m.unique_faces())
    m.remove_unreferenced_vertices()
    removed_pieces = 0
    pieces = m.split(only_watertight=False)
    if len(pieces) > 1:
        total_area = float(m.area)
        keep = [
            p
            for p in pieces
            if len(p.faces) >= SLIVER_MAX_FACES and p.area >= SLIVER_MAX_AREA_FRACTION * total_area
        ]
        removed_pieces = len(pieces) - len(keep)
        if not keep:
            raise AssetError(source, "mesh is only slivers after cleaning", "export the solid object")
        m = _concatenate(keep)
    if len(m.faces) < 4:
        raise AssetError(
            source, "fewer than 4 valid triangles after removing degenerate faces", "re-export it"
        )
    was_consistent = bool(m.is_winding_consistent)
    trimesh.repair.fix_winding(m)
    filled = False
    if not m.is_watertight:
        filled = bool(trimesh.repair.fill_holes(m))
    remeshed = False
    if not m.is_watertight or not m.is_winding_consistent:
        m = _winding_remesh(m, source)
        remeshed = True
    # Only the whole mesh is turned outward: an inner shell facing in is a real cavity.
    with np.errstate(invalid="ignore", divide="ignore"):
        if m.volume < 0:
            m.invert()
        closed = bool(m.is_volume)
    if not closed:
        raise AssetError(
            source, "mesh cannot be made into a closed solid", "close its holes in a mesh editor"
        )
    removed = input_faces - len(m.faces) if not remeshed else 0
    return m, RepairReport(
        input_faces=input_faces,
        output_faces=len(m.faces),
        merged_vertices=int(merged),
        removed_faces=int(max(removed, 0)),
        removed_pieces=int(removed_pieces),
        flipped_winding=not was_consistent,
        filled_holes=filled,
        remeshed=remeshed,
        input_watertight=input_watertight,
    )


def _winding_remesh(mesh: trimesh.Trimesh, source: str) -> trimesh.Trimesh:
    """Rebuild an open mesh as the 0.5 level set of its generalised winding number."""
    pitch = float(np.max(mesh.extents)) / REMESH_SAMPLES_LONGEST_AXIS
    lo = np.asarray(mesh.bounds[0]) - REMESH_MARGIN_SAMPLES * pitch
    counts = (
        np.ceil((np.asarray(mesh.bounds[1]) + REMESH_MARGIN_SAMPLES * pitch - lo) / pitch).astype(int) + 1
    )
    axes = [lo[i] + pitch * np.arange(counts[i]) for i in range(3)]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    winding = igl.fast_winding_number(
        np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64), points
    )
    field = np.abs(np.asarray(winding)).reshape(tuple(counts))
    if field.max() <= 0.5:
        raise AssetError(source, "open mesh encloses no volume", "close its holes in a mesh editor")
    verts, faces, _, _ = marching_cubes(field, level=0.5, spacing=(pitch, pitch, pitch))
    rebuilt = trimesh.Trimesh(verts + lo, faces[:, ::-1], process=True)
    trimesh.repair.fix_normals(rebuilt)
    pieces = rebuilt.split(only_watertight=True)
    if len(pieces) == 0:
        raise AssetError(source, "open mesh encloses no volume", "close its holes in a mesh editor")
    return max(pieces, key=lambda p: p.volume)


def _concatenate(pieces: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    if len(pieces) == 1:
        return pieces[0]
    joined = trimesh.util.concatenate(pieces)
    assert isinstance(joined, trimesh.Trimesh)
    return joined
