"""One object on the table in one of its stable poses, at a random place and yaw in the workspace.

Stable poses were settled in MuJoCo under the project's SimOptions (harness.assets.stable_poses), so
the object starts at rest; only a yaw about the vertical through its centre of mass and a shift in
x, y are added, neither of which changes how it rests on a flat table.
"""

from __future__ import annotations

import math

import numpy as np

from harness.scene.spec import DEFAULT_CELL, Cell, PlacedObject, RobotKind, SceneAsset, SceneError, SceneSpec


def yaw_matrix(yaw_rad: float) -> np.ndarray:
    """(3, 3) rotation about world z."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def stable_transform(asset: SceneAsset, pose_index: int) -> np.ndarray:
    """(4, 4) object -> world for a stable pose: COM over (0, 0), resting on a table top at z = 0."""
    if not 0 <= pose_index < len(asset.stable_poses):
        raise SceneError(
            f"{asset.name}: pose_index {pose_index} is out of range; "
            f"it has {len(asset.stable_poses)} stable poses"
        )
    return asset.stable_poses[pose_index].transform()


def footprint_radius_m(asset: SceneAsset, transform: np.ndarray) -> float:
    """Largest horizontal distance of the surface from the COM's vertical, in pose `transform` (4, 4)."""
    world = asset.vertices @ transform[:3, :3].T + transform[:3, 3]
    com = transform[:3, :3] @ np.asarray(asset.physics.com_m) + transform[:3, 3]
    return float(np.linalg.norm(world[:, :2] - com[:2], axis=1).max())


def com_world_m(asset: SceneAsset, transform: np.ndarray) -> np.ndarray:
    """(3,) world centre of mass of `asset` in pose `transform` (4, 4)."""
    return transform[:3, :3] @ np.asarray(asset.physics.com_m) + transform[:3, 3]


def sample_com_xy(
    rng: np.random.Generator, cell: Cell, radius_m: float, region_fraction: float = 1.0
) -> np.ndarray:
    """(2,) a uniform COM x, y keeping a footprint of `radius_m` inside the workspace.

    Draws from the workspace's central `region_fraction` (per axis), shrunk so the footprint stays
    inside the whole workspace.
    """
    low = np.asarray(cell.workspace_low_m[:2])
    high = np.asarray(cell.workspace_high_m[:2])
    half = (high - low) / 2.0
    if np.any(radius_m > half):
        raise SceneError(
            f"an object reaching {radius_m:.3f} m from its centre of mass does not fit the "
            f"{2 * half[0]:.2f} x {2 * half[1]:.2f} m workspace; use a larger Cell"
        )
    spread = np.minimum(half * region_fraction, half - radius_m)
    centre = (low + high) / 2.0
    return rng.uniform(centre - spread, centre + spread)


def place_resting(
    transform: np.ndarray, yaw_rad: float, com_xy_m: np.ndarray, table_top_z_m: float
) -> np.ndarray:
    """Rotate a COM-centred resting pose (4, 4) by yaw about the vertical, then move it to com_xy_m."""
    tf = np.eye(4)
    tf[:3, :3] = yaw_matrix(yaw_rad) @ transform[:3, :3]
    tf[:3, 3] = yaw_matrix(yaw_rad) @ transform[:3, 3]
    tf[:2, 3] += com_xy_m
    tf[2, 3] += table_top_z_m
    return tf


def isolated_scene(
    asset: SceneAsset,
    pose_index: int,
    rng: np.random.Generator,
    *,
    cell: Cell = DEFAULT_CELL,
    robot: RobotKind = "arm",
    seed: int | None = None,
) -> SceneSpec:
    """A scene with `asset` alone, resting in stable pose `pose_index`.

    Draws, in this order from `rng`: the yaw (uniform in [-pi, pi)), then the COM's x, y (uniform,
    footprint inside the workspace). `seed` is only recorded.
    """
    base = stable_transform(asset, pose_index)
    yaw = float(rng.uniform(-math.pi, math.pi))
    radius = footprint_radius_m(asset, base)
    com_xy = sample_com_xy(rng, cell, radius)
    tf = place_resting(base, yaw, com_xy, cell.table_top_z_m)
    placed = PlacedObject.from_transform(asset.name.replace("/", "_"), asset.name, tf)
    return SceneSpec(objects=(placed,), robot=robot, cell=cell, seed=seed)
