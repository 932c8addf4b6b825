"""Convex decomposition with CoACD: deterministic, quiet, and free of hulls MuJoCo rejects."""

from __future__ import annotations

import time
from dataclasses import dataclass

import coacd
import numpy as np
import trimesh

from harness.assets.config import PipelineConfig

Hull = tuple[np.ndarray, np.ndarray]
"""One convex part: vertices (n, 3) float64 in metres, faces (m, 3) int64."""


@dataclass(frozen=True)
class DecompositionReport:
    hull_count: int
    dropped_hulls: int
    hull_volume_m3: float
    inflation: float
    """Sum of hull volumes over the mesh volume: how much fatter the collision shape is."""
    seconds: float
    fallback_convex_hull: bool


def decompose(mesh: trimesh.Trimesh, config: PipelineConfig) -> tuple[list[Hull], DecompositionReport]:
    """Split a watertight mesh into convex hulls with CoACD (seeded, logs silenced).

    Parts that are too small or too flat are dropped: MuJoCo fails to compile coplanar hulls and
    refuses moving bodies with a near-zero inertia. If every part is dropped, the mesh's own
    convex hull is used (a stated fallback, visible in the report).
    """
    coacd.set_log_level("error")
    start = time.perf_counter()
    parts = coacd.run_coacd(
        coacd.Mesh(np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)),
        threshold=config.coacd_threshold,
        max_convex_hull=config.coacd_max_hulls,
        preprocess_mode="auto",
        resolution=config.coacd_resolution,
        mcts_iterations=config.coacd_mcts_iterations,
        mcts_max_depth=config.coacd_mcts_max_depth,
        seed=config.coacd_seed,
    )
    seconds = time.perf_counter() - start
    hulls: list[Hull] = []
    volume = 0.0
    for vertices, faces in parts:
        hull = trimesh.Trimesh(np.asarray(vertices, np.float64), np.asarray(faces, np.int64)).convex_hull
        if not _usable(hull, config):
            continue
        hulls.append((np.asarray(hull.vertices, np.float64), np.asarray(hull.faces, np.int64)))
        volume += float(hull.volume)
    dropped = len(parts) - len(hulls)
    fallback = not hulls
    if fallback:
        hull = mesh.convex_hull
        hulls = [(np.asarray(hull.vertices, np.float64), np.asarray(hull.faces, np.int64))]
        volume = float(hull.volume)
    return hulls, DecompositionReport(
        hull_count=len(hulls),
        dropped_hulls=dropped,
        hull_volume_m3=volume,
        inflation=volume / float(mesh.volume),
        seconds=seconds,
        fallback_convex_hull=fallback,
    )


def _usable(hull: trimesh.Trimesh, config: PipelineConfig) -> bool:
    if len(hull.vertices) < 4 or not hull.is_volume:
        return False
    return bool(hull.volume >= config.min_hull_volume_m3 and np.min(hull.extents) >= config.min_hull_extent_m)
