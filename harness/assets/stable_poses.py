"""Stable resting poses of an object on a table: analytic candidates confirmed by MuJoCo drops.

trimesh's quasi-static analysis (COM projection inside a convex-hull facet) proposes poses; each is
dropped from 1 mm in MuJoCo under the project's `SimOptions`, and only poses the simulator agrees
come to rest in are kept, stored in their settled state so scenes built from them start at rest.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import trimesh

from harness.assets.mjcf import object_spec
from harness.assets.physics import PhysicalProperties
from harness.errors import AssetError
from harness.sim.options import SimOptions
from harness.sim.stability import check_stable

logger = logging.getLogger(__name__)

OBJECT_NAME = "object"
# Drop from this gap between the lowest hull vertex and the table, at zero velocity.
DROP_CLEARANCE_M = 1e-3
MAX_SETTLE_TIME_S = 2.0
# "At rest": COM speed and angular speed below these for REST_DURATION_S of sim time.
REST_LINEAR_SPEED_M_S = 5e-3
REST_ANGULAR_SPEED_RAD_S = 0.05
REST_DURATION_S = 0.1
# How often (sim time) the rest, stability and penetration checks run between steps.
CHECK_INTERVAL_S = 0.01
# A drop is confirmed if the object-frame down direction moved less than this.
DOWN_TOLERANCE_DEG = 10.0
# Poses whose object-frame down directions are closer than this are one pose.
POSE_SEPARATION_DEG = 15.0
# At most this many drops per object (analytic candidates plus poses they rolled into).
MAX_CANDIDATES_TRIED = 12
_WORLD_DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True, eq=False)
class SettleResult:
    """Outcome of one drop. Arrays: rotation (3, 3) object->world, position_m (3,) world origin."""

    rotation: np.ndarray
    position_m: np.ndarray
    at_rest: bool
    rest_time_s: float | None  # sim time at which the final rest window began
    sim_time_s: float
    unstable: str | None  # check_stable's reason, or None
    max_penetration_m: float

    @property
    def ok(self) -> bool:
        """Came to rest without any instability."""
        return self.at_rest and self.unstable is None


@dataclass(frozen=True)
class StablePose:
    """A resting pose with the object's COM over the table origin.

    Attributes:
        rotation: 3x3 rotation, object frame -> world (rows of the matrix).
        z_m: height of the object-frame origin above the table top (z=0), as settled in MuJoCo.
        probability: trimesh's quasi-static probability of landing in this pose.
        drift_deg: change of the object-frame down direction during the MuJoCo drop.
        settle_time_s: sim time from release until the object was at rest.
        origin_xy_m: world x, y of the object-frame origin that puts the COM over (0, 0).
    """

    rotation: tuple[tuple[float, ...], ...]
    z_m: float
    probability: float
    drift_deg: float
    settle_time_s: float
    origin_xy_m: tuple[float, float] = (0.0, 0.0)

    @property
    def rotation_matrix(self) -> np.ndarray:
        """(3, 3) float64."""
        return np.asarray(self.rotation, dtype=np.float64)

    @property
    def down_object(self) -> np.ndarray:
        """(3,) unit vector, object frame, that points to world -z in this pose."""
        return self.rotation_matrix.T @ _WORLD_DOWN

    def transform(self) -> np.ndarray:
        """(4, 4) float64 object -> world placing the object at rest with its COM over (0, 0)."""
        tf = np.eye(4)
        tf[:3, :3] = self.rotation_matrix
        tf[:3, 3] = (self.origin_xy_m[0], self.origin_xy_m[1], self.z_m)
        return tf

    def to_json(self) -> dict[str, Any]:
        """A JSON-serialisable dict (floats and lists only)."""
        return {
            "rotation": [list(row) for row in self.rotation],
            "z_m": self.z_m,
            "probability": self.probability,
            "drift_deg": self.drift_deg,
            "settle_time_s": self.settle_time_s,
            "origin_xy_m": list(self.origin_xy_m),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any], source: str = "stable pose") -> StablePose:
        """Inverse of `to_json`; raises AssetError naming `source` if the rotation is malformed."""
        rotation = np.asarray(data["rotation"], dtype=np.float64)
        if rotation.shape != (3, 3) or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6):
            raise AssetError(source, "stored rotation is not a 3x3 rotation matrix", "recompute stable poses")
        origin = data.get("origin_xy_m", (0.0, 0.0))
        return cls(
            rotation=_as_tuple(rotation),
            z_m=float(data["z_m"]),
            probability=float(data["probability"]),
            drift_deg=float(data["drift_deg"]),
            settle_time_s=float(data["settle_time_s"]),
            origin_xy_m=(float(origin[0]), float(origin[1])),
        )


def _as_tuple(rotation: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(x) for x in row) for row in rotation)


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


class _Dropper:
    """One compiled table + object model, reused for every drop of that object."""

    def __init__(
        self,
        hulls: Sequence[tuple[np.ndarray, np.ndarray]],
        physics: PhysicalProperties,
        options: SimOptions,
        source: str,
    ) -> None:
        spec = object_spec(hulls, physics, OBJECT_NAME, options=options)
        try:
            self.model = spec.compile()
        except ValueError as error:
            raise AssetError(
                source, f"MuJoCo cannot compile the object: {error}", "repair the mesh"
            ) from error
        self.data = mujoco.MjData(self.model)
        self.vertices = np.concatenate([np.asarray(v, dtype=np.float64) for v, _ in hulls])  # (N, 3)
        self.com = np.asarray(physics.com_m, dtype=np.float64)  # (3,)
        self.steps_per_check = max(1, round(CHECK_INTERVAL_S / self.model.opt.timestep))
        self.body_id = self.model.body(OBJECT_NAME).id

    def settle(self, rotation: np.ndarray, max_time_s: float) -> SettleResult:
        model, data = self.model, self.data
        mujoco.mj_resetData(model, data)
        lowest = float((self.vertices @ rotation.T)[:, 2].min())
        data.qpos[:2] = -(rotation @ self.com)[:2]
        data.qpos[2] = DROP_CLEARANCE_M - lowest
        mujoco.mju_mat2Quat(data.qpos[3:7], np.ascontiguousarray(rotation).ravel())
        mujoco.mj_forward(model, data)
        rest_since: float | None = None
        penetration = 0.0
        unstable: str | None = None
        while data.time < max_time_s:
            mujoco.mj_step(model, data, self.steps_per_check)
            unstable = check_stable(model, data)
            if unstable is not None:
                break
            if data.ncon:
                penetration = max(penetration, -float(data.contact.dist[: data.ncon].min()))
            if self._is_slow():
                rest_since = data.time if rest_since is None else rest_since
                if data.time - rest_since >= REST_DURATION_S:
                    break
            else:
                rest_since = None
        final = np.empty(9)
        quat = data.qpos[3:7] / np.linalg.norm(data.qpos[3:7])
        mujoco.mju_quat2Mat(final, quat)
        at_rest = unstable is None and rest_since is not None and data.time - rest_since >= REST_DURATION_S
        return SettleResult(
            rotation=final.reshape(3, 3),
            position_m=data.qpos[:3].copy(),
            at_rest=at_rest,
            rest_time_s=rest_since if at_rest else None,
            sim_time_s=float(data.time),
            unstable=unstable,
            max_penetration_m=penetration,
        )

    def _is_slow(self) -> bool:
        qvel = self.data.qvel
        omega_local = qvel[3:6]  # free joint: angular velocity in the body frame
        rotation = self.data.xmat[self.body_id].reshape(3, 3)
        v_com = qvel[:3] + rotation @ np.cross(omega_local, self.com)  # origin velocity is world-frame
        return bool(
            np.linalg.norm(v_com) < REST_LINEAR_SPEED_M_S
            and np.linalg.norm(omega_local) < REST_ANGULAR_SPEED_RAD_S
        )


def settle_on_table(
    hulls: Sequence[tuple[np.ndarray, np.ndarray]],
    physics: PhysicalProperties,
    rotation: np.ndarray,
    *,
    options: SimOptions | None = None,
    max_time_s: float = MAX_SETTLE_TIME_S,
    source: str = OBJECT_NAME,
) -> SettleResult:
    """Drop the object (rotation (3, 3) object->world) from 1 mm onto a table and simulate to rest.

    Raises AssetError naming `source` if the model does not compile.
    """
    dropper = _Dropper(hulls, physics, options or SimOptions(), source)
    return dropper.settle(np.asarray(rotation, dtype=np.float64), max_time_s)


def _check_com_inside(mesh: trimesh.Trimesh, com: np.ndarray, source: str) -> None:
    # trimesh's sampler loops forever on a COM that is not strictly inside the convex hull.
    hull = mesh.convex_hull
    dots = np.einsum("ij,ij->i", com - hull.triangles_center, hull.face_normals)
    if not np.all(dots < 0):
        raise AssetError(
            source,
            "the centre of mass is not inside the mesh's convex hull",
            "check the mesh's scale/mass or repair it",
        )


def analytic_poses(mesh: trimesh.Trimesh, com: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """trimesh's quasi-static resting poses: (rotation (3, 3) object -> world, probability), most
    probable first; deterministic (no sampling noise)."""
    transforms, probs = trimesh.poses.compute_stable_poses(
        mesh, center_mass=com, n_samples=1, sigma=0.0, seed=0
    )
    return [(np.asarray(tf[:3, :3], dtype=np.float64), float(probs[i])) for i, tf in enumerate(transforms)]


def find_stable_poses(
    mesh: trimesh.Trimesh,
    hulls: Sequence[tuple[np.ndarray, np.ndarray]],
    physics: PhysicalProperties,
    *,
    source: str,
    max_poses: int = 5,
    min_separation_deg: float = POSE_SEPARATION_DEG,
    options: SimOptions | None = None,
) -> tuple[StablePose, ...]:
    """Up to `max_poses` MuJoCo-confirmed resting poses, most probable first.

    Poses are distinct by their object-frame down direction (at least `min_separation_deg` apart).
    A candidate that rolls into another pose puts that pose on the list of candidates; its
    probability is the analytic one of the matching candidate (0 if trimesh did not propose it).

    Raises:
        AssetError: naming `source`, if no pose confirms or the model does not compile.
    """
    started = time.perf_counter()
    com = np.asarray(physics.com_m, dtype=np.float64)
    _check_com_inside(mesh, com, source)
    analytic = analytic_poses(mesh, com)
    downs = [r.T @ _WORLD_DOWN for r, _ in analytic]
    dropper = _Dropper(hulls, physics, options or SimOptions(), source)

    queue = list(analytic)  # (rotation, probability), most probable first
    tried: list[np.ndarray] = []  # object-frame down directions already dropped
    poses: list[StablePose] = []  # confirmed and distinct, in the order found
    while queue and len(tried) < MAX_CANDIDATES_TRIED and len(poses) < max_poses:
        rotation, probability = queue.pop(0)
        down = rotation.T @ _WORLD_DOWN
        if any(_angle_deg(down, p.down_object) < min_separation_deg for p in poses):
            continue
        tried.append(down)
        result = dropper.settle(rotation, MAX_SETTLE_TIME_S)
        if not result.ok:
            logger.debug("%s: candidate did not settle (%s)", source, result.unstable or "still moving")
            continue
        final_down = result.rotation.T @ _WORLD_DOWN
        drift = _angle_deg(down, final_down)
        if drift < DOWN_TOLERANCE_DEG:
            if all(_angle_deg(final_down, p.down_object) >= min_separation_deg for p in poses):
                poses.append(_pose_from(result, com, probability, drift))
        elif all(_angle_deg(final_down, d) >= min_separation_deg for d in tried):
            # It rolled into a pose not tried yet: drop that pose too, at its analytic probability.
            near = [
                p
                for d, (_, p) in zip(downs, analytic, strict=True)
                if _angle_deg(d, final_down) < DOWN_TOLERANCE_DEG
            ]
            rolled = max(near, default=0.0)
            index = next((i for i, (_, p) in enumerate(queue) if p < rolled), len(queue))
            queue.insert(index, (result.rotation, rolled))
    if not poses:
        raise AssetError(
            source, "no stable resting pose found in MuJoCo", "check the mesh's scale/mass or repair it"
        )
    poses.sort(key=lambda p: -p.probability)
    elapsed = time.perf_counter() - started
    logger.info("%s: %d stable poses from %d drops in %.3f s", source, len(poses), len(tried), elapsed)
    return tuple(poses)


def _pose_from(result: SettleResult, com: np.ndarray, probability: float, drift_deg: float) -> StablePose:
    origin_xy = -(result.rotation @ com)[:2]
    return StablePose(
        rotation=_as_tuple(result.rotation),
        z_m=float(result.position_m[2]),
        probability=probability,
        drift_deg=drift_deg,
        settle_time_s=float(result.rest_time_s or 0.0),
        origin_xy_m=(float(origin_xy[0]), float(origin_xy[1])),
    )
