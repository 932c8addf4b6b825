"""The one-line outcome a recording's log shows."""

from __future__ import annotations

from harness.execution.outcome import Cause, GraspOutcome
from harness.viz.outcome_text import outcome_text


def test_plain_and_detailed_outcomes() -> None:
    assert outcome_text(0, GraspOutcome(Cause.SUCCESS)) == "attempt 0: success"
    missed = GraspOutcome(Cause.MISSED, detail="nothing between the pads")
    assert outcome_text(3, missed) == "attempt 3: missed (nothing between the pads)"


def test_a_slip_says_how_the_object_moved_in_the_hand() -> None:
    slip = {"mechanism": "along_pads", "phase": "lift", "pinch_slip_m": 0.0041, "rotation_closing_deg": 0.26}
    text = outcome_text(1, GraspOutcome(Cause.SLIPPED, slip=slip))
    assert text == "attempt 1: slipped; in the hand: along_pads in the lift, slide 4.1 mm, turn 0.3 deg"
