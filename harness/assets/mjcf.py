"""Turn an object's convex hulls and physical properties into a MuJoCo body, through MjSpec.

Hulls are collision shapes only. The body's mass, centre of mass and inertia come from
`PhysicalProperties` (integrated over the true mesh) as an explicit inertial, because MuJoCo's own
mesh inertia would integrate the hulls, whose union is far heavier than a concave object.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from harness.assets.physics import PhysicalProperties
from harness.errors import AssetError
from harness.sim.options import SimOptions

logger = logging.getLogger(__name__)

# A hull thinner than this along its thinnest principal axis is a sliver that qhull reports as
# "coplanar vertices" and MuJoCo refuses to compile; it carries no collision volume, so it is skipped.
MIN_HULL_THICKNESS_M = 1e-5
MIN_HULL_VERTICES = 4
# Mesh inertia is never used (the body has an explicit inertial), but MuJoCo still computes it to
# centre the mesh; "shell" works for tiny CoACD parts (where "convex" fails with "mesh volume is too
# small") and for open visual surfaces.
_MESH_INERTIA = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
# Geom groups, so renderers can show the true surface (2) or the collision hulls (3).
VISUAL_GROUP = 2
COLLISION_GROUP_WITH_VISUAL = 3
COLLISION_GROUP = 0
DEFAULT_RGBA = (0.8, 0.5, 0.3, 1.0)
# Table plane for `object_spec`: half-sizes in metres (the third is the rendering grid spacing).
TABLE_HALF_SIZE_M = (1.0, 1.0, 0.05)
TABLE_NAME = "table"


def _hull_vertices(vertices: np.ndarray, name: str, index: int) -> np.ndarray | None:
    """Hull vertices as float64 (n, 3), or None for a degenerate (flat or tiny) part."""
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise AssetError(
            name, f"hull {index} vertices have shape {v.shape}, not (n, 3)", "pass (n, 3) arrays"
        )
    if not np.all(np.isfinite(v)):
        raise AssetError(name, f"hull {index} has non-finite vertices", "repair or re-decompose the mesh")
    if len(v) < MIN_HULL_VERTICES:
        return None
    centred = v - v.mean(axis=0)
    _, _, axes = np.linalg.svd(centred, full_matrices=False)
    extents = np.ptp(centred @ axes.T, axis=0)  # (3,), along principal axes
    if float(extents.min()) < MIN_HULL_THICKNESS_M:
        return None
    return v


def _add_mesh_geom(
    spec: mujoco.MjSpec, body: mujoco.MjsBody, geom_name: str, vertices: np.ndarray, faces: np.ndarray | None
) -> mujoco.MjsGeom:
    mesh = spec.add_mesh(name=geom_name)
    mesh.uservert = vertices.astype(np.float32).ravel().tolist()
    if faces is not None:
        mesh.userface = np.asarray(faces, dtype=np.int32).ravel().tolist()
    mesh.inertia = _MESH_INERTIA
    return body.add_geom(name=geom_name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=geom_name)


def _check_names_free(spec: mujoco.MjSpec, name: str, n_hulls: int, with_visual: bool) -> None:
    taken: list[str] = []
    if spec.body(name) is not None:
        taken.append(f"body {name!r}")
    names = [f"{name}/hull{i}" for i in range(n_hulls)] + ([f"{name}/visual"] if with_visual else [])
    for element in names:
        if spec.mesh(element) is not None or spec.geom(element) is not None:
            taken.append(f"mesh/geom {element!r}")
    if taken:
        raise AssetError(
            name, f"names already used in this scene: {', '.join(taken)}", "give each instance a unique name"
        )


def add_object_body(
    spec: mujoco.MjSpec,
    parent: mujoco.MjsBody,
    *,
    name: str,
    hulls: Sequence[tuple[np.ndarray, np.ndarray]],
    physics: PhysicalProperties,
    pos: ArrayLike = (0.0, 0.0, 0.0),
    quat_wxyz: ArrayLike = (1.0, 0.0, 0.0, 0.0),
    free: bool = True,
    rgba: tuple[float, float, float, float] = DEFAULT_RGBA,
    visual: tuple[np.ndarray, np.ndarray] | None = None,
) -> mujoco.MjsBody:
    """Add one object as a child body of `parent` and return it.

    Args:
        spec: the spec to add meshes and the body to.
        parent: body to attach to (usually `spec.worldbody`).
        name: unique instance name; prefixes every mesh and geom ("{name}/hull{i}", "{name}/visual").
        hulls: convex parts, each (vertices (n, 3) float64 in metres in the object frame, faces (m, 3)
            int). Faces are not used: MuJoCo rebuilds each hull from its vertices with qhull, which
            is the shape it collides with. Degenerate parts (flat, or fewer than 4 vertices) are
            skipped with a logged warning.
        physics: mass, COM and inertia (explicit inertial: the geoms contribute no mass) plus the
            friction and condim given to every collision geom.
        pos: body position in the parent frame, metres, shape (3,).
        quat_wxyz: body orientation in the parent frame, shape (4,).
        free: add a free joint (a loose object) rather than welding it to `parent`.
        rgba: colour of the hulls, or of the visual mesh when one is given.
        visual: optional (vertices (n, 3), faces (m, 3)) true surface, added as a non-colliding
            geom in group 2; the hulls then go to group 3 so a renderer can pick either.

    Raises:
        AssetError: no usable hull, a malformed array, or a name already used in `spec`.
    """
    if len(hulls) == 0:
        raise AssetError(name, "no convex hulls were given", "decompose the mesh (CoACD) before building it")
    _check_names_free(spec, name, len(hulls), visual is not None)
    kept: list[np.ndarray] = []
    for index, (vertices, _faces) in enumerate(hulls):
        v = _hull_vertices(vertices, name, index)
        if v is None:
            logger.warning(
                "%s: skipping degenerate hull %d (flat or < %d vertices)", name, index, MIN_HULL_VERTICES
            )
        else:
            kept.append(v)
    if not kept:
        raise AssetError(name, "every convex hull is flat or degenerate", "check the mesh scale (metres)")

    body = parent.add_body(name=name, pos=np.asarray(pos, dtype=np.float64).tolist())
    body.quat = np.asarray(quat_wxyz, dtype=np.float64).tolist()
    if free:
        body.add_freejoint(name=f"{name}/free")
    body.explicitinertial = True
    body.mass = physics.mass_kg
    body.ipos = np.asarray(physics.com_m, dtype=np.float64)
    body.fullinertia = np.asarray(physics.fullinertia(), dtype=np.float64)

    group = COLLISION_GROUP if visual is None else COLLISION_GROUP_WITH_VISUAL
    for index, vertices in enumerate(kept):
        geom = _add_mesh_geom(spec, body, f"{name}/hull{index}", vertices, None)
        geom.condim = physics.condim
        geom.friction = np.asarray(physics.friction, dtype=np.float64)
        geom.rgba = np.asarray(rgba, dtype=np.float32)
        geom.group = group
    if visual is not None:
        v_vis = np.asarray(visual[0], dtype=np.float64)
        f_vis = np.asarray(visual[1])
        if v_vis.ndim != 2 or v_vis.shape[1] != 3 or f_vis.ndim != 2 or f_vis.shape[1] != 3:
            raise AssetError(name, "visual mesh arrays are not (n, 3) and (m, 3)", "pass vertices and faces")
        geom = _add_mesh_geom(spec, body, f"{name}/visual", v_vis, f_vis)
        geom.contype = 0
        geom.conaffinity = 0
        geom.group = VISUAL_GROUP
        geom.rgba = np.asarray(rgba, dtype=np.float32)
    return body


def object_spec(
    hulls: Sequence[tuple[np.ndarray, np.ndarray]],
    physics: PhysicalProperties,
    name: str = "object",
    *,
    options: SimOptions | None = None,
    pos: ArrayLike = (0.0, 0.0, 0.0),
) -> mujoco.MjSpec:
    """A spec holding a table plane (top at z=0) and one free object, with `options` applied."""
    spec = mujoco.MjSpec()
    (options or SimOptions()).apply(spec)
    spec.worldbody.add_geom(name=TABLE_NAME, type=mujoco.mjtGeom.mjGEOM_PLANE, size=list(TABLE_HALF_SIZE_M))
    add_object_body(spec, spec.worldbody, name=name, hulls=hulls, physics=physics, pos=pos)
    return spec
