"""Execute one grasp on the UR10e + 2F-85: the shared sequence (harness.execution.phases) via IK.

The arm's part is the plan: IK (mink, on an arm-only copy) for the pre-grasp, for every waypoint of
the straight approach and of the lift, and for the safe-height points of the move to the
pre-grasp. A pre-grasp or waypoint IK cannot reach, or an IK branch switch between neighbouring
waypoints (a singularity on the path), is `unreachable`; the servos then follow the joint-space
waypoints. The shake swings wrists 1 and 3 together: about the approach axis, and about wrist 1's
axis, 0.28 m from the TCP at home, which accelerates a held object at up to ~10 m/s^2.
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np

from harness.execution.ik import ArmIK
from harness.execution.phases import ExecutionConfig, GraspExecutor
from harness.execution.servos import MotionPlan, RobotServos, straight_line
from harness.sim.robot import ArmHandles
from policies.grasp import Grasp
from policies.gripper import GripperSpec

__all__ = ["ARM_SHAKE_JOINTS", "MAX_WAYPOINT_JOINT_STEP_RAD", "ArmExecutor", "ExecutionConfig"]

# A joint jump larger than this between neighbouring approach waypoints means IK switched branches.
MAX_WAYPOINT_JOINT_STEP_RAD = 0.5
# Wrist 1 and wrist 3 (indices into the arm's 6 joints) are the ones the shake swings.
ARM_SHAKE_JOINTS = (3, 5)


class ArmExecutor(GraspExecutor):
    """Runs grasps in one compiled scene (model, data) with a UR10e added by `add_arm`."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        handles: ArmHandles,
        instances: Mapping[str, int],
        gripper: GripperSpec,
        *,
        table_z_m: float = 0.0,
        config: ExecutionConfig | None = None,
        ik: ArmIK | None = None,
    ) -> None:
        """`instances` maps object instance names to their MuJoCo body ids; pass `ik` to reuse one."""
        servos = RobotServos(
            actuators=handles.actuator_ids(model),
            qpos=handles.qpos_indices(model),
            root_body=handles.base_body,
            gripper=handles.gripper,
        )
        super().__init__(model, data, servos, instances, gripper, table_z_m=table_z_m, config=config)
        self.handles = handles
        self.ik = ik or ArmIK(handles.config)

    def plan(self, grasp: Grasp) -> MotionPlan | str:
        """IK for the pre-grasp, the safe-height move, approach and lift, or the reason it failed."""
        tcp, rot = self.gripper.tcp_pose(grasp)
        pre = tcp - self.config.pregrasp_distance_m * rot[:, 0]
        current = self.data.qpos[self.servos.qpos].copy()
        first = self.ik.solve(pre, rot, current)
        if not first.converged:
            return f"pre-grasp out of reach (error {first.position_error_m * 1000:.0f} mm)"
        approach = self._line(pre, tcp, rot, first.joints_rad)
        if isinstance(approach, str):
            return approach
        lifted = tcp + np.array([0.0, 0.0, self.config.criteria.lift_height_m])
        lift = self._line(tcp, lifted, rot, approach[-1])
        if isinstance(lift, str):
            return "lift: " + lift
        move = (*self._safe_waypoints(current, first.joints_rad), first.joints_rad)
        return MotionPlan(move=move, approach=tuple(approach), lift=tuple(lift))

    def shake_target(self, hold: np.ndarray, angle_rad: float) -> np.ndarray:
        """The hold joints with wrist 1 and wrist 3 offset by `angle_rad`."""
        target = hold.copy()
        target[list(ARM_SHAKE_JOINTS)] += angle_rad
        return target

    def _safe_waypoints(self, current: np.ndarray, goal: np.ndarray) -> list[np.ndarray]:
        """Joints above the start and above the goal at the safe height (those IK reaches)."""
        pos, rot = self.ik.tcp_pose(current)
        goal_pos, goal_rot = self.ik.tcp_pose(goal)
        safe_z = self.table_z_m + self.config.safe_height_m
        out: list[np.ndarray] = []
        q = current
        for p, r in (
            (np.r_[pos[:2], max(pos[2], safe_z)], rot),
            (np.r_[goal_pos[:2], max(goal_pos[2], safe_z)], goal_rot),
        ):
            result = self.ik.solve(p, r, q)
            if result.converged:
                q = result.joints_rad
                out.append(q)
        return out

    def _line(
        self, start: np.ndarray, end: np.ndarray, rot: np.ndarray, seed: np.ndarray
    ) -> list[np.ndarray] | str:
        """IK solutions along a straight TCP line (waypoints `waypoint_spacing_m` apart)."""
        out: list[np.ndarray] = []
        q = seed
        for point in straight_line(start, end, self.config.waypoint_spacing_m):
            result = self.ik.solve(point, rot, q)
            if not result.converged:
                return f"waypoint out of reach (error {result.position_error_m * 1000:.0f} mm)"
            if np.max(np.abs(result.joints_rad - q)) > MAX_WAYPOINT_JOINT_STEP_RAD:
                return "IK jumps between waypoints (singularity on the path)"
            q = result.joints_rad
            out.append(q)
        return out
