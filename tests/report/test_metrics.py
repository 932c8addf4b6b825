"""Metrics on hand-made records with known answers, the paper's real-world table among them."""

from __future__ import annotations

import math

import pytest
from report_records import (
    BASELINE_SCENES,
    OURS_SCENES,
    clutter_records,
    clutter_scene,
    isolated_records,
    paper_isolated_masks,
    record,
)

from harness.execution.outcome import Cause
from harness.report.metrics import (
    NO_TARGET,
    Proportion,
    by_protocol,
    cause_counts,
    clutter_metrics,
    isolated_metrics,
    per_object,
    protocol_kind,
    scene_tallies,
    vgn_metrics,
)


def test_paper_baseline_clutter() -> None:
    m = clutter_metrics(clutter_records("Baseline", BASELINE_SCENES))
    assert m.scenes == 10
    assert m.sr == Proportion(43, 89)
    assert m.scr == Proportion(43, 50)
    assert m.cleared == Proportion(3, 10)
    assert m.attempts_per_removed == pytest.approx(89 / 43)
    # The paper prints 48.21 for 43/89; the arithmetic gives 48.31.
    assert round(100 * m.sr.rate, 2) == 48.31
    assert round(100 * m.scr.rate, 2) == 86.00


def test_paper_ours_clutter() -> None:
    m = clutter_metrics(clutter_records("Ours", OURS_SCENES))
    assert (m.sr, m.scr, m.cleared) == (Proportion(48, 74), Proportion(48, 50), Proportion(8, 10))
    assert round(100 * m.sr.rate, 2) == 64.86
    assert round(100 * m.scr.rate, 2) == 96.00


def test_paper_isolated() -> None:
    baseline, ours = paper_isolated_masks()
    assert isolated_metrics(isolated_records("Baseline", baseline)).sr == Proportion(35, 60)
    assert isolated_metrics(isolated_records("Ours", ours)).sr == Proportion(41, 60)
    assert round(100 * 35 / 60, 2) == 58.33 and round(100 * 41 / 60, 2) == 68.33


def test_no_grasp_is_a_trial_when_isolated_but_not_a_clutter_attempt() -> None:
    iso = [
        record("p", "iso", "a", 0, 0, Cause.SUCCESS, presented=1),
        record("p", "iso", "b", 1, 0, Cause.NO_GRASP, presented=1),
    ]
    assert isolated_metrics(iso).sr == Proportion(1, 2)
    scene = clutter_scene("p", "pile", 0, successes=2, attempts=3)
    scene.append(record("p", "pile", "scene-00", 0, 3, Cause.NO_GRASP))
    m = clutter_metrics(scene)
    assert m.sr == Proportion(2, 3)
    assert m.scr == Proportion(2, 5)
    assert m.no_grasp == 1
    assert m.cleared == Proportion(0, 1)


def test_zero_attempts_gives_nan_rate_and_null_json() -> None:
    m = clutter_metrics([record("p", "pile", "s", 0, 0, Cause.NO_GRASP)])
    assert m.sr == Proportion(0, 0)
    assert math.isnan(m.sr.rate)
    assert m.sr.to_json()["rate"] is None
    assert m.attempts_per_removed is None


def test_vgn_pooled_and_mean_std_over_seeds() -> None:
    # seed 1: 3 of 4 attempts, 3 of 5 objects; seed 2: 1 of 2 attempts, 1 of 5 objects.
    records = clutter_scene("p", "vgn", 0, 3, 4, run_id="seed1") + clutter_scene(
        "p", "vgn", 1, 1, 2, run_id="seed2"
    )
    v = vgn_metrics(records)
    assert v.gsr == Proportion(4, 6)
    assert v.dr == Proportion(4, 10)
    assert v.groups == 2
    assert v.gsr_mean_pct == pytest.approx(62.5)
    assert v.gsr_std_pct == pytest.approx(12.5)  # population std, as np.std in GIGA
    assert v.dr_mean_pct == pytest.approx(40.0)
    assert v.dr_std_pct == pytest.approx(20.0)


def test_same_scene_id_in_two_runs_is_two_scenes() -> None:
    records = clutter_scene("p", "vgn", 0, 5, 5, run_id="seed1") + clutter_scene(
        "p", "vgn", 0, 0, 2, run_id="seed2"
    )
    assert len(scene_tallies(records)) == 2
    assert clutter_metrics(records).scr == Proportion(5, 10)


def test_tallies_order_and_values() -> None:
    records = clutter_records("Baseline", BASELINE_SCENES)
    tallies = scene_tallies(list(reversed(records)))
    assert [t.scene_index for t in tallies] == list(range(10))
    assert [(t.successes, t.attempts) for t in tallies] == BASELINE_SCENES
    assert [t.cleared for t in tallies] == [False] * 7 + [True] * 3


def test_per_object_and_causes() -> None:
    records = [
        record("p", "iso", "a", 0, 0, Cause.SUCCESS, presented=1, target="mug"),
        record("p", "iso", "b", 1, 0, Cause.MISSED, presented=1, target="mug"),
        record("p", "iso", "c", 2, 0, Cause.SLIPPED, presented=1, target="bowl"),
        record("p", "iso", "d", 3, 0, Cause.NO_GRASP, presented=1),
    ]
    rows = {row.name: row for row in per_object(records)}
    assert sorted(rows) == sorted([NO_TARGET, "bowl", "mug"])
    assert rows["mug"].sr == Proportion(1, 2)
    assert rows["mug"].causes.count(Cause.MISSED) == 1
    assert rows["bowl"].sr == Proportion(0, 1)
    counts = cause_counts(records)
    assert [c for c, _ in counts.counts] == list(Cause)
    assert counts.total == 4
    assert counts.to_json() == {c.value: (1 if c in {Cause.SUCCESS, Cause.MISSED, Cause.SLIPPED,
                                                      Cause.NO_GRASP} else 0) for c in Cause}  # fmt: skip


def test_protocol_kind_and_grouping() -> None:
    baseline, _ = paper_isolated_masks()
    iso = isolated_records("p", baseline)
    clutter = clutter_records("p", OURS_SCENES)
    assert protocol_kind(iso) == "isolated"
    assert protocol_kind(clutter) == "clutter"
    groups = by_protocol(clutter + iso)
    assert list(groups) == ["clutter", "isolated"]
    assert len(groups["isolated"]) == 60


def test_validation_errors() -> None:
    scene = clutter_scene("p", "pile", 0, 2, 3)
    with pytest.raises(ValueError, match="attempts \\[0\\] more than once"):
        clutter_metrics([*scene, scene[0]])
    with pytest.raises(ValueError, match="disagree"):
        clutter_metrics([*scene, record("p", "pile", "scene-00", 0, 9, Cause.MISSED, presented=4)])
    with pytest.raises(ValueError, match="3 successes but presents 2"):
        clutter_metrics([record("p", "pile", "s", 0, a, Cause.SUCCESS, presented=2) for a in range(3)])
    with pytest.raises(ValueError, match="mix policy values"):
        clutter_metrics([*scene, *clutter_scene("q", "pile", 1, 1, 1)])
    with pytest.raises(ValueError, match="mix protocol values"):
        isolated_metrics([record("p", "a", "x", 0, 0, Cause.SUCCESS, presented=1),
                          record("p", "b", "y", 1, 0, Cause.SUCCESS, presented=1)])  # fmt: skip
    with pytest.raises(ValueError, match="0 <= k <= n"):
        Proportion(3, 2)
