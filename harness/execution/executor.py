"""Execute one grasp on the UR10e + 2F-85: reach, approach, close, lift, hold, shake; judge it.

Sequence (every phase stepped in MuJoCo under the arm's own position servos):
1. IK for the pre-grasp (`pregrasp_distance_m` back along the approach), the grasp and the lifted
   pose, and for every waypoint of the straight approach; any failure is `unreachable`.
2. Move to the pre-grasp through a safe height above the table (joint-space interpolation between
   IK solutions), with the gripper open. Any contact of the robot with the table or an object is
   `approach_collision`.
3. Straight approach to the grasp along its approach axis (Cartesian waypoints every centimetre).
   Touching the table is `approach_collision`; pushing an object is physics, not an error.
4. Close with a ramped target (a step tunnels the fingers through thin walls), then settle.
5. Lift straight up by `lift_height_m`, hold, and optionally shake the wrist.
6. The success predicate (harness.execution.predicate) decides the cause. MuJoCo warnings or
   non-finite state at any phase end the attempt as `sim_unstable`.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import mujoco
import numpy as np

from harness.execution.ik import ArmIK, IKResult
from harness.execution.outcome import Cause, GraspOutcome
from harness.execution.predicate import SuccessCriteria, bodies_between_pads, judge_hold, judge_shake
from harness.sim.robot import GRIPPER_CTRL_CLOSED, GRIPPER_CTRL_OPEN, ArmHandles
from harness.sim.stability import check_stable
from policies.grasp import Grasp
from policies.gripper import GripperSpec

# A joint jump larger than this between neighbouring approach waypoints means IK switched branches.
MAX_WAYPOINT_JOINT_STEP_RAD = 0.5


@dataclass(frozen=True)
class ExecutionConfig:
    """Timing and geometry of the grasp sequence (protocol-independent execution settings)."""

    pregrasp_distance_m: float = 0.10
    safe_height_m: float = 0.35
    move_duration_s: float = 1.5
    approach_speed_m_s: float = 0.1
    waypoint_spacing_m: float = 0.01
    close_duration_s: float = 0.8
    close_settle_s: float = 0.3
    lift_duration_s: float = 1.0
    hold_duration_s: float = 1.0
    shake: bool = False
    shake_amplitude_rad: float = 0.25
    shake_cycles: int = 2
    shake_period_s: float = 0.5
    criteria: SuccessCriteria = field(default_factory=SuccessCriteria)


class _Unstable(Exception):
    pass


class ArmExecutor:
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
        """`instances` maps object instance names to their MuJoCo body ids."""
        self.model, self.data, self.handles, self.gripper = model, data, handles, gripper
        self.config = config or ExecutionConfig()
        self.table_z_m = table_z_m
        self.ik = ik or ArmIK(handles.config)
        self._qadr = handles.qpos_indices(model)
        self._arm_act = handles.actuator_ids(model)
        self._grip_act = model.actuator(handles.gripper.actuator).id
        self._tcp = model.site(handles.gripper.tcp_site).id
        self._body_instance = {int(b): name for name, b in instances.items()}
        pads = handles.gripper.pad_geoms
        self._left = [model.geom(g).id for g in pads if "left" in g.rsplit("/", 1)[-1]]
        self._right = [model.geom(g).id for g in pads if "right" in g.rsplit("/", 1)[-1]]
        self._robot_geoms = self._subtree_geoms(model.body(handles.base_body).id)

    def execute(self, grasp: Grasp, target: str | None) -> GraspOutcome:
        """Attempt `grasp` aimed at instance `target`; returns the outcome with its cause."""
        timings: dict[str, float] = {}
        clock = time.perf_counter()

        def lap(phase: str) -> None:
            nonlocal clock
            now = time.perf_counter()
            timings[phase] = round(now - clock, 4)
            clock = now

        try:
            plan = self._plan(grasp)
            lap("ik")
            if isinstance(plan, str):
                return GraspOutcome(Cause.UNREACHABLE, target=target, detail=plan, timings_s=timings)
            q_pre, approach, lift = plan
            self._set_gripper(GRIPPER_CTRL_OPEN)
            if self._move_to(q_pre) or self._follow(
                approach, self.config.waypoint_spacing_m / self.config.approach_speed_m_s, table_only=True
            ):
                lap("approach")
                return GraspOutcome(Cause.APPROACH_COLLISION, target=target, timings_s=timings)
            lap("approach")
            self._close()
            held_close = self._held()
            ref = self._reference(held_close, target)
            z0, rel0 = self._object_state(ref) if ref else (0.0, np.zeros(3))
            lap("close")
            self._follow(lift, self.config.lift_duration_s / max(len(lift), 1), table_only=None)
            self._run(self.config.hold_duration_s)
            held_hold = self._held()
            z1, rel1 = self._object_state(ref) if ref else (0.0, np.zeros(3))
            lap("lift_hold")
            lift_m, slip_m = z1 - z0, float(np.linalg.norm(rel1 - rel0))
            cause = judge_hold(
                target=target,
                held_after_close=held_close,
                held_after_hold=held_hold,
                lift_m=lift_m,
                slip_m=slip_m,
                criteria=self.config.criteria,
            )
            held = ref if ref in held_hold else None
            if cause is Cause.SUCCESS and self.config.shake and held is not None:
                self._shake()
                cause = judge_shake(self._held(), held)
                lap("shake")
            return GraspOutcome(
                cause, target=target, held=held, lift_m=lift_m, slip_m=slip_m, timings_s=timings
            )
        except _Unstable as exc:
            return GraspOutcome(Cause.SIM_UNSTABLE, target=target, detail=str(exc), timings_s=timings)

    def _plan(self, grasp: Grasp) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray]] | str:
        """IK for pre-grasp, approach waypoints and lift waypoints, or the reason it failed."""
        tcp, rot = self.gripper.tcp_pose(grasp)
        approach_axis = rot[:, 0]
        pre = tcp - self.config.pregrasp_distance_m * approach_axis
        seed = self.data.qpos[self._qadr].copy()
        first = self.ik.solve(pre, rot, seed)
        if not first.converged:
            return f"pre-grasp out of reach (error {first.position_error_m * 1000:.0f} mm)"
        approach = self._line(pre, tcp, rot, first)
        if isinstance(approach, str):
            return approach
        lifted = tcp + np.array([0.0, 0.0, self.config.criteria.lift_height_m])
        lift = self._line(tcp, lifted, rot, IKResult(approach[-1], 0.0, 0.0, 0))
        if isinstance(lift, str):
            return "lift: " + lift
        return first.joints_rad, approach, lift

    def _line(
        self, start: np.ndarray, end: np.ndarray, rot: np.ndarray, seed: IKResult
    ) -> list[np.ndarray] | str:
        """IK solutions along a straight TCP line (waypoints `waypoint_spacing_m` apart)."""
        n = max(2, int(np.ceil(np.linalg.norm(end - start) / self.config.waypoint_spacing_m)) + 1)
        out: list[np.ndarray] = []
        q = seed.joints_rad
        for s in np.linspace(0.0, 1.0, n)[1:]:
            result = self.ik.solve(start + s * (end - start), rot, q)
            if not result.converged:
                return f"waypoint out of reach (error {result.position_error_m * 1000:.0f} mm)"
            if np.max(np.abs(result.joints_rad - q)) > MAX_WAYPOINT_JOINT_STEP_RAD:
                return "IK jumps between waypoints (singularity on the path)"
            q = result.joints_rad
            out.append(q)
        return out

    def _move_to(self, q_goal: np.ndarray) -> bool:
        """Joint-space move via a safe height; True if the robot touched anything."""
        pos, rot = self.ik.tcp_pose(self.data.qpos[self._qadr].copy())
        goal_pos, goal_rot = self.ik.tcp_pose(q_goal)
        safe_z = self.table_z_m + self.config.safe_height_m
        waypoints = []
        q = self.data.qpos[self._qadr].copy()
        for p, r in (
            (np.r_[pos[:2], max(pos[2], safe_z)], rot),
            (np.r_[goal_pos[:2], max(goal_pos[2], safe_z)], goal_rot),
        ):
            result = self.ik.solve(p, r, q)
            if result.converged:
                q = result.joints_rad
                waypoints.append(q)
        waypoints.append(q_goal)
        segment_s = self.config.move_duration_s / len(waypoints)
        start = self.data.qpos[self._qadr].copy()
        for goal in waypoints:
            if self._interpolate(start, goal, segment_s, table_only=False):
                return True
            start = goal
        return False

    def _follow(self, waypoints: list[np.ndarray], seconds_each: float, *, table_only: bool | None) -> bool:
        start = self.data.qpos[self._qadr].copy()
        for goal in waypoints:
            if self._interpolate(start, goal, seconds_each, table_only=table_only):
                return True
            start = goal
        return False

    def _interpolate(
        self, start: np.ndarray, goal: np.ndarray, seconds: float, *, table_only: bool | None
    ) -> bool:
        """Servo from start to goal over `seconds`; True on a forbidden contact (None: none checked)."""
        steps = self._steps(seconds)
        for i in range(1, steps + 1):
            s = i / steps
            s = s * s * (3 - 2 * s)  # smoothstep: zero velocity at both ends
            self.data.ctrl[self._arm_act] = start + s * (goal - start)
            self._step()
            if table_only is not None and self._robot_contact(table_only):
                return True
        return False

    def _close(self) -> None:
        steps = self._steps(self.config.close_duration_s)
        for i in range(1, steps + 1):
            self._set_gripper(GRIPPER_CTRL_OPEN + (GRIPPER_CTRL_CLOSED - GRIPPER_CTRL_OPEN) * i / steps)
            self._step()
        self._run(self.config.close_settle_s)

    def _shake(self) -> None:
        base = self.data.ctrl[self._arm_act].copy()
        steps = self._steps(self.config.shake_cycles * self.config.shake_period_s)
        for i in range(steps):
            phase = 2 * np.pi * i * self.model.opt.timestep / self.config.shake_period_s
            offset = np.zeros(6)
            offset[3] = self.config.shake_amplitude_rad * np.sin(phase)
            offset[5] = self.config.shake_amplitude_rad * np.sin(phase)
            self.data.ctrl[self._arm_act] = base + offset
            self._step()
        self.data.ctrl[self._arm_act] = base
        self._run(0.3)

    def _run(self, seconds: float) -> None:
        for _ in range(self._steps(seconds)):
            self._step()

    def _steps(self, seconds: float) -> int:
        return max(1, round(seconds / self.model.opt.timestep))

    def _step(self) -> None:
        mujoco.mj_step(self.model, self.data)
        if (reason := check_stable(self.model, self.data)) is not None:
            raise _Unstable(reason)

    def _set_gripper(self, ctrl: float) -> None:
        self.data.ctrl[self._grip_act] = ctrl

    def _held(self) -> set[str]:
        return bodies_between_pads(self.model, self.data, self._left, self._right, self._body_instance)

    def _reference(self, held: set[str], target: str | None) -> str | None:
        """The object whose lift and slip are measured: the target if held, else what is held."""
        if target is not None and (target in held or not held):
            return target
        return sorted(held)[0] if held else None

    def _object_state(self, instance: str) -> tuple[float, np.ndarray]:
        """(world z of the object's COM, its position in the TCP frame (3,))."""
        body = self.model.body(instance).id
        com = self.data.xipos[body]
        tcp_rot = self.data.site_xmat[self._tcp].reshape(3, 3)
        return float(com[2]), tcp_rot.T @ (com - self.data.site_xpos[self._tcp])

    def _robot_contact(self, table_only: bool) -> bool:
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            r1, r2 = g1 in self._robot_geoms, g2 in self._robot_geoms
            if r1 == r2:
                continue
            other = g2 if r1 else g1
            is_object = int(self.model.geom_bodyid[other]) in self._body_instance
            if not table_only or not is_object:
                return True
        return False

    def _subtree_geoms(self, root: int) -> set[int]:
        bodies = {root}
        for b in range(self.model.nbody):
            parent = b
            while parent > 0:
                if parent in bodies:
                    bodies.add(b)
                    break
                parent = int(self.model.body_parentid[parent])
        return {g for g in range(self.model.ngeom) if int(self.model.geom_bodyid[g]) in bodies}
