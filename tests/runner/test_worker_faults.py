"""Faults around the workers: one dies mid-scene, the parent is killed, the parent is terminated."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from runner_setup import PATHS, essence, run_config

from harness.execution.outcome import Cause
from harness.runner.run import STORE_FILE, run
from harness.store import TrialStore

DIES_ONCE = "runner_policies:DiesOnce"
TOP_DOWN = "runner_policies:TopDown"


@pytest.mark.slow
def test_a_worker_that_dies_costs_its_scene_and_resume_retries_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("DIE_ONCE_MARKER", str(tmp_path / "died"))
    out = tmp_path / "run"
    run(run_config(out, 2, (DIES_ONCE,), objects=2))
    with TrialStore(out / STORE_FILE) as store:
        records = store.records(DIES_ONCE)
    dead = [r for r in records if r.outcome.cause is Cause.HARNESS_ERROR]
    assert len(records) == 6 and len(dead) == 1  # the other 5 scenes finished
    assert dead[0].outcome.detail == "worker died (exit code 3)"
    # Resume runs the dead worker's scene again (the marker is taken now, so it plans as TopDown)
    # and the run then holds exactly an uninterrupted TopDown run's trials.
    run(run_config(out, 2, (DIES_ONCE,), objects=2))
    reference = tmp_path / "reference"
    run(run_config(reference, 1, (TOP_DOWN,), objects=2, in_process=True))
    with TrialStore(out / STORE_FILE) as a, TrialStore(reference / STORE_FILE) as b:
        resumed, clean = essence(a.records(DIES_ONCE)), essence(b.records(TOP_DOWN))
    for r in (*resumed, *clean):
        del r["run_id"], r["policy"]
    assert resumed == clean


_CHILD = """
import signal, sys
sys.path[:0] = {paths!r}
from pathlib import Path
from runner_setup import run_config
from harness.cli.commands import _on_sigterm
from harness.runner.run import run
signal.signal(signal.SIGTERM, _on_sigterm)
run(run_config(Path({out!r}), 2))
"""


def _children(pid: int) -> list[int]:
    """Processes whose parent is `pid` (Linux /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    return state != "Z"


def _start_run(out: Path) -> tuple[subprocess.Popen[bytes], list[int]]:
    """A run in a child process, once its two workers are busy; (child, worker pids)."""
    child = subprocess.Popen([sys.executable, "-c", _CHILD.format(paths=list(PATHS), out=str(out))])
    deadline = time.time() + 120
    while time.time() < deadline:
        if (out / STORE_FILE).exists():
            with TrialStore(out / STORE_FILE) as store:
                if store.has_run(TOP_DOWN) and store.count(TOP_DOWN) >= 1:
                    break
        time.sleep(0.2)
    workers = [
        p for p in _children(child.pid) if "resource_tracker" not in Path(f"/proc/{p}/cmdline").read_text()
    ]
    assert len(workers) >= 2, workers
    return child, workers


def _wait_gone(pids: list[int], seconds: float) -> list[int]:
    deadline = time.time() + seconds
    while time.time() < deadline and any(_alive(p) for p in pids):
        time.sleep(0.2)
    return [p for p in pids if _alive(p)]


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_exit_when_the_parent_is_killed(tmp_path: Path) -> None:
    child, workers = _start_run(tmp_path / "killed")
    child.send_signal(signal.SIGKILL)
    child.wait()
    assert _wait_gone(workers, 15) == []


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigterm_stops_the_workers_and_keeps_finished_trials(tmp_path: Path) -> None:
    out = tmp_path / "terminated"
    child, workers = _start_run(out)
    child.send_signal(signal.SIGTERM)
    assert child.wait(timeout=30) != 0
    assert _wait_gone(workers, 5) == []
    with TrialStore(out / STORE_FILE) as store:
        kept = store.count(TOP_DOWN)
    assert 1 <= kept < 9  # what finished before the signal is stored (resume: test_run.py)
