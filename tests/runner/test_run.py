"""The runner: paired, worker-count independent, resumable after kill -9, robust to broken policies."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest
from runner_setup import PATHS, essence, run_config

from harness.protocols.protocols import ProtocolScale
from harness.runner import run as run_module
from harness.runner.run import STORE_FILE, run
from harness.store import EXECUTED_RANK, RunConfigMismatch, TrialStore


@pytest.mark.slow
def test_in_process_and_two_workers_give_identical_records(tmp_path: Path) -> None:
    run(run_config(tmp_path / "w1", 1, objects=2, in_process=True))
    run(run_config(tmp_path / "w2", 2, objects=2))
    with TrialStore(tmp_path / "w1" / STORE_FILE) as a, TrialStore(tmp_path / "w2" / STORE_FILE) as b:
        one, two = a.records("runner_policies:TopDown"), b.records("runner_policies:TopDown")
    assert len(one) == 6 and essence(one) == essence(two)
    assert sum(r.success for r in one) >= 1  # the records hold real grasps, not only failures


_CHILD = """
import sys
sys.path[:0] = {paths!r}
from runner_setup import run_config
from harness.runner.run import run
from pathlib import Path
run(run_config(Path({out!r}), 1, objects=2, in_process=True))
"""


@pytest.mark.slow
def test_resume_after_kill_gives_the_uninterrupted_records(tmp_path: Path) -> None:
    reference = tmp_path / "reference"
    run(run_config(reference, 1, objects=2, in_process=True))
    killed = tmp_path / "killed"
    code = _CHILD.format(paths=list(PATHS), out=str(killed))
    child = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.time() + 120
    store_path = killed / STORE_FILE
    while time.time() < deadline:
        if store_path.exists():
            with TrialStore(store_path) as s:
                if s.has_run("runner_policies:TopDown") and s.count("runner_policies:TopDown") >= 3:
                    break
        time.sleep(0.1)
    child.send_signal(signal.SIGKILL)
    child.wait()
    with TrialStore(store_path) as s:
        partial = s.count("runner_policies:TopDown")
    assert 3 <= partial < 6, partial
    run(run_config(killed, 1, objects=2, in_process=True))
    with TrialStore(reference / STORE_FILE) as a, TrialStore(store_path) as b:
        assert essence(b.records("runner_policies:TopDown")) == essence(a.records("runner_policies:TopDown"))


def test_broken_policies_are_recorded_not_fatal(tmp_path: Path) -> None:
    broken = ("runner_policies:Raising", "runner_policies:NotAGrasp")
    run(run_config(tmp_path / "bad", 1, broken, objects=1, in_process=True))
    with TrialStore(tmp_path / "bad" / STORE_FILE) as s:
        raising = s.records("runner_policies:Raising")
        garbage = s.records("runner_policies:NotAGrasp")
    assert len(raising) == 3 and all(r.outcome.cause.value == "policy_error" for r in raising)
    assert "planner crashed" in raising[0].outcome.detail
    assert all(r.outcome.cause.value == "policy_error" for r in garbage)
    assert "not a Grasp" in garbage[0].outcome.detail


def test_the_best_grasp_the_cell_can_execute_is_the_one_executed(tmp_path: Path) -> None:
    """A grasp outside the action space is skipped for the next ranked one; with no other, the
    attempt is `invalid_action` as before."""
    policies = ("runner_policies:OffWorkspaceFirst", "runner_policies:OnlyOffWorkspace")
    run(run_config(tmp_path / "ws", 1, policies, objects=1, in_process=True))
    with TrialStore(tmp_path / "ws" / STORE_FILE) as s:
        skipped = s.records("runner_policies:OffWorkspaceFirst")
        only = s.records("runner_policies:OnlyOffWorkspace")
    assert len(skipped) == 3 and not any(r.outcome.cause.value == "invalid_action" for r in skipped)
    assert all(r.grasp is not None and max(abs(v) for v in r.grasp[13:16]) < 5 for r in skipped)
    assert all(r.extra[EXECUTED_RANK] == 1 for r in skipped) and not any(
        EXECUTED_RANK in r.extra for r in only
    )
    assert [r.outcome.cause.value for r in only] == ["invalid_action"] * 3


def test_a_policy_that_asks_for_gt_masks_gets_them(tmp_path: Path) -> None:
    run(run_config(tmp_path / "masks", 1, ("runner_policies:NeedsMasks",), objects=1, in_process=True))
    with TrialStore(tmp_path / "masks" / STORE_FILE) as s:
        records = s.records("runner_policies:NeedsMasks")
    assert len(records) == 3 and not any(r.outcome.cause.value == "policy_error" for r in records)


def test_recordings_are_written_and_verify(tmp_path: Path) -> None:
    config = replace(
        run_config(tmp_path / "rec", 1, objects=1, in_process=True), record=True, recording_layout="run"
    )
    run(config)
    merged = tmp_path / "rec" / "recordings" / "runner_policies_TopDown.rrd"
    files = sorted((tmp_path / "rec" / "recordings").rglob("*/*.rrd"))
    assert len(files) == 3 and all(f.stat().st_size > 0 for f in files)
    files = [merged, *files]
    rerun = Path(sys.executable).with_name("rerun")
    proc = subprocess.run(
        [str(rerun), "rrd", "verify", *map(str, files[:2])],
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, "RERUN_ANALYTICS": "0"},
    )
    assert proc.returncode == 0, proc.stderr
    assert "verified without error" in proc.stdout + proc.stderr
    printed = subprocess.run(
        [str(rerun), "rrd", "print", "--verbose", str(files[1])],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "RERUN_ANALYTICS": "0"},
    ).stdout
    assert "EyeControls3D" in printed and "EntityBehavior:visible" in printed  # the blueprint
    for entity in ("/world/robot/ur10e_upper_arm_link/mesh", "/world/robot/ur10e_gripper_left_pad/mesh",
                   "/world/objects/box_0/mesh", "/world/objects/box_0/hulls/0", "/world/contacts/force",
                   "/world/executed/pregrasp", "/world/tcp/held_path", "/phases"):  # fmt: skip
        assert f"- {entity} -" in printed, entity
    assert printed.count("- /log -") == 1  # one outcome text for the scene's one attempt


@pytest.mark.slow
def test_a_recorded_pile_runs_every_attempt_and_clears_what_was_removed(tmp_path: Path) -> None:
    """Each removal recompiles the scene (body ids change); recording must follow, not fail."""
    config = replace(
        run_config(tmp_path / "pile", 1, protocol="cluttered", objects=5, in_process=True),
        scale=ProtocolScale(scenes=1),
        record=True,
    )
    run(config)
    with TrialStore(tmp_path / "pile" / STORE_FILE) as store:
        records = store.records("runner_policies:TopDown")
    assert records and not any(r.outcome.cause.value == "harness_error" for r in records)
    assert sum(r.success for r in records) >= 1
    (path,) = (tmp_path / "pile" / "recordings").rglob("*.rrd")
    rerun = Path(sys.executable).with_name("rerun")
    command = [str(rerun), "rrd", "print", "--verbose", str(path)]
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    printed = subprocess.run(command, capture_output=True, text=True, check=True, env=env).stdout
    assert "Clear" in printed  # a removed object leaves the picture
    assert printed.count("- /log -") == len(records)


def test_resume_with_other_settings_objects_or_versions_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    config = run_config(tmp_path / "v", 1, ("runner_policies:Raising",), objects=2, in_process=True)
    run(config)
    with pytest.raises(RunConfigMismatch, match=r"seed: 0 -> 1"):
        run(replace(config, seed=1))
    with pytest.raises(RunConfigMismatch, match=r"objects"):
        run(replace(config, max_objects=1))
    real = run_module.outcome_versions()
    monkeypatch.setattr(run_module, "outcome_versions", lambda: {**real, "mujoco": "0.0.1"})
    with pytest.raises(RunConfigMismatch, match=r"versions\.mujoco: \"[^\"]+\" -> \"0\.0\.1\""):
        run(config)
