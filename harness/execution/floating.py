"""Execute one grasp with the floating 2F-85: the shared sequence, servo targets in closed form.

The VGN/GIGA anchors teleport a floating hand to the pre-grasp. Here the floating base is moved
by its own position servos through the same phases as the arm (safe-height move, straight
approach, ramped close, lift, hold, shake), so the two embodiments differ only in what an arm
adds: reachability, IK branches and the links' own collisions. The base's joint targets for a TCP
pose come from `GripperHandles.joint_targets`; the only `unreachable` is a TCP position outside
the slide ranges. The shake mimics the arm's: a swing about the approach axis (wrist 3) and one
about the closing axis through a pivot where the UR10e's wrist 1 would be, so a held object feels
the same accelerations; swinging the hinges alone would pivot at the TCP and barely load it.
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from harness.execution.phases import ExecutionConfig, GraspExecutor
from harness.execution.servos import MotionPlan, RobotServos, straight_line
from harness.sim.floating import TOP_DOWN, GripperHandles
from policies.grasp import Grasp
from policies.gripper import GripperSpec

# The base's joints are x, y, z (slides, world metres of the TCP), then yaw, pitch, roll hinges.
N_SLIDES = 3
# The UR10e's wrist-1 axis lies 0.256 m behind the TCP along the approach at home (0.28 m from it).
SHAKE_PIVOT_BEHIND_TCP_M = 0.256


class FloatingExecutor(GraspExecutor):
    """Runs grasps in one compiled scene (model, data) with a gripper added by `add_floating_gripper`."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        handles: GripperHandles,
        instances: Mapping[str, int],
        gripper: GripperSpec,
        *,
        table_z_m: float = 0.0,
        config: ExecutionConfig | None = None,
    ) -> None:
        """`instances` maps object instance names to their MuJoCo body ids."""
        servos = RobotServos(
            actuators=handles.actuator_ids(model),
            qpos=handles.qpos_indices(model),
            root_body=handles.carrier_body,
            gripper=handles.gripper,
        )
        super().__init__(model, data, servos, instances, gripper, table_z_m=table_z_m, config=config)
        self.handles = handles
        ranges = np.array([model.joint(j).range for j in handles.joints[:N_SLIDES]])
        self._slide_low_m, self._slide_high_m = ranges[:, 0], ranges[:, 1]

    def plan(self, grasp: Grasp) -> MotionPlan | str:
        """Base targets for the safe-height move, approach and lift, or which slide range a point leaves."""
        tcp, rot = self.gripper.tcp_pose(grasp)
        pre = tcp - self.config.pregrasp_distance_m * rot[:, 0]
        lifted = tcp + np.array([0.0, 0.0, self.config.criteria.lift_height_m])
        safe_z = self.table_z_m + self.config.safe_height_m
        current = self.data.qpos[self.servos.qpos].copy()
        goal = self.handles.joint_targets(pre, rot)
        above_start, above_goal = current.copy(), goal.copy()
        above_start[2] = max(current[2], safe_z)
        above_goal[2] = max(goal[2], safe_z)
        move = (above_start, above_goal, goal)
        spacing = self.config.waypoint_spacing_m
        approach = tuple(self.handles.joint_targets(p, rot) for p in straight_line(pre, tcp, spacing))
        lift = tuple(self.handles.joint_targets(p, rot) for p in straight_line(tcp, lifted, spacing))
        for q in (*move, *approach, *lift):
            position = q[:N_SLIDES]
            if np.any(position < self._slide_low_m) or np.any(position > self._slide_high_m):
                return f"TCP {np.round(position, 3).tolist()} m is outside the floating base's slide ranges"
        return MotionPlan(move=move, approach=approach, lift=lift)

    def shake_target(self, hold: np.ndarray, angle_rad: float) -> np.ndarray:
        """Base targets with the gripper turned by `angle_rad` about its approach axis and swung
        by as much about its closing axis through a pivot `SHAKE_PIVOT_BEHIND_TCP_M` behind it."""
        position = hold[:N_SLIDES]
        rotation = Rotation.from_euler("ZYX", hold[N_SLIDES:]).as_matrix() @ TOP_DOWN
        approach, closing = rotation[:, 0], rotation[:, 1]
        pivot = position - SHAKE_PIVOT_BEHIND_TCP_M * approach
        swing = Rotation.from_rotvec(angle_rad * closing)
        turned = swing * Rotation.from_rotvec(angle_rad * approach)
        target = self.handles.joint_targets(
            pivot + swing.apply(position - pivot), turned.as_matrix() @ rotation
        )
        # Euler angles wrap at +-pi: keep the hinge targets next to the hold's.
        target[N_SLIDES:] = hold[N_SLIDES:] + np.angle(np.exp(1j * (target[N_SLIDES:] - hold[N_SLIDES:])))
        return target
