"""The robot's visual geometry for recordings: per body, its visual meshes from the compiled model.

Menagerie's UR10e and 2F-85 put their visual meshes in geom group 2 (collision in group 3); together
they hold about 200,000 triangles, 7 MB a recording. Each body's visual meshes are merged in the
body frame and decimated (quadric, `fast_simplification` through trimesh) to at most
`MAX_FACES_PER_BODY` where the decimation can (vertices shared first, or it tears holes; a few
parts stay at up to about 12,000), which keeps the shape a person recognises: the robot is about
1 MB of a recording.
A recording logs them once (static) and moves them with one transform per body per step.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

# Menagerie's visual geom group.
VISUAL_GROUP = 2
# Triangles kept per body where decimation reaches it: the whole robot in about 49,000.
MAX_FACES_PER_BODY = 1500
# Bodies whose names contain one of these are the robot's.
ROBOT_PREFIXES = ("ur10e/", "floating/")


@dataclass(frozen=True)
class BodyMesh:
    """One robot body's visual mesh in its body frame: vertices (V, 3) float32 metres, faces (F, 3)
    uint32, a colour (4,) uint8; `entity` the flat entity name for the body."""

    body: int
    entity: str
    vertices: np.ndarray
    faces: np.ndarray
    colour: np.ndarray


def robot_bodies(model: mujoco.MjModel) -> list[int]:
    """Ids of the robot's bodies (the arm's and the gripper's, or the floating gripper's)."""
    return [b for b in range(model.nbody) if any(p in model.body(b).name for p in ROBOT_PREFIXES)]


def _geom_colour(model: mujoco.MjModel, geom: int) -> np.ndarray:
    material = model.geom_matid[geom]
    rgba = model.mat_rgba[material] if material >= 0 else model.geom_rgba[geom]
    return np.clip(np.asarray(rgba) * 255, 0, 255).astype(np.uint8)


def _geom_mesh(model: mujoco.MjModel, geom: int) -> trimesh.Trimesh:
    """A mesh geom's triangles in its body's frame."""
    mesh = model.geom_dataid[geom]
    start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    face_start, face_count = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
    vertices = np.asarray(model.mesh_vert[start : start + count], np.float64)
    faces = np.asarray(model.mesh_face[face_start : face_start + face_count], np.int64)
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, model.geom_quat[geom])
    posed = vertices @ rotation.reshape(3, 3).T + model.geom_pos[geom]
    return trimesh.Trimesh(posed, faces, process=False)


def body_meshes(model: mujoco.MjModel, max_faces: int = MAX_FACES_PER_BODY) -> list[BodyMesh]:
    """The decimated visual mesh of every robot body that has one, in body order."""
    out = []
    for body in robot_bodies(model):
        geoms = [
            g
            for g in range(model.body_geomadr[body], model.body_geomadr[body] + model.body_geomnum[body])
            if model.geom_group[g] == VISUAL_GROUP and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH
        ]
        if not geoms:
            continue
        merged = trimesh.util.concatenate([_geom_mesh(model, g) for g in geoms])
        assert isinstance(merged, trimesh.Trimesh)
        merged.merge_vertices()  # MuJoCo splits vertices per face: decimating them unshared tears holes
        if len(merged.faces) > max_faces:
            merged = merged.simplify_quadric_decimation(face_count=max_faces)
        colour = _geom_colour(model, max(geoms, key=lambda g: model.mesh_facenum[model.geom_dataid[g]]))
        out.append(
            BodyMesh(
                body=body,
                entity=model.body(body).name.replace("/", "_"),
                vertices=np.asarray(merged.vertices, np.float32),
                faces=np.asarray(merged.faces, np.uint32),
                colour=colour,
            )
        )
    return out
