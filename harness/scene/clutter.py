"""Cluttered scenes in VGN/GIGA's two flavours, without their silent shortfalls.

pile: objects are dropped one at a time with a uniform random orientation from above the pile and
settled in MuJoCo; an object that leaves the workspace (or knocks another out) is redrawn, up to a
bound, and the scene then always holds every requested object (VGN can lose some).
packed: objects stand upright (their stable pose closest to the mesh's own up) at random yaw and
x, y, accepted only if their footprints keep a clearance from those already placed; then settled.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from harness.scene.isolated import (
    com_world_m,
    footprint_radius_m,
    place_resting,
    sample_com_xy,
    stable_transform,
)
from harness.scene.settle import settle_objects
from harness.scene.spec import (
    DEFAULT_CELL,
    Cell,
    PlacedObject,
    RobotKind,
    SceneAsset,
    SceneError,
    SceneSpec,
    instance_names,
)
from harness.sim.options import SimOptions

# A COM may sit this far below the table top (resting penetration) and still count as on it.
TABLE_TOLERANCE_M = 0.005


@dataclass(frozen=True)
class PileConfig:
    """How piles are dropped.

    Attributes:
        drop_height_m: lowest point of a dropped object above the table top, or above the pile's top
            plus `drop_clearance_m` when the pile is higher (VGN drops from table + 0.2 m).
        drop_region_fraction: drops land in this central fraction of the workspace per axis; 0.25 of the
            default 0.4 m workspace is VGN's 10 cm drop square.
        max_attempts_per_object: redraws before giving up with a SceneError.
    """

    drop_height_m: float = 0.2
    drop_clearance_m: float = 0.02
    drop_region_fraction: float = 0.25
    max_attempts_per_object: int = 5


@dataclass(frozen=True)
class PackedConfig:
    """How packed scenes are placed.

    Attributes:
        clearance_m: smallest gap between two footprints (convex hulls of their x, y projections).
        region_fraction: centres land in this central fraction of the workspace (VGN: about 0.47 of a
            30 cm cube); 1.0 lets any footprint that fits the workspace in, which real-sized objects need.
        max_attempts_per_object: placements tried per object before a SceneError.
        max_drift_m: an object that moves more than this while the packed scene settles fails it.
    """

    clearance_m: float = 0.005
    region_fraction: float = 1.0
    max_attempts_per_object: int = 200
    max_drift_m: float = 0.01


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """(3, 3) uniform on SO(3): a normalised 4-D Gaussian is a uniform unit quaternion."""
    w, x, y, z = (float(v) for v in rng.standard_normal(4))
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _world_vertices(asset: SceneAsset, placed: PlacedObject) -> np.ndarray:
    tf = placed.transform()
    return asset.vertices @ tf[:3, :3].T + tf[:3, 3]


def _in_workspace(asset: SceneAsset, placed: PlacedObject, cell: Cell) -> bool:
    com = com_world_m(asset, placed.transform())
    low = np.array(cell.workspace_low_m) - (0.0, 0.0, TABLE_TOLERANCE_M)
    return bool(np.all(com >= low) and np.all(com <= np.array(cell.workspace_high_m)))


def pile_scene(
    assets: Sequence[SceneAsset],
    rng: np.random.Generator,
    *,
    cell: Cell = DEFAULT_CELL,
    robot: RobotKind = "arm",
    seed: int | None = None,
    options: SimOptions | None = None,
    config: PileConfig | None = None,
) -> SceneSpec:
    """Drop `assets` (protocols pass 5 distinct ones) one by one into a settled pile.

    Per attempt, draws from `rng`: a rotation (4 normals), then the drop x, y.
    """
    cfg = config or PileConfig()
    by_name = {a.name: a for a in assets}
    placed: list[PlacedObject] = []
    for asset, instance in zip(assets, instance_names(assets), strict=True):
        failures: list[str] = []
        for _ in range(cfg.max_attempts_per_object):
            rotation = random_rotation(rng)
            tf = np.eye(4)
            tf[:3, :3] = rotation
            tf[:3, 3] = -rotation @ np.asarray(asset.physics.com_m)  # COM at the origin
            radius = float(np.linalg.norm(asset.vertices - np.asarray(asset.physics.com_m), axis=1).max())
            com_xy = sample_com_xy(rng, cell, 0.0, cfg.drop_region_fraction)
            pile_top = max(
                (float(_world_vertices(by_name[p.asset], p)[:, 2].max()) for p in placed), default=0.0
            )
            bottom = max(cell.table_top_z_m + cfg.drop_height_m, pile_top + cfg.drop_clearance_m)
            tf[:2, 3] += com_xy
            tf[2, 3] += bottom + radius
            candidate = PlacedObject.from_transform(instance, asset.name, tf)
            outcome = settle_objects([*placed, candidate], by_name, cell, options)
            outside = [p.instance for p in outcome.objects if not _in_workspace(by_name[p.asset], p, cell)]
            if outcome.ok and not outside:
                placed = list(outcome.objects)
                break
            failures.append(
                outcome.unstable or (f"left the workspace: {outside}" if outside else "never at rest")
            )
        else:
            raise SceneError(
                f"pile: could not drop {asset.name!r} into the workspace in {cfg.max_attempts_per_object} "
                f"attempts ({'; '.join(failures)}); enlarge the Cell or lower drop_region_fraction",
                culprit=asset.name,
            )
    return SceneSpec(objects=tuple(placed), robot=robot, cell=cell, seed=seed)


def upright_pose_index(asset: SceneAsset) -> int:
    """The stable pose whose object-frame +z points most nearly up (the mesh's canonical up)."""
    if not asset.stable_poses:
        raise SceneError(f"{asset.name}: no stable poses; rebuild the asset")
    return int(np.argmax([p.rotation_matrix[2, 2] for p in asset.stable_poses]))


def _footprint(asset: SceneAsset, tf: np.ndarray) -> np.ndarray:
    """(k, 2) counter-clockwise convex hull of the object's x, y projection."""
    xy = (asset.vertices @ tf[:3, :3].T + tf[:3, 3])[:, :2]
    return xy[ConvexHull(xy).vertices]


def _separation_m(a: np.ndarray, b: np.ndarray) -> float:
    """Largest gap between two convex polygons along their edge normals (< 0: they overlap)."""
    best = -math.inf
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        pa, pb = a @ normals.T, b @ normals.T  # (k, n) projections
        gaps = np.maximum(pb.min(axis=0) - pa.max(axis=0), pa.min(axis=0) - pb.max(axis=0))
        best = max(best, float(gaps.max()))
    return best


def packed_scene(
    assets: Sequence[SceneAsset],
    rng: np.random.Generator,
    *,
    cell: Cell = DEFAULT_CELL,
    robot: RobotKind = "arm",
    seed: int | None = None,
    options: SimOptions | None = None,
    config: PackedConfig | None = None,
) -> SceneSpec:
    """Stand `assets` upright without overlap, then settle them (every object is placed, or SceneError).

    Per attempt, draws from `rng`: the yaw, then the COM's x, y.
    """
    cfg = config or PackedConfig()
    by_name = {a.name: a for a in assets}
    placed: list[PlacedObject] = []
    footprints: list[np.ndarray] = []
    for asset, instance in zip(assets, instance_names(assets), strict=True):
        base = stable_transform(asset, upright_pose_index(asset))
        radius = footprint_radius_m(asset, base)
        for _ in range(cfg.max_attempts_per_object):
            yaw = float(rng.uniform(-math.pi, math.pi))
            tf = place_resting(
                base, yaw, sample_com_xy(rng, cell, radius, cfg.region_fraction), cell.table_top_z_m
            )
            footprint = _footprint(asset, tf)
            if all(_separation_m(footprint, other) >= cfg.clearance_m for other in footprints):
                placed.append(PlacedObject.from_transform(instance, asset.name, tf))
                footprints.append(footprint)
                break
        else:
            raise SceneError(
                f"packed: no free spot for {asset.name!r} after {cfg.max_attempts_per_object} attempts "
                f"with {len(placed)} objects placed; use fewer or smaller objects or a larger Cell",
                culprit=asset.name,
            )
    outcome = settle_objects(placed, by_name, cell, options)
    drift = [
        float(np.linalg.norm(s.position_m - p.position_m))
        for s, p in zip(outcome.objects, placed, strict=True)
    ]
    if not outcome.ok or max(drift, default=0.0) > cfg.max_drift_m:
        state = outcome.unstable or ("at rest" if outcome.at_rest else "never at rest")
        raise SceneError(
            f"packed: the placed objects did not stay put (max drift {max(drift, default=0.0):.4f} m, "
            f"{state}); check the assets' stable poses"
        )
    return SceneSpec(objects=outcome.objects, robot=robot, cell=cell, seed=seed)
