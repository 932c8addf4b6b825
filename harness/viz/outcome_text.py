"""An attempt's outcome in one line: cause, detail and how the object moved in the hand."""

from __future__ import annotations

from harness.execution.outcome import GraspOutcome


def outcome_text(attempt: int, outcome: GraspOutcome) -> str:
    """`attempt 2: slipped (detail); in the hand: along_pads in the lift, slide 4.1 mm, turn 0.3 deg`."""
    text = f"attempt {attempt}: {outcome.cause.value}" + (f" ({outcome.detail})" if outcome.detail else "")
    if outcome.slip:
        slip = outcome.slip
        text += (
            f"; in the hand: {slip.get('mechanism')} in the {slip.get('phase')}, "
            f"slide {1000 * float(slip.get('pinch_slip_m', 0.0)):.1f} mm, "
            f"turn {float(slip.get('rotation_closing_deg', 0.0)):.1f} deg"
        )
    return text
