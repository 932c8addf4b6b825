"""The one place an executor is made for a compiled scene: the arm's or the floating gripper's.

The env, the tests and the benchmarks all call `make_executor`, so the same scene always gets the
same executor, with the one `GripperSpec`, the scene's table height and the given settings.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import mujoco

from harness.errors import ConfigError
from harness.execution.executor import ArmExecutor
from harness.execution.ik import ArmIK
from harness.execution.outcome import GraspOutcome
from harness.execution.phases import ExecutionConfig
from harness.scene.build import robot_handles
from harness.scene.spec import SceneSpec
from harness.sim.robot import ArmConfig, ArmHandles
from policies.grasp import Grasp
from policies.gripper import ROBOTIQ_2F85


class Executor(Protocol):
    """ArmExecutor and FloatingExecutor alike: the simulation they step, and a grasp's outcome."""

    data: mujoco.MjData

    def execute(self, grasp: Grasp, target: str | None) -> GraspOutcome: ...


def make_executor(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    scene: SceneSpec,
    config: ExecutionConfig | None = None,
    ik: ArmIK | Callable[[ArmConfig], ArmIK] | None = None,
) -> Executor:
    """The executor for `scene`'s robot in the model compiled from it.

    Args:
        ik: for the arm, an ArmIK to reuse, or a function giving one for the arm's placement
            (building one takes about 0.6 s, so callers with many scenes cache it); None builds one.
    """
    handles = robot_handles(scene)
    instances = {o.instance: model.body(o.instance).id for o in scene.objects}
    table_z = scene.cell.table_top_z_m
    if isinstance(handles, ArmHandles):
        arm_ik = ik(handles.config) if callable(ik) else ik
        return ArmExecutor(
            model, data, handles, instances, ROBOTIQ_2F85, table_z_m=table_z, config=config, ik=arm_ik
        )
    if handles is None:
        raise ConfigError("a grasp needs a robot; SceneSpec.robot is 'none' (valid: arm, floating)")
    # Imported only when a floating scene is executed: that executor is optional here.
    from harness.execution.floating import FloatingExecutor  # noqa: PLC0415

    return FloatingExecutor(model, data, handles, instances, ROBOTIQ_2F85, table_z_m=table_z, config=config)
