"""What a scene is, as data: which objects stand where, on which table, next to which robot.

A SceneSpec is a pure, hashable value: generators (isolated, pile, packed) produce it from a seeded
numpy Generator, `harness.scene.build` turns it into a MuJoCo model, and the trial store can keep it
as JSON. Poses are the settled ones, so a compiled scene starts at rest.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, get_args

import numpy as np

from harness.assets.decompose import Hull
from harness.assets.physics import PhysicalProperties
from harness.assets.stable_poses import StablePose
from harness.errors import GraspbenchError

RobotKind = Literal["arm", "floating", "none"]
ROBOT_KINDS: tuple[str, ...] = get_args(RobotKind)
# A pose whose rotation is further than this from orthonormal was not made by a rotation.
POSE_TOLERANCE = 1e-6


class SceneError(GraspbenchError):
    """A scene cannot be generated or built (bad layout, objects that do not fit, missing assets).

    `culprit` names the asset a layout failed on, when one did (the object with no free spot, the
    one that left the workspace), so a caller can redraw without it.
    """

    def __init__(self, message: str, culprit: str | None = None) -> None:
        super().__init__(message)
        self.culprit = culprit


class SceneAsset(Protocol):
    """What scenes need from an asset; `harness.assets.asset.ObjectAsset` satisfies it."""

    @property
    def name(self) -> str: ...
    @property
    def vertices(self) -> np.ndarray: ...  # (V, 3) surface vertices, object frame
    @property
    def hulls(self) -> tuple[Hull, ...]: ...
    @property
    def physics(self) -> PhysicalProperties: ...
    @property
    def stable_poses(self) -> tuple[StablePose, ...]: ...


def _matrix_tuple(matrix: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(x) for x in row) for row in matrix)


@dataclass(frozen=True)
class PlacedObject:
    """One object instance in a scene.

    Attributes:
        instance: body name in the scene, unique within it.
        asset: the asset's name in its set (several instances may share one).
        pose: 4x4 object frame -> world, as nested tuples (hashable, JSON-friendly).
    """

    instance: str
    asset: str
    pose: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        if not self.instance or "/" in self.instance:
            raise SceneError(f"instance name {self.instance!r} must be non-empty and contain no '/'")
        tf = np.asarray(self.pose, dtype=np.float64)
        if tf.shape != (4, 4) or not np.all(np.isfinite(tf)):
            raise SceneError(f"{self.instance}: pose must be a finite 4x4 matrix")
        rotation = tf[:3, :3]
        if (
            not np.allclose(rotation.T @ rotation, np.eye(3), atol=POSE_TOLERANCE)
            or np.linalg.det(rotation) <= 0
            or not np.allclose(tf[3], [0.0, 0.0, 0.0, 1.0])
        ):
            raise SceneError(f"{self.instance}: pose is not a rigid transform")

    @classmethod
    def from_transform(cls, instance: str, asset: str, transform: np.ndarray) -> PlacedObject:
        """From a (4, 4) array; the rotation is re-orthonormalised to absorb float32 round-off."""
        tf = np.asarray(transform, dtype=np.float64).copy()
        u, _, vt = np.linalg.svd(tf[:3, :3])
        tf[:3, :3] = u @ vt
        tf[3] = (0.0, 0.0, 0.0, 1.0)
        return cls(instance, asset, _matrix_tuple(tf))

    def transform(self) -> np.ndarray:
        """(4, 4) float64 object -> world."""
        return np.asarray(self.pose, dtype=np.float64)

    @property
    def position_m(self) -> np.ndarray:
        """(3,) world position of the object frame's origin."""
        return self.transform()[:3, 3]


def _triple(values: Sequence[float], what: str) -> tuple[float, float, float]:
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise SceneError(f"{what} must be three finite numbers, got {tuple(values)}")
    return (float(values[0]), float(values[1]), float(values[2]))


@dataclass(frozen=True)
class Cell:
    """The fixed furniture: a table with its top at `table_top_z_m` and the workspace above it.

    The table is centred on the workspace in x and y. Top at z = 0 by default, so object heights read
    directly as heights above the table (as StablePose.z_m, GraspNet and VGN use); the table is a
    solid block standing on a floor `table_height_m` below.

    Attributes:
        table_size_m: table top (x, y) extent.
        table_height_m: floor to table top.
        table_top_z_m: world z of the table top.
        workspace_low_m, workspace_high_m: world box where objects are placed and must stay; its
            bottom is the table top.
    """

    table_size_m: tuple[float, float] = (0.8, 0.8)
    table_height_m: float = 0.75
    table_top_z_m: float = 0.0
    workspace_low_m: tuple[float, float, float] = (-0.2, -0.2, 0.0)
    workspace_high_m: tuple[float, float, float] = (0.2, 0.2, 0.3)

    def __post_init__(self) -> None:
        low = np.asarray(_triple(self.workspace_low_m, "workspace_low_m"))
        high = np.asarray(_triple(self.workspace_high_m, "workspace_high_m"))
        if not np.all(high > low):
            raise SceneError(f"workspace_high_m {tuple(high)} must exceed workspace_low_m {tuple(low)}")
        if not math.isclose(low[2], self.table_top_z_m, abs_tol=1e-9):
            raise SceneError("the workspace must start at the table top (workspace_low_m z = table_top_z_m)")
        if len(self.table_size_m) != 2 or min(self.table_size_m) <= 0 or self.table_height_m <= 0:
            raise SceneError("table_size_m must be two positive numbers and table_height_m positive")
        if np.any(high[:2] - low[:2] > np.asarray(self.table_size_m)):
            raise SceneError(
                f"the workspace {tuple(high - low)} does not fit on the table {self.table_size_m}"
            )

    @property
    def workspace_centre_m(self) -> np.ndarray:
        """(3,) centre of the workspace's bottom face (on the table top)."""
        low, high = np.asarray(self.workspace_low_m), np.asarray(self.workspace_high_m)
        return np.array([(low[0] + high[0]) / 2.0, (low[1] + high[1]) / 2.0, low[2]])

    def contains(self, point_m: np.ndarray, margin_m: float = 0.0) -> bool:
        """Whether a (3,) world point lies inside the workspace, grown by `margin_m`."""
        p = np.asarray(point_m, dtype=np.float64)
        low = np.asarray(self.workspace_low_m) - margin_m
        high = np.asarray(self.workspace_high_m) + margin_m
        return bool(np.all(p >= low) and np.all(p <= high))


DEFAULT_CELL = Cell()


@dataclass(frozen=True)
class SceneSpec:
    """A scene: objects with their settled world poses, the cell, the robot, and its seed.

    Attributes:
        objects: placed instances, names unique.
        robot: "arm" (UR10e + 2F-85), "floating" (a 6-DoF 2F-85) or "none".
        cell: table and workspace.
        seed: the seed of the Generator that made the scene (provenance; None if unknown).
    """

    objects: tuple[PlacedObject, ...]
    robot: RobotKind = "arm"
    cell: Cell = field(default_factory=Cell)
    seed: int | None = None

    def __post_init__(self) -> None:
        names = [o.instance for o in self.objects]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise SceneError(f"instance names must be unique in a scene; repeated: {duplicates}")
        if self.robot not in ROBOT_KINDS:
            raise SceneError(f"robot {self.robot!r} is not one of {ROBOT_KINDS}")

    def object(self, instance: str) -> PlacedObject:
        for placed in self.objects:
            if placed.instance == instance:
                return placed
        raise SceneError(f"no object {instance!r} in this scene; it has {[o.instance for o in self.objects]}")

    def to_json(self) -> dict[str, Any]:
        """A JSON-serialisable dict; `from_json` inverts it exactly."""
        cell = self.cell
        return {
            "objects": [
                {"instance": o.instance, "asset": o.asset, "pose": [list(r) for r in o.pose]}
                for o in self.objects
            ],
            "robot": self.robot,
            "cell": {
                "table_size_m": list(cell.table_size_m),
                "table_height_m": cell.table_height_m,
                "table_top_z_m": cell.table_top_z_m,
                "workspace_low_m": list(cell.workspace_low_m),
                "workspace_high_m": list(cell.workspace_high_m),
            },
            "seed": self.seed,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> SceneSpec:
        c = data["cell"]
        cell = Cell(
            table_size_m=(float(c["table_size_m"][0]), float(c["table_size_m"][1])),
            table_height_m=float(c["table_height_m"]),
            table_top_z_m=float(c["table_top_z_m"]),
            workspace_low_m=_triple(c["workspace_low_m"], "workspace_low_m"),
            workspace_high_m=_triple(c["workspace_high_m"], "workspace_high_m"),
        )
        objects = tuple(
            PlacedObject(o["instance"], o["asset"], tuple(tuple(float(x) for x in r) for r in o["pose"]))
            for o in data["objects"]
        )
        return cls(objects=objects, robot=data["robot"], cell=cell, seed=data["seed"])


def instance_names(assets: Sequence[SceneAsset]) -> list[str]:
    """Instance names for `assets` in order: the asset name ('/' -> '_'), suffixed "_2", "_3"... when
    repeated."""
    seen: dict[str, int] = {}
    names: list[str] = []
    for asset in assets:
        base = asset.name.replace("/", "_")
        seen[base] = seen.get(base, 0) + 1
        names.append(base if seen[base] == 1 else f"{base}_{seen[base]}")
    return names
