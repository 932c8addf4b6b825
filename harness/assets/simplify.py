"""Simplify large meshes before decomposition, within a stated surface tolerance.

Real scans carry 16k+ faces. We simplify with manifold3d, which keeps the mesh a closed
manifold (quadric decimators such as fast-simplification leave non-manifold edges that break
volumes and SDF signs). A result is accepted only if its sampled two-sided Hausdorff distance to
the input is within `PipelineConfig.simplify_tolerance_m` (1 mm by default, below the 2F-85 pad
compliance and the depth camera's noise) and it keeps the volume within 2%; otherwise a finer
simplification is tried, and as a last resort the mesh is kept as it is.
"""

from __future__ import annotations

from dataclasses import dataclass

import igl
import manifold3d
import numpy as np
import trimesh

# Points sampled on each surface to estimate the Hausdorff distance.
HAUSDORFF_SAMPLES = 20000
# manifold3d tolerances tried, as fractions of the accepted deviation, coarsest first.
TOLERANCE_FRACTIONS = (0.5, 0.3, 0.15)
MAX_VOLUME_CHANGE_FRACTION = 0.02


@dataclass(frozen=True)
class SimplifyReport:
    input_faces: int
    output_faces: int
    hausdorff_m: float
    tolerance_m: float
    simplified: bool


def hausdorff_distance(a: trimesh.Trimesh, b: trimesh.Trimesh, samples: int = HAUSDORFF_SAMPLES) -> float:
    """Two-sided Hausdorff distance estimated from seeded surface samples (metres)."""
    pa = trimesh.sample.sample_surface(a, samples, seed=0)[0]
    pb = trimesh.sample.sample_surface(b, samples, seed=1)[0]
    d_ab = np.asarray(
        igl.point_mesh_squared_distance(
            np.asarray(pa), np.asarray(b.vertices), np.asarray(b.faces, np.int64)
        )[0]
    )
    d_ba = np.asarray(
        igl.point_mesh_squared_distance(
            np.asarray(pb), np.asarray(a.vertices), np.asarray(a.faces, np.int64)
        )[0]
    )
    return float(np.sqrt(max(d_ab.max(), d_ba.max())))


def simplify_mesh(
    mesh: trimesh.Trimesh, *, max_faces: int, tolerance_m: float
) -> tuple[trimesh.Trimesh, SimplifyReport]:
    """Return `mesh` simplified within `tolerance_m` if it has more than `max_faces` faces."""
    n = len(mesh.faces)
    unchanged = (mesh, SimplifyReport(n, n, 0.0, tolerance_m, simplified=False))
    if n <= max_faces:
        return unchanged
    solid = manifold3d.Manifold(
        manifold3d.Mesh(
            vert_properties=np.asarray(mesh.vertices, np.float32), tri_verts=np.asarray(mesh.faces, np.uint32)
        )
    )
    if solid.status() != manifold3d.Error.NoError:
        return unchanged
    for fraction in TOLERANCE_FRACTIONS:
        out = solid.simplify(tolerance_m * fraction).to_mesh()
        candidate = trimesh.Trimesh(
            vertices=np.asarray(out.vert_properties)[:, :3].astype(np.float64),
            faces=np.asarray(out.tri_verts, np.int64),
            process=False,
        )
        if not candidate.is_volume or len(candidate.faces) >= n:
            continue
        if abs(candidate.volume - mesh.volume) > MAX_VOLUME_CHANGE_FRACTION * abs(mesh.volume):
            continue
        error = hausdorff_distance(mesh, candidate)
        if error <= tolerance_m:
            return candidate, SimplifyReport(n, len(candidate.faces), error, tolerance_m, simplified=True)
    return unchanged
