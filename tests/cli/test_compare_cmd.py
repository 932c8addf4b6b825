"""`graspbench compare` warns when the runs it compares were made with different versions."""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.cli import main
from harness.execution.outcome import Cause, GraspOutcome
from harness.runner.run import STORE_FILE
from harness.store import TrialRecord, TrialStore
from harness.versions import outcome_versions


def _store(folder: Path, policy: str, versions: dict[str, str], successes: list[bool]) -> None:
    with TrialStore(folder / STORE_FILE) as store:
        store.create_run(policy, {"protocol": "isolated", "versions": versions}, "test")
        for i, ok in enumerate(successes):
            outcome = GraspOutcome(Cause.SUCCESS if ok else Cause.MISSED, target=f"obj{i % 5}")
            store.add(
                TrialRecord(
                    run_id=policy, protocol="isolated", policy=policy, object_set="s",
                    scene_id=f"isolated/{i:04d}", scene_index=i, attempt=0, seed=i, target=outcome.target,
                    grasp=None, outcome=outcome, objects_presented=1,
                )
            )  # fmt: skip


def test_compare_warns_on_different_versions(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    here = outcome_versions()
    _store(tmp_path / "a", "A", here, [True, False] * 10)
    _store(tmp_path / "b", "B", {**here, "mujoco": "0.0.1"}, [True, True] * 10)
    _store(tmp_path / "c", "C", here, [False, True] * 10)
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "c"), "--out", str(tmp_path / "ac")]) == 0
    assert "warning" not in capsys.readouterr().err
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "ab")]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and f"mujoco {here['mujoco']} -> 0.0.1" in err
