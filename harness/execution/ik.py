"""Inverse kinematics of the UR10e + 2F-85 TCP with mink, on an arm-only copy of the model.

The copy has the same base placement as the scene, so targets are world poses; solving on it
keeps object joints and contacts out of the problem and makes IK independent of the scene.
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from harness.sim.options import SimOptions
from harness.sim.robot import ArmConfig, ArmHandles, add_arm

# Converged means within these of the target: well under the 2F-85 pad width and a degree.
POSITION_TOLERANCE_M = 1e-3
ORIENTATION_TOLERANCE_RAD = np.deg2rad(1.0)


@dataclass(frozen=True)
class IKConfig:
    """mink settings: integration step, iteration cap, damping and task weights."""

    max_iterations: int = 300
    step_s: float = 0.05
    damping: float = 1e-3
    position_cost: float = 1.0
    orientation_cost: float = 1.0
    posture_cost: float = 1e-3


@dataclass(frozen=True)
class IKResult:
    """Arm joint angles (6,) in radians, and how close the TCP came to the target."""

    joints_rad: np.ndarray
    position_error_m: float
    orientation_error_rad: float
    iterations: int

    @property
    def converged(self) -> bool:
        return self.position_error_m <= POSITION_TOLERANCE_M and (
            self.orientation_error_rad <= ORIENTATION_TOLERANCE_RAD
        )


class ArmIK:
    """IK for one arm placement; reuse it for every target of a scene (compiles once)."""

    def __init__(self, arm: ArmConfig, config: IKConfig | None = None) -> None:
        spec = mujoco.MjSpec()
        SimOptions().apply(spec)
        self.handles: ArmHandles = add_arm(spec, arm)
        self.model = spec.compile()
        self.config = config or IKConfig()
        self._qadr = self.handles.qpos_indices(self.model)
        self._configuration = mink.Configuration(self.model)
        self._task = mink.FrameTask(
            frame_name=self.handles.gripper.tcp_site,
            frame_type="site",
            position_cost=self.config.position_cost,
            orientation_cost=self.config.orientation_cost,
            lm_damping=self.config.damping,
        )
        self._posture = mink.PostureTask(self.model, cost=self.config.posture_cost)
        self._limits = [mink.ConfigurationLimit(self.model)]

    def solve(self, position_m: np.ndarray, rotation: np.ndarray, seed_rad: np.ndarray) -> IKResult:
        """Joint angles putting the TCP at `position_m` (3,) with axes `rotation` (3, 3), from a seed (6,)."""
        q = self.model.qpos0.copy()
        q[self._qadr] = np.asarray(seed_rad, dtype=np.float64)
        self._configuration.update(q)
        self._posture.set_target(q)
        target = mink.SE3.from_rotation_and_translation(
            mink.SO3.from_matrix(np.asarray(rotation, dtype=np.float64)),
            np.asarray(position_m, dtype=np.float64),
        )
        self._task.set_target(target)
        iterations = 0
        pos_err, rot_err = self._errors()
        while iterations < self.config.max_iterations and not (
            pos_err <= POSITION_TOLERANCE_M / 4 and rot_err <= ORIENTATION_TOLERANCE_RAD / 4
        ):
            iterations += 1
            velocity = mink.solve_ik(
                self._configuration,
                [self._task, self._posture],
                self.config.step_s,
                solver="daqp",
                damping=self.config.damping,
                limits=self._limits,
            )
            self._configuration.integrate_inplace(velocity, self.config.step_s)
            pos_err, rot_err = self._errors()
        return IKResult(
            joints_rad=self._configuration.q[self._qadr].copy(),
            position_error_m=pos_err,
            orientation_error_rad=rot_err,
            iterations=iterations,
        )

    def tcp_pose(self, joints_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Forward kinematics: TCP position (3,) and rotation (3, 3) for arm joints (6,)."""
        q = self.model.qpos0.copy()
        q[self._qadr] = joints_rad
        self._configuration.update(q)
        pose = self._configuration.get_transform_frame_to_world(self.handles.gripper.tcp_site, "site")
        return pose.translation(), pose.rotation().as_matrix()

    def _errors(self) -> tuple[float, float]:
        error = self._task.compute_error(self._configuration)  # (6,): translation, then rotation
        return float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))
