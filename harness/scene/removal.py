"""After a grasp: the scene without the grasped object, the rest settled where the attempt left them.

Clutter-removal protocols (VGN, GIGA) continue from the physical aftermath of an attempt: objects
the gripper pushed stay pushed, objects knocked off the table are gone. So the next scene takes
every remaining object at its *current* pose (read from MjData after the attempt, not the poses the
scene started from), lets them come to rest in MuJoCo without the robot (`settle_objects`), and
drops those whose centre of mass ended outside the workspace. The result is again a settled
SceneSpec, so the next trial model starts at rest exactly as a freshly generated scene does.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from harness.scene.isolated import com_world_m
from harness.scene.settle import MAX_SETTLE_S, settle_objects
from harness.scene.spec import Cell, PlacedObject, SceneAsset, SceneError, SceneSpec
from harness.sim.options import SimOptions

# A resting centre of mass may sit this far below the table top (contact penetration) and still
# count as on the table; the same tolerance scene generation uses.
TABLE_TOLERANCE_M = 0.005

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ResettleOutcome:
    """The next scene and what happened on the way to it.

    Attributes:
        scene: the remaining objects at their settled poses (robot, cell and seed unchanged).
        removed: the instance taken out (the grasped object), or None.
        fell_off: instances dropped because their COM left the workspace, in scene order.
        at_rest: whether every remaining object came to rest within the settle time.
    """

    scene: SceneSpec
    removed: str | None
    fell_off: tuple[str, ...]
    at_rest: bool

    def to_json(self) -> dict[str, object]:
        return {
            "removed": self.removed,
            "fell_off": list(self.fell_off),
            "at_rest": self.at_rest,
        }


def current_pose(model: mujoco.MjModel, data: mujoco.MjData, instance: str) -> np.ndarray:
    """(4, 4) world pose of an object body now (data's xpos/xmat: needs mj_forward or a step)."""
    body = model.body(instance).id
    tf = np.eye(4)
    tf[:3, :3] = data.xmat[body].reshape(3, 3)
    tf[:3, 3] = data.xpos[body]
    return tf


def on_table(asset: SceneAsset, placed: PlacedObject, cell: Cell, *, check_top: bool = True) -> bool:
    """Whether the COM lies in the workspace box (bottom lowered by TABLE_TOLERANCE_M).

    `check_top=False` ignores the workspace's upper face: an object still rising or held above
    the pile has not fallen off.
    """
    com = com_world_m(asset, placed.transform())
    low = np.asarray(cell.workspace_low_m) - (0.0, 0.0, TABLE_TOLERANCE_M)
    high = np.asarray(cell.workspace_high_m)
    if not check_top:
        high = np.array([high[0], high[1], np.inf])
    return bool(np.all(com >= low) and np.all(com <= high))


def resettle(
    scene: SceneSpec,
    model: mujoco.MjModel,
    data: mujoco.MjData,
    assets_by_name: Mapping[str, SceneAsset],
    *,
    remove: str | None = None,
    options: SimOptions | None = None,
    max_time_s: float = MAX_SETTLE_S,
) -> ResettleOutcome:
    """`scene` without `remove` (None: nothing removed), the others settled from their poses in `data`.

    `model`/`data` are the compiled scene after the attempt (any robot; the robot is not part of
    the settle). Raises SceneError when `remove` is not in the scene or a pose is not finite
    (a `sim_unstable` attempt: rebuild from the scene as it was before it instead) or the settle
    itself goes unstable.
    """
    names = [o.instance for o in scene.objects]
    if remove is not None and remove not in names:
        raise SceneError(f"cannot remove {remove!r}: the scene holds {names}")
    kept: list[PlacedObject] = []
    fell_off: list[str] = []
    for placed in scene.objects:
        if placed.instance == remove:
            continue
        tf = current_pose(model, data, placed.instance)
        if not np.all(np.isfinite(tf)):
            raise SceneError(
                f"{placed.instance}: its pose in data is not finite (the simulation diverged); "
                "rebuild from the scene before the attempt"
            )
        now = PlacedObject.from_transform(placed.instance, placed.asset, tf)
        # Already off the table (on the floor, beside it): no need to simulate its fall.
        if on_table(assets_by_name[placed.asset], now, scene.cell, check_top=False):
            kept.append(now)
        else:
            fell_off.append(placed.instance)
    at_rest = True
    if kept:
        outcome = settle_objects(kept, assets_by_name, scene.cell, options, max_time_s)
        if outcome.unstable is not None:
            raise SceneError(f"the remaining objects did not settle stably: {outcome.unstable}")
        at_rest = outcome.at_rest
        settled = [p for p in outcome.objects if on_table(assets_by_name[p.asset], p, scene.cell)]
        left = {p.instance for p in outcome.objects} - {p.instance for p in settled}
        fell_off.extend(left)
        kept = settled
    order = {name: i for i, name in enumerate(names)}
    fell = tuple(sorted(fell_off, key=order.__getitem__))
    if fell:
        _log.info("objects left the workspace and were dropped from the scene: %s", list(fell))
    next_scene = SceneSpec(objects=tuple(kept), robot=scene.robot, cell=scene.cell, seed=scene.seed)
    return ResettleOutcome(next_scene, remove, fell, at_rest)


def remove_and_resettle(
    scene: SceneSpec,
    model: mujoco.MjModel,
    data: mujoco.MjData,
    instance: str | None,
    assets_by_name: Mapping[str, SceneAsset],
    options: SimOptions | None = None,
) -> SceneSpec:
    """The SceneSpec without `instance`, the others settled from their current poses in `data`.

    Objects that fell off the table are dropped (logged at INFO); `resettle` returns the same
    scene together with that report.
    """
    return resettle(scene, model, data, assets_by_name, remove=instance, options=options).scene
