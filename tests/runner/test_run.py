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

from harness.env.config import EnvConfig
from harness.perception.camera import CameraIntrinsics
from harness.perception.observation import ObservationConfig
from harness.runner.run import STORE_FILE, RunConfig, run
from harness.store import TrialRecord, TrialStore

HERE = Path(__file__).resolve().parent
POLICY = "runner_policies:TopDown"
SMALL_VIEW = ObservationConfig(mode="fused", intrinsics=CameraIntrinsics.from_fovy(45.0, 160, 120), n_views=3)


def _assets() -> tuple:
    import trimesh  # noqa: PLC0415
    from env_assets import tiny_asset  # noqa: PLC0415  # pyright: ignore[reportMissingImports]

    return tuple(
        tiny_asset(f"box_{i}", trimesh.creation.box((0.05, 0.05, 0.05 + 0.01 * i))) for i in range(3)
    )


def _config(out: Path, workers: int, policies: tuple[str, ...] = (POLICY,)) -> RunConfig:
    env = EnvConfig(assets=_assets(), observation=SMALL_VIEW)
    return RunConfig(
        protocol="isolated",
        object_set="boxes",
        policies=policies,
        seed=0,
        env=env,
        workers=workers,
        out_dir=out,
    )


def _essence(records: tuple[TrialRecord, ...]) -> list[dict]:
    """Records without wall-clock fields, for exact comparison."""
    out = []
    for r in records:
        d = r.to_json()
        d.pop("started_at_s", None)
        d.pop("wall_times_s", None)
        d["outcome"].pop("timings_s", None)
        out.append(d)
    return out


@pytest.fixture(autouse=True)
def _policy_path(monkeypatch: pytest.MonkeyPatch) -> None:
    for folder in (HERE, HERE.parent / "env"):  # the test policies and the tiny env assets
        monkeypatch.syspath_prepend(str(folder))
    paths = [str(HERE), str(HERE.parent / "env"), os.environ.get("PYTHONPATH", "")]
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(paths))


@pytest.mark.slow
def test_one_and_two_workers_give_identical_records(tmp_path: Path) -> None:
    run(_config(tmp_path / "w1", 1))
    run(_config(tmp_path / "w2", 2))
    with TrialStore(tmp_path / "w1" / STORE_FILE) as a, TrialStore(tmp_path / "w2" / STORE_FILE) as b:
        one, two = a.records("runner_policies:TopDown"), b.records("runner_policies:TopDown")
    assert len(one) == 9 and _essence(one) == _essence(two)
    assert sum(r.success for r in one) >= 1  # the records hold real grasps, not only failures


_CHILD = """
import sys
sys.path[:0] = {paths!r}
from test_run import _config
from harness.runner.run import run
from pathlib import Path
run(_config(Path({out!r}), 1))
"""


@pytest.mark.slow
def test_resume_after_kill_gives_the_uninterrupted_records(tmp_path: Path) -> None:
    reference = tmp_path / "reference"
    run(_config(reference, 1))
    killed = tmp_path / "killed"
    code = _CHILD.format(paths=[str(HERE), str(HERE.parent / "env")], out=str(killed))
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
    assert 3 <= partial < 9, partial
    run(replace(_config(killed, 1)))
    with TrialStore(reference / STORE_FILE) as a, TrialStore(store_path) as b:
        assert _essence(b.records("runner_policies:TopDown")) == _essence(
            a.records("runner_policies:TopDown")
        )


def test_broken_policies_are_recorded_not_fatal(tmp_path: Path) -> None:
    config = _config(tmp_path / "bad", 1, ("runner_policies:Raising", "runner_policies:NotAGrasp"))
    run(config)
    with TrialStore(tmp_path / "bad" / STORE_FILE) as s:
        raising = s.records("runner_policies:Raising")
        garbage = s.records("runner_policies:NotAGrasp")
    assert len(raising) == 9 and all(r.outcome.cause.value == "policy_error" for r in raising)
    assert "planner crashed" in raising[0].outcome.detail
    assert all(r.outcome.cause.value == "policy_error" for r in garbage)
    assert "not a Grasp" in garbage[0].outcome.detail


def test_resume_with_another_config_is_refused(tmp_path: Path) -> None:
    config = _config(tmp_path / "r", 1, ("runner_policies:Raising",))
    run(config)
    with pytest.raises(Exception, match=r"differ|config"):
        run(replace(config, seed=1))


def test_recordings_are_written_and_verify(tmp_path: Path) -> None:
    config = replace(_config(tmp_path / "rec", 1), record=True, recording_layout="run")
    run(config)
    merged = tmp_path / "rec" / "recordings" / "runner_policies_TopDown.rrd"
    files = sorted((tmp_path / "rec" / "recordings").rglob("*/*.rrd"))
    assert len(files) == 9 and all(f.stat().st_size > 0 for f in files)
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
