"""The grasp sequence every robot shares: open, move, approach, close, lift, hold, shake; judge it.

`GraspExecutor` runs the phases on a robot that is a set of position servos (one joint target
each); subclasses only say how a grasp becomes servo waypoints (`plan`: IK for the UR10e, closed
form for the floating base). One sequence means the arm and the floating gripper run on the same
clock, under the same contact rules and the same predicate, so their causes compare side by side.

1. `plan` gives waypoints for the move to the pre-grasp (`pregrasp_distance_m` back along the
   approach, via a safe height), the straight approach and the lift, or why there are none
   (`unreachable`).
2. The fingers open to the grasp's width plus `opening_margin_m`, not fully: the anchors ignore the
   predicted width, but here a width too small for the object fails, as on a real gripper.
   Any robot contact while moving to the pre-grasp is `approach_collision`.
3. Straight approach. Touching the table is `approach_collision`; pushing an object is physics,
   but an object that stops the fingers short of the grasp (a width too small for it puts the
   fingertips on its top) is `approach_collision` too: a real arm would stop on the force, and
   closing there would pinch nothing while the pad tips still touch the object, which the
   predicate would count as held and then as slipped.
4. Close with a ramped target (a step tunnels the fingers through thin walls), then settle.
5. Lift straight up, hold, optionally shake. The success predicate (harness.execution.predicate)
   decides the cause; MuJoCo warnings or non-finite state end the attempt as `sim_unstable`.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from harness.execution.outcome import Cause, GraspOutcome
from harness.execution.predicate import SuccessCriteria, bodies_between_pads, judge_hold, judge_shake
from harness.execution.servos import (
    ContactRule,
    MotionPlan,
    RobotServos,
    SimUnstable,
    check_box_geoms,
    contact_masks,
    fingertip_plane_m,
    robot_contact,
    subtree_geoms,
)
from harness.execution.slip import ObjectInTcp, analyse_slip
from harness.sim.gripper_measure import OPENING_TABLE_2F85, ctrl_for_opening
from harness.sim.robot import GRIPPER_CTRL_CLOSED, GRIPPER_CTRL_OPEN
from harness.sim.stability import StabilityWatch
from policies.grasp import Grasp
from policies.gripper import GripperSpec

# Fingers open this much wider than the predicted width: pad compliance, a few mm of pose error.
OPENING_MARGIN_M = 0.01
# The servos lag a moving target (the UR10e's kv/kp is 0.1 s: 10 mm at 0.1 m/s), so the approach
# ends with a dwell until the TCP is still (or this long) before the shortfall is judged.
APPROACH_SETTLE_S = 0.3
APPROACH_SETTLED_SPEED_M_S = 0.002
# Fingertips stopping further than this short of the grasp depth mean the approach is blocked.
APPROACH_TOLERANCE_M = 0.005
# After the shake the servos return to the hold pose and the object comes to rest for this long.
SHAKE_SETTLE_S = 0.3


# Recordings sample the simulation every this many steps (20 ms at 1 ms steps).
OBSERVER_EVERY_STEPS = 20


@dataclass(frozen=True)
class ExecutionConfig:
    """Timing and geometry of the grasp sequence (protocol-independent execution settings).

    Attributes:
        approach_settle_s: longest dwell at the end of the approach, until the TCP is still; the
            shortfall check needs it (without it the arm's servo lag alone reads as 10 mm short).
        approach_tolerance_m: fingertips stopping further than this short of the grasp depth
            end the attempt as `approach_collision`.
        close_duration_s: time of a full-stroke close; a partial opening closes at the same
            ctrl rate (about 0.1 m/s of pad gap), so it takes proportionally less.
        opening_margin_m: the fingers open to min(stroke, grasp width + this) before the move.
        open_to_width: False opens fully whatever the width, as VGN/GIGA do.
        shake_amplitude_rad, shake_cycles, shake_period_s: a sine swing of the gripper about its
            approach axis and about an axis far behind the TCP (`GraspExecutor.shake_target`).
    """

    pregrasp_distance_m: float = 0.10
    safe_height_m: float = 0.35
    move_duration_s: float = 1.5
    approach_speed_m_s: float = 0.1
    waypoint_spacing_m: float = 0.01
    approach_settle_s: float = APPROACH_SETTLE_S
    approach_tolerance_m: float = APPROACH_TOLERANCE_M
    close_duration_s: float = 0.8
    close_settle_s: float = 0.3
    lift_duration_s: float = 1.0
    hold_duration_s: float = 1.0
    opening_margin_m: float = OPENING_MARGIN_M
    open_to_width: bool = True
    shake: bool = False
    shake_amplitude_rad: float = 0.25
    shake_cycles: int = 2
    shake_period_s: float = 0.5
    criteria: SuccessCriteria = field(default_factory=SuccessCriteria)


class _PhaseTimer:
    """Wall-clock seconds per phase, lapped in order."""

    def __init__(self) -> None:
        self.timings_s: dict[str, float] = {}
        self._clock = time.perf_counter()

    def lap(self, phase: str) -> None:
        now = time.perf_counter()
        self.timings_s[phase] = round(now - self._clock, 4)
        self._clock = now


class GraspExecutor(ABC):
    """Runs grasps in one compiled scene (model, data); subclasses provide `plan`."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        servos: RobotServos,
        instances: Mapping[str, int],
        gripper: GripperSpec,
        *,
        table_z_m: float,
        config: ExecutionConfig | None,
        opening_table: tuple[tuple[float, float], ...] = OPENING_TABLE_2F85,
    ) -> None:
        """`instances` maps object instance names to their MuJoCo body ids."""
        self.model, self.data, self.servos, self.gripper = model, data, servos, gripper
        self.config = config or ExecutionConfig()
        self.table_z_m = table_z_m
        self.opening_table = opening_table
        self._grip_act = model.actuator(servos.gripper.actuator).id
        self._tcp = model.site(servos.gripper.tcp_site).id
        self._body_instance = {int(b): name for name, b in instances.items()}
        pads = servos.gripper.pad_geoms
        self._left = [model.geom(g).id for g in pads if "left" in g.rsplit("/", 1)[-1]]
        self._right = [model.geom(g).id for g in pads if "right" in g.rsplit("/", 1)[-1]]
        check_box_geoms(model, [*self._left, *self._right])
        robot_geoms = subtree_geoms(model, model.body(servos.root_body).id)
        self._contact_masks = contact_masks(model, robot_geoms, self._body_instance)
        self._stability = StabilityWatch(data)
        self.step_observer: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None
        """Called after every `OBSERVER_EVERY_STEPS` physics steps (recordings); None: nothing."""
        self.phase_observer: Callable[[str, mujoco.MjData], None] | None = None
        """Called as each phase begins (move, approach, close, lift, hold, shake), for recordings."""
        self._step_count = 0

    def _phase(self, name: str) -> None:
        if self.phase_observer is not None:
            self.phase_observer(name, self.data)

    @abstractmethod
    def plan(self, grasp: Grasp) -> MotionPlan | str:
        """Servo waypoints realising `grasp` from the current state, or why it is unreachable."""

    @abstractmethod
    def shake_target(self, hold: np.ndarray, angle_rad: float) -> np.ndarray:
        """Servo targets (n,) swinging the gripper by `angle_rad` away from the hold targets (n,)."""

    def opening_width_m(self, grasp: Grasp) -> float:
        """The pad gap the fingers open to before the move (see ExecutionConfig)."""
        if not self.config.open_to_width:
            return self.gripper.max_width_m
        return min(self.gripper.max_width_m, grasp.width_m + self.config.opening_margin_m)

    def opening_ctrl(self, grasp: Grasp) -> float:
        """The gripper ctrl giving `opening_width_m`; fully open at the stroke (the table's 85.3 mm
        open gap is a hair over GripperSpec's 85.0 mm)."""
        width = self.opening_width_m(grasp)
        if width >= self.gripper.max_width_m:
            return GRIPPER_CTRL_OPEN
        return ctrl_for_opening(width, self.opening_table)

    def execute(self, grasp: Grasp, target: str | None) -> GraspOutcome:
        """Attempt `grasp` aimed at instance `target`; returns the outcome with its cause."""
        timer = _PhaseTimer()
        try:
            plan = self.plan(grasp)
            timer.lap("plan")
            if isinstance(plan, str):
                return GraspOutcome(Cause.UNREACHABLE, target=target, detail=plan, timings_s=timer.timings_s)
            opening = self.opening_ctrl(grasp)
            self.data.ctrl[self._grip_act] = opening
            self._phase("move")
            collided = self._follow(plan.move, self.config.move_duration_s / len(plan.move), ContactRule.ANY)
            if not collided:
                self._phase("approach")
                collided = self._follow(
                    plan.approach,
                    self.config.waypoint_spacing_m / self.config.approach_speed_m_s,
                    ContactRule.NOT_OBJECTS,
                )
            shortfall_m = 0.0 if collided else self._settle_approach(grasp)
            timer.lap("approach")
            if collided or shortfall_m > self.config.approach_tolerance_m:
                detail = f"blocked {shortfall_m * 1000:.0f} mm short of the grasp" if not collided else ""
                return GraspOutcome(
                    Cause.APPROACH_COLLISION, target=target, detail=detail, timings_s=timer.timings_s
                )
            self._phase("close")
            self._close(opening)
            held_close = self._held()
            ref = _reference(held_close, target)
            z0, rel0 = self._object_state(ref)
            pose_closed = self._object_pose(ref)
            timer.lap("close")
            self._phase("lift")
            self._follow(plan.lift, self.config.lift_duration_s / len(plan.lift), ContactRule.NONE)
            pose_lifted = self._object_pose(ref)
            self._phase("hold")
            self._run(self.config.hold_duration_s)
            held_hold = self._held()
            z1, rel1 = self._object_state(ref)
            pose_held = self._object_pose(ref)
            slip = None
            if pose_closed is not None and pose_lifted is not None and pose_held is not None:
                slip = analyse_slip(pose_closed, pose_lifted, pose_held, ref in held_hold).to_json()
            timer.lap("lift_hold")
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
            shake_slip_m: float | None = None
            if cause is Cause.SUCCESS and self.config.shake and held is not None:
                self._phase("shake")
                self._shake()
                cause = judge_shake(self._held(), held)
                shake_slip_m = float(np.linalg.norm(self._object_state(held)[1] - rel0))
                timer.lap("shake")
            return GraspOutcome(
                cause,
                target=target,
                held=held,
                lift_m=lift_m,
                slip_m=slip_m,
                shake_slip_m=shake_slip_m,
                slip=slip,
                timings_s=timer.timings_s,
            )
        except SimUnstable as exc:
            return GraspOutcome(Cause.SIM_UNSTABLE, target=target, detail=str(exc), timings_s=timer.timings_s)

    def _follow(self, waypoints: Sequence[np.ndarray], seconds_each: float, rule: ContactRule) -> bool:
        """Servo through `waypoints` from the current joints; True on a contact `rule` forbids."""
        start = self.data.qpos[self.servos.qpos].copy()
        steps = self._steps(seconds_each)
        robot, objects = self._contact_masks
        for goal in waypoints:
            span = goal - start
            for i in range(1, steps + 1):
                s = i / steps
                s = s * s * (3 - 2 * s)  # smoothstep: zero velocity at both ends
                self.data.ctrl[self.servos.actuators] = start + s * span
                self._step()
                if robot_contact(self.data, robot, objects, rule):
                    return True
            start = goal
        return False

    def _settle_approach(self, grasp: Grasp) -> float:
        """Dwell until the TCP is still; how far (m) the fingertips stopped short of the grasp depth.

        The fingertips, not the TCP: the 2F-85's passive spring link lets a pad pressed tip-first
        onto an object fold back 25 mm while the TCP reaches its target. Free fingertips at the
        opening sit `tip_offset_m(opening)` ahead of the TCP, up to 3 mm behind where they will be
        once closed to the grasp width; that is where they are expected.
        """
        previous = self.data.site_xpos[self._tcp].copy()
        for _ in range(self._steps(self.config.approach_settle_s)):
            self._step()
            now = self.data.site_xpos[self._tcp].copy()
            if np.linalg.norm(now - previous) < APPROACH_SETTLED_SPEED_M_S * self.model.opt.timestep:
                break
            previous = now
        tcp, rot = self.gripper.tcp_pose(grasp)
        expected = float(tcp @ rot[:, 0]) + self.gripper.tip_offset_m(self.opening_width_m(grasp))
        return expected - fingertip_plane_m(self.model, self.data, self._left, self._right, rot[:, 0])

    def _close(self, opening_ctrl: float) -> None:
        """Ramp the gripper from `opening_ctrl` to closed at the full-stroke rate, then settle."""
        span = GRIPPER_CTRL_CLOSED - opening_ctrl
        steps = self._steps(self.config.close_duration_s * span / (GRIPPER_CTRL_CLOSED - GRIPPER_CTRL_OPEN))
        for i in range(1, steps + 1):
            self.data.ctrl[self._grip_act] = opening_ctrl + span * i / steps
            self._step()
        self._run(self.config.close_settle_s)

    def _shake(self) -> None:
        """A sine swing around the hold pose (`shake_target`), then back and settle."""
        base = self.data.ctrl[self.servos.actuators].copy()
        for i in range(self._steps(self.config.shake_cycles * self.config.shake_period_s)):
            phase = 2 * np.pi * i * self.model.opt.timestep / self.config.shake_period_s
            self.data.ctrl[self.servos.actuators] = self.shake_target(
                base, self.config.shake_amplitude_rad * float(np.sin(phase))
            )
            self._step()
        self.data.ctrl[self.servos.actuators] = base
        self._run(SHAKE_SETTLE_S)

    def _run(self, seconds: float) -> None:
        for _ in range(self._steps(seconds)):
            self._step()

    def _steps(self, seconds: float) -> int:
        return max(1, round(seconds / self.model.opt.timestep))

    def _step(self) -> None:
        mujoco.mj_step(self.model, self.data)
        if (reason := self._stability.check()) is not None:
            raise SimUnstable(reason)
        if self.step_observer is not None:
            self._step_count += 1
            if self._step_count % OBSERVER_EVERY_STEPS == 0:
                self.step_observer(self.model, self.data)

    def _held(self) -> set[str]:
        return bodies_between_pads(self.model, self.data, self._left, self._right, self._body_instance)

    def _object_state(self, instance: str | None) -> tuple[float, np.ndarray]:
        """(world z of the object's COM, its position in the TCP frame (3,)); zeros for None."""
        if instance is None:
            return 0.0, np.zeros(3)
        com = self.data.xipos[self.model.body(instance).id]
        tcp_rot = self.data.site_xmat[self._tcp].reshape(3, 3)
        return float(com[2]), tcp_rot.T @ (com - self.data.site_xpos[self._tcp])

    def _object_pose(self, instance: str | None) -> ObjectInTcp | None:
        """The object's body pose and COM in the TCP frame (None for no object)."""
        if instance is None:
            return None
        body = self.model.body(instance).id
        tcp_rot = self.data.site_xmat[self._tcp].reshape(3, 3)
        tcp_pos = self.data.site_xpos[self._tcp]
        return ObjectInTcp(
            position_m=tcp_rot.T @ (self.data.xpos[body] - tcp_pos),
            rotation=tcp_rot.T @ self.data.xmat[body].reshape(3, 3),
            com_m=tcp_rot.T @ (self.data.xipos[body] - tcp_pos),
        )


def _reference(held: set[str], target: str | None) -> str | None:
    """The object whose lift and slip are measured: the target if held, else what is held."""
    if target is not None and (target in held or not held):
        return target
    return sorted(held)[0] if held else None
