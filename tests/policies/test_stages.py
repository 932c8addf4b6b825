"""Plan stages: validated on construction, read from any policy, absent ones are empty."""

from __future__ import annotations

import numpy as np
import pytest

from policies.grasp import Grasp
from policies.stages import PlanStage, plan_stages

TOP_DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])


def _grasps(count: int) -> tuple[Grasp, ...]:
    return tuple(Grasp(np.array([0.1 * i, 0.0, 0.05]), TOP_DOWN, 0.04, 0.02, 1.0) for i in range(count))


def test_a_stage_checks_its_flags_and_paths_against_its_grasps() -> None:
    PlanStage("refined", _grasps(2), (True, False), np.zeros((2, 5, 3)))
    with pytest.raises(ValueError, match="1 accepted flags for 2 grasps"):
        PlanStage("refined", _grasps(2), (True,))
    with pytest.raises(ValueError, match=r"paths_m \(2, 5\) is not \(2, K, 3\)"):
        PlanStage("refined", _grasps(2), paths_m=np.zeros((2, 5)))
    with pytest.raises(ValueError, match="without '/'"):
        PlanStage("a/b", _grasps(1))


def test_stages_are_read_from_a_policy_that_keeps_them_and_empty_otherwise() -> None:
    class Keeps:
        last_stages = (PlanStage("detector", _grasps(1)), "not a stage")

    assert [s.name for s in plan_stages(Keeps())] == ["detector"]
    assert plan_stages(object()) == ()
