"""Let a set of placed objects come to rest on the table in MuJoCo and read back their poses.

Settling runs without the robot (it stands clear of the workspace at home) under the scene's
SimOptions, so the recorded poses are the ones the trial model starts from.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from harness.scene.build import compile_scene
from harness.scene.spec import Cell, PlacedObject, SceneAsset, SceneSpec
from harness.sim.options import SimOptions
from harness.sim.stability import check_stable

MAX_SETTLE_S = 3.0
# "At rest": every object's linear and angular speed below these for REST_DURATION_S of sim time
# (the thresholds stable-pose confirmation uses).
REST_LINEAR_SPEED_M_S = 5e-3
REST_ANGULAR_SPEED_RAD_S = 0.05
REST_DURATION_S = 0.1
CHECK_INTERVAL_S = 0.01


@dataclass(frozen=True)
class SettleOutcome:
    """Poses after settling (same order and names as the input), and how it went."""

    objects: tuple[PlacedObject, ...]
    at_rest: bool
    unstable: str | None
    sim_time_s: float

    @property
    def ok(self) -> bool:
        return self.at_rest and self.unstable is None


def _max_speeds(data: mujoco.MjData, dofs: np.ndarray) -> tuple[float, float]:
    """Largest linear and angular speed over free joints starting at `dofs` (each 6 dofs)."""
    if dofs.size == 0:
        return 0.0, 0.0
    qvel = data.qvel[dofs[:, None] + np.arange(6)]
    return float(np.linalg.norm(qvel[:, :3], axis=1).max()), float(np.linalg.norm(qvel[:, 3:], axis=1).max())


def settle_objects(
    objects: Sequence[PlacedObject],
    assets_by_name: Mapping[str, SceneAsset],
    cell: Cell,
    options: SimOptions | None = None,
    max_time_s: float = MAX_SETTLE_S,
) -> SettleOutcome:
    """Simulate `objects` from their poses at zero velocity until all rest (or max_time_s)."""
    scene = SceneSpec(objects=tuple(objects), robot="none", cell=cell)
    model, data = compile_scene(scene, assets_by_name, options)
    dofs = np.array([int(model.joint(f"{o.instance}/free").dofadr[0]) for o in objects], dtype=np.int64)
    steps_per_check = max(1, round(CHECK_INTERVAL_S / model.opt.timestep))
    rest_since: float | None = None
    unstable: str | None = None
    while data.time < max_time_s:
        mujoco.mj_step(model, data, nstep=steps_per_check)
        unstable = check_stable(model, data)
        if unstable is not None:
            break
        linear, angular = _max_speeds(data, dofs)
        if linear < REST_LINEAR_SPEED_M_S and angular < REST_ANGULAR_SPEED_RAD_S:
            rest_since = data.time if rest_since is None else rest_since
            if data.time - rest_since >= REST_DURATION_S:
                break
        else:
            rest_since = None
    at_rest = unstable is None and rest_since is not None and data.time - rest_since >= REST_DURATION_S
    settled = []
    for placed in objects:
        body = model.body(placed.instance).id
        tf = np.eye(4)
        tf[:3, :3] = data.xmat[body].reshape(3, 3)
        tf[:3, 3] = data.xpos[body]
        settled.append(PlacedObject.from_transform(placed.instance, placed.asset, tf))
    return SettleOutcome(tuple(settled), at_rest, unstable, float(data.time))
