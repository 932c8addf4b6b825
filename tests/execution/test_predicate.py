"""The success predicate on tiny scenes and on hand-made measurements."""

from __future__ import annotations

import mujoco
import pytest

from harness.execution.outcome import Cause, GraspOutcome
from harness.execution.predicate import (
    SuccessCriteria,
    bodies_between_pads,
    judge_hold,
    judge_shake,
)


def _pinch_scene(
    object_between: bool,
) -> tuple[mujoco.MjModel, mujoco.MjData, list[int], list[int], dict[int, str]]:
    """Two fixed pad boxes 4 cm apart; a 4 cm box between them (touching both) or beside them."""
    spec = mujoco.MjSpec()
    world = spec.worldbody
    left = world.add_geom(
        name="left_pad", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.005, 0.01], pos=[0, -0.0249, 0.1]
    )
    right = world.add_geom(
        name="right_pad", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.005, 0.01], pos=[0, 0.0249, 0.1]
    )
    assert left is not None and right is not None
    body = world.add_body(name="obj", pos=[0, 0 if object_between else 0.2, 0.1])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.02, 0.02], mass=0.1)
    other = world.add_body(name="other", pos=[0.3, 0, 0.1])
    other.add_freejoint()
    other.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.02, 0.02], mass=0.1)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    instances = {model.body("obj").id: "obj", model.body("other").id: "other"}
    return model, data, [model.geom("left_pad").id], [model.geom("right_pad").id], instances


def test_object_between_both_pads_is_held() -> None:
    model, data, left, right, instances = _pinch_scene(object_between=True)
    assert bodies_between_pads(model, data, left, right, instances) == {"obj"}


def test_object_elsewhere_is_not_held() -> None:
    model, data, left, right, instances = _pinch_scene(object_between=False)
    assert bodies_between_pads(model, data, left, right, instances) == set()


CRITERIA = SuccessCriteria(lift_height_m=0.2)


@pytest.mark.parametrize(
    ("target", "after_close", "after_hold", "lift", "slip", "cause"),
    [
        ("a", {"a"}, {"a"}, 0.2, 0.001, Cause.SUCCESS),
        (None, {"a"}, {"a"}, 0.2, 0.001, Cause.SUCCESS),
        ("a", set(), set(), 0.0, 0.0, Cause.MISSED),
        ("a", {"b"}, {"b"}, 0.2, 0.0, Cause.WRONG_OBJECT),
        ("a", {"a", "b"}, {"a", "b"}, 0.2, 0.0, Cause.SUCCESS),
        ("a", {"a"}, set(), 0.05, 0.0, Cause.SLIPPED),
        ("a", {"a"}, {"a"}, 0.1, 0.0, Cause.SLIPPED),
        ("a", {"a"}, {"a"}, 0.2, 0.02, Cause.SLIPPED),
    ],
)
def test_judge_hold(target, after_close, after_hold, lift, slip, cause) -> None:
    assert (
        judge_hold(
            target=target,
            held_after_close=after_close,
            held_after_hold=after_hold,
            lift_m=lift,
            slip_m=slip,
            criteria=CRITERIA,
        )
        is cause
    )


def test_shake() -> None:
    assert judge_shake({"a"}, "a") is Cause.SUCCESS
    assert judge_shake(set(), "a") is Cause.DROPPED


def test_outcome_round_trip() -> None:
    outcome = GraspOutcome(
        Cause.SLIPPED, target="a", held="a", lift_m=0.1, slip_m=0.02, timings_s={"lift": 0.3}
    )
    assert GraspOutcome.from_json(outcome.to_json()) == outcome and not outcome.success
