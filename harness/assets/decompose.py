"""Convex decomposition with CoACD: deterministic, quiet, and free of hulls MuJoCo rejects."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import trimesh

from harness.assets.coacd_worker import run_coacd_bounded
from harness.assets.config import PipelineConfig
from harness.errors import AssetError

Hull = tuple[np.ndarray, np.ndarray]
"""One convex part: vertices (n, 3) float64 in metres, faces (m, 3) int64."""


@dataclass(frozen=True)
class DecompositionReport:
    threshold: float
    """The CoACD threshold used (always the configured one: nothing depends on machine speed)."""
    attempts: int
    hull_count: int
    dropped_hulls: int
    hull_volume_m3: float
    inflation: float
    """Sum of hull volumes over the mesh volume: how much fatter the collision shape is."""
    seconds: float
    fallback_convex_hull: bool
    over_budget: bool = False
    """CoACD took longer than `coacd_time_budget_s` (a warning: the result is used as it is)."""


def decompose(
    mesh: trimesh.Trimesh, config: PipelineConfig, source: str = "mesh"
) -> tuple[list[Hull], DecompositionReport]:
    """Split a watertight mesh into convex hulls with CoACD (seeded, logs silenced).

    The result depends only on the mesh and the settings, never on how fast this machine is: a
    run slower than `config.coacd_time_budget_s` is used as it is and flagged `over_budget`; only
    a run past `config.coacd_time_limit_s` (a hung or runaway decomposition) stops the import,
    with an AssetError naming a coarser threshold to set for this object.
    Parts that are too small or too flat are dropped: MuJoCo fails to compile coplanar hulls and
    refuses moving bodies with a near-zero inertia. If every part is dropped, the mesh's own
    convex hull is used (a stated fallback, in the report).
    """
    start = time.perf_counter()
    vertices = np.ascontiguousarray(mesh.vertices, np.float64)
    faces = np.ascontiguousarray(mesh.faces, np.int32)
    threshold = config.coacd_threshold
    try:
        parts = run_coacd_bounded(
            vertices, faces, _coacd_kwargs(config, threshold), config.coacd_time_limit_s
        )
    except RuntimeError as exc:
        raise AssetError(
            source, f"CoACD failed ({exc})", "repair the mesh or pass another --coacd-threshold"
        ) from None
    seconds = time.perf_counter() - start
    if parts is None:
        raise AssetError(
            source,
            f"CoACD did not finish within {config.coacd_time_limit_s:.0f} s at threshold {threshold}",
            f"import this object with a coarser --coacd-threshold (e.g. {min(1.0, 2 * threshold):.2f}), "
            "which is recorded so every rebuild uses it",
        )
    hulls: list[Hull] = []
    volume = 0.0
    for part_vertices, part_faces in parts:
        hull = trimesh.Trimesh(part_vertices, part_faces).convex_hull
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
        threshold=threshold,
        attempts=1,
        hull_count=len(hulls),
        dropped_hulls=dropped,
        hull_volume_m3=volume,
        inflation=volume / float(mesh.volume),
        seconds=seconds,
        fallback_convex_hull=fallback,
        over_budget=seconds > config.coacd_time_budget_s,
    )


def _coacd_kwargs(config: PipelineConfig, threshold: float) -> dict[str, Any]:
    return {
        "threshold": threshold,
        "max_convex_hull": config.coacd_max_hulls,
        "preprocess_mode": "auto",
        "resolution": config.coacd_resolution,
        "mcts_iterations": config.coacd_mcts_iterations,
        "mcts_max_depth": config.coacd_mcts_max_depth,
        "mcts_nodes": config.coacd_mcts_nodes,
        "seed": config.coacd_seed,
    }


def _usable(hull: trimesh.Trimesh, config: PipelineConfig) -> bool:
    if len(hull.vertices) < 4 or not hull.is_volume:
        return False
    return bool(hull.volume >= config.min_hull_volume_m3 and np.min(hull.extents) >= config.min_hull_extent_m)
