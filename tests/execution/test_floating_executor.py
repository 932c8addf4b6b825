"""The grasp sequence on the floating 2F-85: the arm's tests, minus what only an arm can fail."""

from __future__ import annotations

import numpy as np
from execution_scenes import BOX_M, CYLINDER_HEIGHT_M, CYLINDER_RADIUS_M, make_executor, top_down

from harness.assets.asset import ObjectAsset
from harness.execution.executor import ExecutionConfig
from harness.execution.floating import SHAKE_PIVOT_BEHIND_TCP_M, FloatingExecutor
from harness.execution.outcome import Cause
from harness.sim.floating import TOP_DOWN

BOX_TOP_M = BOX_M[2]
MAX_CYLINDER_SLIP_M = 0.002
CYLINDER_GRASP_DEPTH_M = 0.045


def _floating(
    asset: ObjectAsset, placements: dict[str, tuple[float, float]], config: ExecutionConfig | None = None
) -> FloatingExecutor:
    executor = make_executor("floating", asset, placements, config=config)
    assert isinstance(executor, FloatingExecutor)
    return executor


def test_centred_top_down_grasp_succeeds(box: ObjectAsset) -> None:
    outcome = _floating(box, {"a": (0.0, 0.0)}).execute(top_down(0.0, 0.0, BOX_TOP_M, BOX_M[0]), "a")
    assert outcome.cause is Cause.SUCCESS, outcome
    assert outcome.held == "a" and outcome.lift_m > 0.18 and outcome.slip_m < 0.005
    assert "plan" in outcome.timings_s and "lift_hold" in outcome.timings_s


def test_grasp_beside_the_object_misses(box: ObjectAsset) -> None:
    outcome = _floating(box, {"a": (0.0, 0.0)}).execute(top_down(0.0, 0.1, BOX_TOP_M, BOX_M[0]), "a")
    assert outcome.cause is Cause.MISSED, outcome


def test_lifting_the_other_object_is_wrong_object(box: ObjectAsset) -> None:
    executor = _floating(box, {"a": (-0.1, 0.0), "b": (0.1, 0.0)})
    outcome = executor.execute(top_down(0.1, 0.0, BOX_TOP_M, BOX_M[0]), "a")
    assert outcome.cause is Cause.WRONG_OBJECT, outcome


def test_too_narrow_a_width_lands_the_fingers_on_top(box: ObjectAsset) -> None:
    """As on the arm (see test_executor): fingertips stop on the box top, 3 cm short."""
    outcome = _floating(box, {"a": (0.0, 0.0)}).execute(top_down(0.0, 0.0, BOX_TOP_M, 0.02), "a")
    assert outcome.cause is Cause.APPROACH_COLLISION and "short of the grasp" in outcome.detail, outcome


def test_only_the_slide_ranges_are_unreachable(box: ObjectAsset) -> None:
    executor = _floating(box, {"a": (0.0, 0.0)})
    far = executor.execute(top_down(2.5, 0.0, BOX_TOP_M, BOX_M[0]), "a")
    assert far.cause is Cause.UNREACHABLE and "slide ranges" in far.detail
    # A grasp from below the table is no problem for the plan (the table stops it later).
    assert not isinstance(executor.plan(top_down(1.5, -1.5, BOX_TOP_M, BOX_M[0])), str)


def test_shake_swings_about_a_pivot_behind_the_tcp(box: ObjectAsset) -> None:
    executor = _floating(box, {"a": (0.0, 0.0)})
    hold = executor.handles.joint_targets(np.array([0.1, 0.2, 0.3]), TOP_DOWN)
    angle = 0.1
    target = executor.shake_target(hold, angle)
    # Top-down: approach -z, closing +y; the TCP swings on a radius about a pivot straight above it.
    swing = SHAKE_PIVOT_BEHIND_TCP_M * np.array([-np.sin(angle), 0.0, 1.0 - np.cos(angle)])
    np.testing.assert_allclose(target[:3] - hold[:3], swing, atol=1e-9)
    np.testing.assert_allclose(executor.shake_target(hold, 0.0), hold, atol=1e-12)


def test_half_kilo_cylinder_is_held_through_the_shake(cylinder: ObjectAsset) -> None:
    executor = _floating(cylinder, {"c": (0.0, 0.0)}, ExecutionConfig(shake=True))
    grasp = top_down(0.0, 0.0, CYLINDER_HEIGHT_M, 2 * CYLINDER_RADIUS_M, depth_m=CYLINDER_GRASP_DEPTH_M)
    outcome = executor.execute(grasp, "c")
    assert outcome.cause is Cause.SUCCESS, outcome
    assert outcome.slip_m < MAX_CYLINDER_SLIP_M
    assert outcome.shake_slip_m is not None and outcome.shake_slip_m < MAX_CYLINDER_SLIP_M
