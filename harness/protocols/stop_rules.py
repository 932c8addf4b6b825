"""When a clutter scene ends, and which records are attempts: one object per protocol family.

The runner asks a rule whether a scene is over after each attempt, and the metrics ask the same
rule whether a record counts as an attempt, so the two can never disagree.

* `budget` (the paper): "remove all 5 objects with at most 10 operations". A policy that proposes
  nothing (or raises) spends one operation as a failure; the scene is observed again (new camera
  noise, same objects) until it is cleared or the 10 operations are used.
* `vgn` (VGN/GIGA's clutter removal): a round ends when the policy proposes nothing, or after
  2 consecutive failed grasps; a round without a grasp logs no attempt.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

from harness.errors import ConfigError
from harness.execution.outcome import Cause

StopRuleName = Literal["budget", "vgn"]
STOP_RULE_NAMES: tuple[str, ...] = get_args(StopRuleName)
VGN_MAX_CONSECUTIVE_FAILURES = 2
"""VGN/GIGA: a round ends after this many failed grasps in a row."""

NOTHING_EXECUTED = frozenset({Cause.NO_GRASP, Cause.POLICY_ERROR})
"""Causes of an attempt in which no grasp reached the robot because of the policy."""


@dataclass(frozen=True)
class StopRule:
    """How a scene ends before its attempt budget.

    Attributes:
        name: the name protocols and records use.
        no_grasp_ends_scene: a policy that proposes nothing (or fails) ends the scene, and the
            record is not an attempt; otherwise it is a failed attempt and the scene goes on.
        max_consecutive_failures: end the scene after this many failed attempts in a row (None:
            only the budget and an empty scene end it).
    """

    name: StopRuleName
    no_grasp_ends_scene: bool
    max_consecutive_failures: int | None = None

    def counts_as_attempt(self, cause: Cause) -> bool:
        """Whether a record ending in `cause` is an attempt (an "operation", SR's denominator)."""
        if cause is Cause.HARNESS_ERROR:
            return False  # the harness failed, not the policy: no trial happened
        if cause in NOTHING_EXECUTED:
            return not self.no_grasp_ends_scene
        return True

    def scene_over(self, cause: Cause, consecutive_failures: int) -> bool:
        """Whether the scene ends after an attempt ending in `cause` (budget and clearing aside)."""
        if cause is Cause.HARNESS_ERROR:
            return True
        if cause in NOTHING_EXECUTED and self.no_grasp_ends_scene:
            return True
        limit = self.max_consecutive_failures
        return limit is not None and consecutive_failures >= limit


BUDGET = StopRule("budget", no_grasp_ends_scene=False)
VGN = StopRule("vgn", no_grasp_ends_scene=True, max_consecutive_failures=VGN_MAX_CONSECUTIVE_FAILURES)
STOP_RULES: dict[str, StopRule] = {rule.name: rule for rule in (BUDGET, VGN)}


def stop_rule(name: str) -> StopRule:
    """The rule called `name`; ConfigError listing the rules if there is none."""
    try:
        return STOP_RULES[name]
    except KeyError:
        raise ConfigError(f"unknown stop rule {name!r}; available: {', '.join(STOP_RULES)}") from None
