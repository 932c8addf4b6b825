"""Tiny hand-made assets for scene, env, runner and datagen tests: convex primitives as their own
single hull, stable poses confirmed in MuJoCo."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from harness.assets.decompose import Hull
from harness.assets.physics import PhysicalProperties, mass_properties
from harness.assets.stable_poses import StablePose, find_stable_poses

DENSITY_KG_M3 = 500.0
CUBE_M = 0.05


@dataclass(frozen=True, eq=False)
class TinyAsset:
    """The part of ObjectAsset that scenes and envs read (harness.scene.spec.SceneAsset)."""

    name: str
    vertices: np.ndarray
    hulls: tuple[Hull, ...]
    physics: PhysicalProperties
    stable_poses: tuple[StablePose, ...]
    faces: np.ndarray | None = None
    """Surface triangles (F, 3), as ObjectAsset has them (recordings draw the mesh)."""


def tiny_asset(name: str, mesh: trimesh.Trimesh, *, max_poses: int = 3) -> TinyAsset:
    """A convex mesh as a one-hull asset, with stable poses confirmed in MuJoCo."""
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    hulls: tuple[Hull, ...] = ((vertices, np.asarray(mesh.faces)),)
    physics = mass_properties(mesh, name, density_kg_m3=DENSITY_KG_M3)
    poses = find_stable_poses(mesh, hulls, physics, source=name, max_poses=max_poses)
    return TinyAsset(name, vertices, hulls, physics, poses, np.asarray(mesh.faces))
