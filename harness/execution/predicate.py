"""The success predicate, written once: which object is held, was it lifted, did it stay held.

The anchors (VGN/GIGA) call any finger contact a success, remove whatever object is nearest, and
ignore slip. Here an object is *held* only if it touches both finger pads at once; an attempt
succeeds only if the held object is the targeted one, rose with the gripper by at least the
configured fraction of the lift, and moved less than the slip threshold relative to the gripper
through the hold.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import mujoco

from harness.execution.outcome import Cause

# Fraction of the commanded lift the object must follow (slack for pad compliance and settling).
DEFAULT_MIN_LIFT_FRACTION = 0.9
# Largest movement of the object relative to the gripper during the hold that still counts as held.
DEFAULT_MAX_SLIP_M = 0.01


@dataclass(frozen=True)
class SuccessCriteria:
    """Thresholds of the predicate (protocol config, not sim config)."""

    lift_height_m: float = 0.20
    min_lift_fraction: float = DEFAULT_MIN_LIFT_FRACTION
    max_slip_m: float = DEFAULT_MAX_SLIP_M

    @property
    def min_lift_m(self) -> float:
        return self.lift_height_m * self.min_lift_fraction


def bodies_between_pads(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    left_pad_geoms: Iterable[int],
    right_pad_geoms: Iterable[int],
    body_to_instance: Mapping[int, str],
) -> set[str]:
    """Instances (by name) in contact with at least one left-pad geom AND one right-pad geom.

    `body_to_instance` maps MuJoCo body ids of object bodies to their instance names; contacts
    with anything else (table, the other finger) are ignored.
    """
    left, right = set(left_pad_geoms), set(right_pad_geoms)
    touching_left: set[str] = set()
    touching_right: set[str] = set()
    for i in range(data.ncon):
        contact = data.contact[i]
        g1, g2 = int(contact.geom1), int(contact.geom2)
        for pad, other in ((g1, g2), (g2, g1)):
            instance = body_to_instance.get(int(model.geom_bodyid[other]))
            if instance is None:
                continue
            if pad in left:
                touching_left.add(instance)
            elif pad in right:
                touching_right.add(instance)
    return touching_left & touching_right


def judge_hold(
    *,
    target: str | None,
    held_after_close: set[str],
    held_after_hold: set[str],
    lift_m: float,
    slip_m: float,
    criteria: SuccessCriteria,
) -> Cause:
    """The cause for a grasp that closed and lifted (reachability and stability judged before this).

    Args:
        target: the instance the grasp was aimed at (None: any held object is acceptable).
        held_after_close: instances between both pads when closing finished.
        held_after_hold: instances between both pads at the end of the hold.
        lift_m: rise of the held object (or, if none, of the target) from its pre-grasp height.
        slip_m: motion of that object relative to the gripper from closing to the end of the hold.
    """
    if not held_after_close:
        return Cause.MISSED
    if target is not None and target not in held_after_close:
        return Cause.WRONG_OBJECT
    if target is not None and target not in held_after_hold:
        return Cause.SLIPPED
    if not held_after_hold:
        return Cause.SLIPPED
    if lift_m < criteria.min_lift_m or slip_m > criteria.max_slip_m:
        return Cause.SLIPPED
    return Cause.SUCCESS


def judge_shake(held_after_shake: set[str], held: str) -> Cause:
    """After a successful hold, the optional shake either keeps the object or drops it."""
    return Cause.SUCCESS if held in held_after_shake else Cause.DROPPED
