"""The paper-protocol benchmark pairs each refined policy with its own detector."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from benchmarks.paper_protocol import refinement_comparisons
from harness.store import TrialStore
from tests.report.report_records import isolated_records, paper_isolated_masks


def test_a_refined_policy_is_paired_with_its_detector(tmp_path: Path) -> None:
    plain, refined = paper_isolated_masks()  # 35/60 and 41/60, 6 won only by the second
    path = tmp_path / "trials.sqlite"
    with TrialStore(path) as store:
        for name, successes in (("pcr", plain), ("pcr+csjo", refined)):
            store.create_run(name, {"policy": name}, "test")
            for record in isolated_records(name, successes):
                store.replace_scene(name, record.scene_id, [replace(record, run_id=name)])
    text, rows = refinement_comparisons(path, ["baseline", "pcr+csjo", "pcr"])
    assert "| pcr+csjo | pcr | isolated | 60 |" in text
    assert [(r["a"], r["b"]) for r in rows] == [("pcr+csjo", "pcr")]
    assert rows[0]["sr_a"] == 41 / 60 and rows[0]["sr_b"] == 35 / 60
    assert refinement_comparisons(path, ["baseline", "pcr"]) == ("", [])
