"""Scene labels: each object's labels posed into the world, minus the grasps the scene blocks.

For a `SceneSpec`, every valid object label (mu > 0) becomes a world grasp (t_w = R_o t + p_o,
R_w = R_o R). It is removed when the 2F-85's probe balls (`harness.labels.probes`: fingers, palm
and the volume the palm sweeps on the straight approach from the pre-grasp) enter another object,
the table, or, for the approach volume, the object itself. Object labels are kept as they are
(shared by every scene, cached per object); a scene adds only which valid labels it blocks.

Graspness (method-facts 3.1): per label point sqrt(#{0 < mu <= 0.4, not blocked} / (V A D)),
min-max normalised per object; an observed point takes the value of its nearest label point of
the same object, 0 for points farther than `transfer_radius_m` from any (table, clutter seams).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import KDTree

from harness.labels.jaws import SdfField
from harness.labels.object_labels import MU_SCALE, ObjectLabels
from harness.labels.probes import ProbeSet, enters_field, enters_table, gripper_probes
from harness.scene.spec import SceneSpec
from policies.gripper import ROBOTIQ_2F85, GripperSpec

# GraspNet's graspness counts grasps at least this good (method-facts 3.1).
GRASPNESS_MU_MAX = 0.4
# Grasps are posed and probed this many at a time (probe arrays are (N, K, 3)).
_BATCH = 8192


@dataclass(frozen=True)
class SceneLabelConfig:
    """How a scene blocks grasps and how graspness reaches the observed cloud.

    Attributes:
        approach_m: the straight approach from the pre-grasp (the executor's `pregrasp_distance_m`).
        collision_tolerance_m: how deep a probe ball may enter before it counts (as object labels).
        transfer_radius_m: an observed point farther than this from every label point of its object
            gets graspness 0 (GraspNet drops label points 1 cm from the observed ones).
    """

    approach_m: float = 0.10
    collision_tolerance_m: float = 0.001
    transfer_radius_m: float = 0.01


@dataclass(frozen=True)
class LabelledObject:
    """What scene labels need of one object: its instance, world pose, labels and SDF field."""

    instance: str
    pose: np.ndarray  # (4, 4) object -> world
    labels: ObjectLabels
    field: SdfField
    radius_m: float  # bounding-sphere radius about the object frame's origin


def labelled_objects(
    scene: SceneSpec, labels: Mapping[str, ObjectLabels], fields: Mapping[str, SdfField]
) -> list[LabelledObject]:
    """The scene's objects in scene order, with the labels and fields of their assets (by name)."""
    out = []
    for placed in scene.objects:
        field = fields[placed.asset]
        grid = field.grid
        corners = np.asarray(grid.origin_m) + field.step * (field.shape - 1) * np.array(
            [[0, 0, 0], [1, 1, 1]]
        )
        radius = float(np.max(np.linalg.norm(corners, axis=1)))
        out.append(LabelledObject(placed.instance, placed.transform(), labels[placed.asset], field, radius))
    return out


@dataclass(frozen=True)
class WorldGrasps:
    """Valid labelled grasps of one object in the world frame (N of them).

    Attributes:
        index: (N,) flat indices into the object's (P, V, A, D) label arrays.
        translation: (N, 3); rotation: (N, 3, 3); width_m, depth_m, mu: (N,).
    """

    index: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    width_m: np.ndarray
    depth_m: np.ndarray
    mu: np.ndarray


def world_grasps(obj: LabelledObject) -> WorldGrasps:
    """The object's valid labels (mu > 0) as world grasps."""
    labels = obj.labels
    index = np.flatnonzero(labels.mu)
    p, v, a, d = np.unravel_index(index, labels.mu.shape)
    rot_o, pos_o = obj.pose[:3, :3], obj.pose[:3, 3]
    rotations = labels.rotations()[v, a]
    return WorldGrasps(
        index=index,
        translation=labels.points_m[p].astype(np.float64) @ rot_o.T + pos_o,
        rotation=rot_o @ rotations,
        width_m=labels.width_m.reshape(-1)[index].astype(np.float64),
        depth_m=labels.depths_m[d],
        mu=labels.mu.reshape(-1)[index].astype(np.float64) / MU_SCALE,
    )


def _near(probes: list[ProbeSet], centre: np.ndarray, radius_m: float) -> np.ndarray:
    """(N,) whether any ball of N grasps reaches a sphere (a cheap bound before the SDF lookups)."""
    near = np.zeros(len(probes[0].centres), dtype=bool)
    for probe in probes:
        gap = np.linalg.norm(probe.centres - centre, axis=-1) - radius_m
        near |= np.any(gap < probe.radius_m, axis=1)
    return near


def blocked_grasps(
    objects: Sequence[LabelledObject],
    i: int,
    grasps: WorldGrasps,
    table_top_z: float,
    config: SceneLabelConfig,
    spec: GripperSpec = ROBOTIQ_2F85,
) -> np.ndarray:
    """(N,) whether the scene blocks each of object i's world grasps (module docstring)."""
    blocked = np.zeros(len(grasps.index), dtype=bool)
    for start in range(0, len(blocked), _BATCH):
        rows = slice(start, start + _BATCH)
        probes = gripper_probes(
            spec,
            grasps.translation[rows],
            grasps.rotation[rows],
            grasps.width_m[rows],
            grasps.depth_m[rows],
            config.approach_m,
        )
        hit = enters_table(probes, table_top_z, config.collision_tolerance_m)
        if config.approach_m > 0.0:  # the approach volume against the object itself
            own = objects[i]
            hit |= enters_field(own.field, probes[-1:], config.collision_tolerance_m, _frame(own.pose))
        for j, other in enumerate(objects):
            if j == i:
                continue
            todo = ~hit & _near(probes, other.pose[:3, 3], other.radius_m)
            if np.any(todo):
                k = np.nonzero(todo)[0]
                sub = [p.take(k) for p in probes]
                hit[k] |= enters_field(other.field, sub, config.collision_tolerance_m, _frame(other.pose))
        blocked[rows] = hit
    return blocked


def _frame(pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return pose[:3, :3], pose[:3, 3]


@dataclass(frozen=True)
class SceneLabels:
    """A scene's labels: per object (scene order) its world grasps and which the scene blocks."""

    objects: tuple[LabelledObject, ...]
    grasps: tuple[WorldGrasps, ...]
    blocked: tuple[np.ndarray, ...]

    def graspness(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(points (P, 3) world, instance index (P,), graspness (P,) in [0, 1]) of every label point."""
        points, owners, values = [], [], []
        for k, (obj, grasps, blocked) in enumerate(zip(self.objects, self.grasps, self.blocked, strict=True)):
            labels = obj.labels
            n_points = labels.mu.shape[0]
            per_point = int(np.prod(labels.mu.shape[1:]))
            good = ~blocked & (grasps.mu <= GRASPNESS_MU_MAX + 1e-9)
            count = np.bincount(grasps.index[good] // per_point, minlength=n_points)
            raw = np.sqrt(count / per_point)
            span = float(raw.max() - raw.min())
            values.append((raw - raw.min()) / span if span > 0 else np.zeros(n_points))
            points.append(labels.points_m.astype(np.float64) @ obj.pose[:3, :3].T + obj.pose[:3, 3])
            owners.append(np.full(n_points, k))
        return np.concatenate(points), np.concatenate(owners), np.concatenate(values)

    def transfer_graspness(
        self, cloud: np.ndarray, instance: np.ndarray, config: SceneLabelConfig
    ) -> np.ndarray:
        """(N,) graspness of observed points (N, 3) with their object index (N,; -1: not an object)."""
        points, owners, values = self.graspness()
        out = np.zeros(len(cloud))
        for k in range(len(self.objects)):
            mine, theirs = instance == k, owners == k
            if not np.any(mine):
                continue
            distance, nearest = KDTree(points[theirs]).query(cloud[mine])
            out[mine] = np.where(distance <= config.transfer_radius_m, values[theirs][nearest], 0.0)
        return out


def scene_labels(
    scene: SceneSpec,
    labels: Mapping[str, ObjectLabels],
    fields: Mapping[str, SdfField],
    config: SceneLabelConfig | None = None,
    spec: GripperSpec = ROBOTIQ_2F85,
) -> SceneLabels:
    """Scene labels of `scene` from its assets' object labels and SDF fields (keyed by asset name)."""
    cfg = config or SceneLabelConfig()
    objects = labelled_objects(scene, labels, fields)
    grasps = tuple(world_grasps(o) for o in objects)
    table = scene.cell.table_top_z_m
    blocked = tuple(blocked_grasps(objects, i, g, table, cfg, spec) for i, g in enumerate(grasps))
    return SceneLabels(tuple(objects), grasps, blocked)
