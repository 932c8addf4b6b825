"""Closed-mesh construction helpers shared by the procedural families.

Every surface here is built from rings of vertices joined into bands and closed by fan caps, so
the result is watertight and winding-consistent by construction, with no vertex merging,
triangulation library or randomness involved (shapely/earcut are not dependencies). Composites
go through manifold booleans, which are deterministic for identical inputs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

from harness.errors import AssetError

FloatArray = NDArray[np.float64]

#: Polygon count of a full turn for revolved surfaces: smooth enough for contact, few enough faces.
REVOLVE_SECTIONS = 48
#: Polygon count of swept tube cross-sections (handles, hooks, bananas).
TUBE_SECTIONS = 16


def tube(
    rings: ArrayLike, start_apex: ArrayLike | None = None, end_apex: ArrayLike | None = None
) -> trimesh.Trimesh:
    """Join rings into a closed surface: consecutive rings form bands, each end is a fan to an apex.

    `rings` is (n, m, 3): n >= 2 rings of m >= 3 points each, point j of every ring belonging to
    the same longitudinal line. Each end ring must be star-shaped about its apex (default: the
    ring's centroid, which gives a flat cap for a planar convex or star ring). Orientation is
    fixed afterwards so the volume is positive.
    """
    r = np.asarray(rings, dtype=np.float64)
    if r.ndim != 3 or r.shape[0] < 2 or r.shape[1] < 3 or r.shape[2] != 3:
        raise ValueError(f"rings must have shape (n>=2, m>=3, 3), got {r.shape}")
    n, m, _ = r.shape
    first = r[0].mean(axis=0) if start_apex is None else np.asarray(start_apex, dtype=np.float64)
    last = r[-1].mean(axis=0) if end_apex is None else np.asarray(end_apex, dtype=np.float64)
    vertices = np.vstack([r.reshape(-1, 3), first[None, :], last[None, :]])

    i = np.arange(n - 1)[:, None]
    j = np.arange(m)[None, :]
    a = i * m + j
    b = i * m + (j + 1) % m
    c = a + m
    d = b + m
    bands = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    ring0 = np.arange(m)
    ring_last = (n - 1) * m + np.arange(m)
    s, e = n * m, n * m + 1
    cap0 = np.stack([np.full(m, s), np.roll(ring0, -1), ring0], -1)
    cap1 = np.stack([np.full(m, e), ring_last, np.roll(ring_last, -1)], -1)
    faces = np.concatenate([bands, cap0, cap1]).astype(np.int64)
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def circle(radius: float, sections: int) -> FloatArray:
    """(sections, 2) points of a circle, counter-clockwise, starting on +x."""
    phi = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    return radius * np.stack([np.cos(phi), np.sin(phi)], axis=-1)


def revolve(
    profile: ArrayLike, z_start: float, z_end: float, sections: int = REVOLVE_SECTIONS
) -> trimesh.Trimesh:
    """Solid of revolution about +z of a (k, 2) (radius, z) profile whose ends close on the axis.

    The profile lists only the off-axis points (radius > 0) in order; the surface closes at
    (0, 0, z_start) before the first and (0, 0, z_end) after the last. Why not
    trimesh.creation.revolve: this keeps the poles as single vertices and shares `tube`'s
    orientation handling.
    """
    p = np.asarray(profile, dtype=np.float64)
    if np.any(p[:, 0] <= 0):
        raise ValueError("revolve profile radii must be positive; the poles are added by z_start/z_end")
    ring = circle(1.0, sections)
    rings = np.concatenate(
        [p[:, None, :1] * ring[None, :, :], np.broadcast_to(p[:, None, 1:], (len(p), sections, 1))], axis=-1
    )
    return tube(rings, start_apex=(0.0, 0.0, z_start), end_apex=(0.0, 0.0, z_end))


def sweep_planar(
    path: ArrayLike, radii: ArrayLike, section: ArrayLike | None = None, tip_m: float = 0.0
) -> trimesh.Trimesh:
    """Tube along a path in the xz-plane: ring i is `section` scaled by radii[i], normal to the path.

    `path` is (n, 3) with y == 0 and `radii` is (n,). `section` is an (m, 2) unit cross-section in
    (in-plane normal, y) coordinates (default: a TUBE_SECTIONS-gon). A planar path has the constant
    binormal +y, so the frame never twists. Ends are closed by apexes pushed `tip_m` beyond the
    path ends along the tangent (0: flat caps).
    """
    pts = np.asarray(path, dtype=np.float64)
    rad = np.asarray(radii, dtype=np.float64)
    sec = circle(1.0, TUBE_SECTIONS) if section is None else np.asarray(section, dtype=np.float64)
    tangent = np.gradient(pts, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack([tangent[:, 2], np.zeros(len(pts)), -tangent[:, 0]], axis=-1)
    binormal = np.array([0.0, 1.0, 0.0])
    rings = pts[:, None, :] + rad[:, None, None] * (
        sec[None, :, :1] * normal[:, None, :] + sec[None, :, 1:] * binormal[None, None, :]
    )
    return tube(rings, pts[0] - tip_m * tangent[0], pts[-1] + tip_m * tangent[-1])


def union(parts: Sequence[trimesh.Trimesh], source: str) -> trimesh.Trimesh:
    """Boolean union through manifold3d, without internal voids; AssetError naming `source` if empty.

    Overlapping faceted parts (e.g. several knobs on a sphere) can enclose tiny pockets; those come
    back as extra inward-facing shells, which are dropped so the object is solid. A second
    outward-facing shell is kept and left for `finish` to reject.
    """
    result = trimesh.boolean.union(list(parts), engine="manifold")
    if not isinstance(result, trimesh.Trimesh) or len(result.faces) == 0:
        raise AssetError(source, "boolean union produced no mesh", "check the part placement overlaps")
    if result.body_count > 1:
        solids = [body for body in result.split(only_watertight=False) if body.volume > 0]
        if len(solids) == 1:
            return solids[0]
    return result


def finish(mesh: trimesh.Trimesh, source: str) -> trimesh.Trimesh:
    """Centre the bounding box on the origin and check the mesh is a single closed positive solid.

    Raises AssetError naming `source` (the family) when the mesh is not watertight, not
    winding-consistent, has non-positive volume or splits into several bodies, so a bad
    parameter range fails at build time rather than inside the simulator.
    """
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    problems = []
    if not mesh.is_watertight:
        problems.append("not watertight")
    if not mesh.is_winding_consistent:
        problems.append("winding not consistent")
    if not mesh.volume > 0:
        problems.append(f"volume {mesh.volume:.3g} is not positive")
    if mesh.body_count != 1:
        problems.append(f"{mesh.body_count} separate bodies")
    if problems:
        raise AssetError(
            source, "mesh is " + ", ".join(problems), "keep the parameters inside the family's ranges"
        )
    return mesh


def scale_to_extents(mesh: trimesh.Trimesh, extents_m: ArrayLike) -> trimesh.Trimesh:
    """Scale each axis so the bounding box has exactly `extents_m` (3,): an affine map, so a valid
    solid stays valid and the volume / convex-hull ratio is unchanged."""
    target = np.asarray(extents_m, dtype=np.float64)
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    mesh.apply_transform(np.diag(np.append(target / mesh.extents, 1.0)))
    return mesh
