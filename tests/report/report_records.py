"""Hand-made TrialRecords with known answers, including the paper's real-world table.

Paper (Table "Results of the real-world grasping experiments"):
    Baseline: isolated 35/60, cluttered SR 43/89, SCR 43/50
    Ours:     isolated 41/60, cluttered SR 48/74, SCR 48/50
The clutter scenes below are one arrangement of 10 five-object scenes with at most 10 attempts
that gives exactly those counts.
"""

from __future__ import annotations

from collections.abc import Sequence

from harness.execution.outcome import Cause, GraspOutcome
from harness.store import TrialRecord

OBJECTS_PER_SCENE = 5
MAX_ATTEMPTS = 10
ISOLATED_OBJECTS = 20
ISOLATED_POSES = 3

# (successes, attempts) per scene.
BASELINE_SCENES = [(4, 10)] * 7 + [(5, 6), (5, 6), (5, 7)]  # 43 removed, 89 attempts, 3 cleared
OURS_SCENES = [(4, 10)] * 2 + [(5, 7)] * 6 + [(5, 6)] * 2  # 48 removed, 74 attempts, 8 cleared
# Isolated trials of both policies, paired: 33 both succeed, 8 only Ours, 2 only Baseline, 17 neither.
BOTH, ONLY_OURS, ONLY_BASELINE = 33, 8, 2


def record(
    policy: str,
    protocol: str,
    scene_id: str,
    scene_index: int,
    attempt: int,
    cause: Cause,
    *,
    presented: int = OBJECTS_PER_SCENE,
    target: str | None = "obj",
    run_id: str | None = None,
) -> TrialRecord:
    return TrialRecord(
        run_id=run_id or f"{policy}-{protocol}",
        protocol=protocol,
        policy=policy,
        object_set="paper",
        scene_id=scene_id,
        scene_index=scene_index,
        attempt=attempt,
        seed=100 + scene_index,
        target=None if cause is Cause.NO_GRASP else target,
        grasp=None,
        outcome=GraspOutcome(cause=cause, target=target),
        objects_presented=presented,
    )


def clutter_scene(
    policy: str, protocol: str, index: int, successes: int, attempts: int, *, run_id: str | None = None
) -> list[TrialRecord]:
    """One scene: failures (alternating causes) first, then the successes, `attempts` in all."""
    failures = [Cause.MISSED, Cause.SLIPPED, Cause.UNREACHABLE, Cause.APPROACH_COLLISION]
    causes = [failures[i % len(failures)] for i in range(attempts - successes)] + [Cause.SUCCESS] * successes
    return [
        record(
            policy,
            protocol,
            f"scene-{index:02d}",
            index,
            a,
            c,
            target=f"obj{a % OBJECTS_PER_SCENE}",
            run_id=run_id,
        )
        for a, c in enumerate(causes)
    ]


def clutter_records(
    policy: str, scenes: Sequence[tuple[int, int]], protocol: str = "clutter"
) -> list[TrialRecord]:
    return [r for i, (s, a) in enumerate(scenes) for r in clutter_scene(policy, protocol, i, s, a)]


def isolated_records(policy: str, successes: Sequence[bool], protocol: str = "isolated") -> list[TrialRecord]:
    """20 objects x 3 poses, trial i is object i // 3, pose i % 3."""
    assert len(successes) == ISOLATED_OBJECTS * ISOLATED_POSES
    return [
        record(
            policy, protocol, f"iso-{i:02d}", i, 0,
            Cause.SUCCESS if ok else (Cause.MISSED if i % 2 else Cause.SLIPPED),
            presented=1, target=f"object{i // ISOLATED_POSES:02d}",
        )
        for i, ok in enumerate(successes)
    ]  # fmt: skip


def paper_isolated_masks() -> tuple[list[bool], list[bool]]:
    """(baseline, ours) success per isolated trial: 35/60 and 41/60 with the pairing above."""
    n = ISOLATED_OBJECTS * ISOLATED_POSES
    baseline = [i < BOTH or BOTH + ONLY_OURS <= i < BOTH + ONLY_OURS + ONLY_BASELINE for i in range(n)]
    ours = [i < BOTH + ONLY_OURS for i in range(n)]
    return baseline, ours


def paper_records() -> dict[str, list[TrialRecord]]:
    """Both policies on both protocols, baseline first."""
    baseline_mask, ours_mask = paper_isolated_masks()
    return {
        "Baseline": isolated_records("Baseline", baseline_mask)
        + clutter_records("Baseline", BASELINE_SCENES),
        "Ours": isolated_records("Ours", ours_mask) + clutter_records("Ours", OURS_SCENES),
    }
