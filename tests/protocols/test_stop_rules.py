"""Stop rules: the paper's budget counts a no-grasp as a failed operation, VGN's ends the round."""

from __future__ import annotations

import pytest

from harness.errors import ConfigError
from harness.execution.outcome import Cause
from harness.protocols.stop_rules import BUDGET, VGN, stop_rule


def test_budget_rule_spends_an_operation_on_no_grasp() -> None:
    for cause in (Cause.NO_GRASP, Cause.POLICY_ERROR):
        assert BUDGET.counts_as_attempt(cause) and not BUDGET.scene_over(cause, consecutive_failures=9)
    assert not BUDGET.scene_over(Cause.MISSED, consecutive_failures=5)  # only the budget ends it


def test_vgn_rule_ends_the_round_on_no_grasp_or_two_failures() -> None:
    for cause in (Cause.NO_GRASP, Cause.POLICY_ERROR):
        assert not VGN.counts_as_attempt(cause) and VGN.scene_over(cause, consecutive_failures=1)
    assert not VGN.scene_over(Cause.MISSED, consecutive_failures=1)
    assert VGN.scene_over(Cause.MISSED, consecutive_failures=2)


@pytest.mark.parametrize("rule", [BUDGET, VGN])
def test_harness_errors_end_scenes_and_are_never_attempts(rule) -> None:
    assert rule.scene_over(Cause.HARNESS_ERROR, 0) and not rule.counts_as_attempt(Cause.HARNESS_ERROR)
    for cause in (Cause.SUCCESS, Cause.MISSED, Cause.SLIPPED, Cause.INVALID_ACTION):
        assert rule.counts_as_attempt(cause)


def test_unknown_rule_lists_the_rules() -> None:
    assert stop_rule("vgn") is VGN
    with pytest.raises(ConfigError, match="available: budget, vgn"):
        stop_rule("nope")
