"""TrialRecord JSON and the SQLite TrialStore: uniqueness, resume, config checks, a SIGKILLed writer."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from harness.execution.outcome import Cause, GraspOutcome
from harness.store import (
    DuplicateTrialError,
    RunConfigMismatch,
    StoreError,
    TrialKey,
    TrialRecord,
    TrialStore,
    UnknownRunError,
)
from policies.grasp import Grasp

REPO = Path(__file__).resolve().parents[1]
CONFIG = {"protocol": "pile", "scenes": 10, "camera": {"noise": "dex", "views": [1, 2]}}
KILL_AFTER = 150
CHILD_RECORDS = 100_000
CHILD_TIMEOUT_S = 60.0
CONCURRENT_RECORDS = 300


def make_record(i: int, run_id: str = "run", *, attempts_per_scene: int = 10) -> TrialRecord:
    """A deterministic, fully populated record; the child process and the parent build the same one."""
    scene, attempt = divmod(i, attempts_per_scene)
    causes = list(Cause)
    cause = causes[i % len(causes)]
    grasp = Grasp.from_approach([0.1, -0.2, -1.0], 0.3 + i, [0.01 * i, 0.5, 0.1], 0.04, 0.02, score=0.5)
    return TrialRecord(
        run_id=run_id,
        protocol="pile",
        policy="baseline",
        object_set="household",
        scene_id=f"pile-{scene:04d}",
        scene_index=scene,
        attempt=attempt,
        seed=1000 + scene,
        target=None if cause is Cause.NO_GRASP else f"mug_{i % 5}",
        grasp=None if cause is Cause.NO_GRASP else TrialRecord.grasp_array(grasp),
        outcome=GraspOutcome(
            cause=cause,
            target=f"mug_{i % 5}",
            held="mug_1" if cause is Cause.SUCCESS else None,
            lift_m=0.2 * (i % 3),
            slip_m=1e-3 * i,
            detail=f"trial {i} ünïcode",
            timings_s={"close": 0.25, "lift": 1.0 / (i + 1)},
        ),
        objects_presented=5,
        started_at_s=1.7e9 + i,
        wall_times_s={"policy": 0.1 * i, "total": 3.0},
        extra={"candidates": i, "nested": {"scores": [0.1, 0.2]}},
    )


def _child_main(path: str, count: int, start: int = 0) -> None:
    """Writes records start.. in order, printing each index once its commit returned."""
    with TrialStore(path) as store:
        store.create_run("run", CONFIG, "v1")
        for i in range(start, start + count):
            store.add(make_record(i))
            print(i, flush=True)


CHILD_SCRIPT = (
    "import sys; sys.path[:0] = [sys.argv[1], sys.argv[2]]\n"
    "import test_store; test_store._child_main(sys.argv[3], int(sys.argv[4]), int(sys.argv[5]))\n"
)


def _spawn_writer(path: Path, count: int, start: int = 0) -> subprocess.Popen[str]:
    argv = [str(REPO), str(REPO / "tests"), str(path), str(count), str(start)]
    return subprocess.Popen([sys.executable, "-c", CHILD_SCRIPT, *argv], stdout=subprocess.PIPE, text=True)


def test_record_json_round_trip() -> None:
    for i in range(len(Cause) * 2):
        record = make_record(i)
        text = json.dumps(record.to_json())
        assert TrialRecord.from_json(json.loads(text)) == record


def test_record_grasp_round_trip() -> None:
    record = make_record(3)
    grasp = record.executed_grasp()
    assert grasp is not None
    assert record.grasp is not None
    np.testing.assert_array_equal(grasp.to_graspnet_array(), np.asarray(record.grasp))


def test_record_validation() -> None:
    base = make_record(0).to_json()
    with pytest.raises(ValueError, match="17 finite"):
        TrialRecord.from_json({**base, "grasp": [0.0] * 16})
    with pytest.raises(ValueError, match="objects_presented"):
        TrialRecord.from_json({**base, "objects_presented": 0})
    with pytest.raises(ValueError, match="version"):
        TrialRecord.from_json({**base, "version": 99})
    with pytest.raises(ValueError, match="JSON-serialisable"):
        dataclasses.replace(make_record(0), extra={"bad": object()})


def test_add_records_in_stable_order(tmp_path: Path) -> None:
    with TrialStore(tmp_path / "run.sqlite") as store:
        assert not store.has_run("run")
        assert store.create_run("run", CONFIG, "v1") is False
        assert store.has_run("run")
        order = [7, 2, 25, 0, 13, 1]
        for i in order:
            assert store.add(make_record(i)) is True
        assert store.records("run") == tuple(make_record(i) for i in sorted(order))
        assert store.count("run") == len(order)
        info = store.run_info("run")
        assert info.config == CONFIG
        assert info.code_version == "v1"


def test_duplicate_add_identical_is_noop_and_different_raises(tmp_path: Path) -> None:
    with TrialStore(tmp_path / "run.sqlite") as store:
        store.create_run("run", CONFIG, "v1")
        record = make_record(4)
        assert store.add(record) is True
        assert store.add(record) is False
        assert store.count("run") == 1
        changed = TrialRecord.from_json({**record.to_json(), "wall_times_s": {"total": 9.0}})
        with pytest.raises(DuplicateTrialError, match=r"pile-0000.*attempt 4"):
            store.add(changed)
        assert store.records("run") == (record,)


def test_add_to_unknown_run_raises(tmp_path: Path) -> None:
    with TrialStore(tmp_path / "run.sqlite") as store, pytest.raises(UnknownRunError, match="create_run"):
        store.add(make_record(0, run_id="nope"))


def test_resume_lists_exactly_the_done_keys(tmp_path: Path) -> None:
    path = tmp_path / "run.sqlite"
    done = {0, 1, 2, 10, 11, 30}
    with TrialStore(path) as store:
        store.create_run("run", CONFIG, "v1")
        store.create_run("other", CONFIG, "v1")
        for i in done:
            store.add(make_record(i))
        store.add(make_record(5, run_id="other"))
    with TrialStore(path) as store:
        assert store.create_run("run", dict(reversed(list(CONFIG.items()))), "v1") is True
        expected = {TrialKey(make_record(i).scene_id, make_record(i).attempt) for i in done}
        assert store.done_keys("run") == expected
        assert store.done_keys("other") == {TrialKey("pile-0000", 5)}
        assert store.done_keys("missing") == frozenset()


def test_resume_with_other_config_names_both(tmp_path: Path) -> None:
    with TrialStore(tmp_path / "run.sqlite") as store:
        store.create_run("run", CONFIG, "v1")
        other = {**CONFIG, "camera": {"noise": "none", "views": [1, 2]}}
        with pytest.raises(RunConfigMismatch) as info:
            store.create_run("run", other, "v1")
        message = str(info.value)
        assert 'camera.noise: "dex" -> "none"' in message  # stored -> asked for
        with pytest.raises(RunConfigMismatch, match=r"code 'v1'.*'v2'"):
            store.create_run("run", CONFIG, "v2")
        assert store.create_run("run", CONFIG, "v2", allow_code_change=True) is True


def test_wal_and_synchronous(tmp_path: Path) -> None:
    path = tmp_path / "run.sqlite"
    TrialStore(path).close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert db.execute("PRAGMA user_version").fetchone()[0] == 1
    db.execute("PRAGMA user_version=7")
    db.close()
    with pytest.raises(StoreError, match="schema version 7"):
        TrialStore(path)


def test_store_refuses_use_after_fork(tmp_path: Path) -> None:
    store = TrialStore(tmp_path / "run.sqlite")
    store.create_run("run", CONFIG, "v1")
    pid = os.fork()
    if pid == 0:  # the child: using the parent's connection must raise, nothing else
        try:
            store.add(make_record(0))
        except StoreError:
            os._exit(0)
        os._exit(1)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    assert store.count("run") == 0
    store.close()


def test_sigkill_mid_write_keeps_every_committed_record(tmp_path: Path) -> None:
    path = tmp_path / "run.sqlite"
    child = _spawn_writer(path, CHILD_RECORDS)
    assert child.stdout is not None
    last = -1
    deadline = time.monotonic() + CHILD_TIMEOUT_S
    while last < KILL_AFTER and time.monotonic() < deadline:
        line = child.stdout.readline()
        if not line:
            break
        last = int(line)
    os.kill(child.pid, signal.SIGKILL)  # while it is still writing: no clean shutdown, no checkpoint
    child.wait()
    assert child.returncode == -signal.SIGKILL
    assert last >= KILL_AFTER, "the child did not get far enough before the deadline"

    db = sqlite3.connect(path)
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    db.close()
    with TrialStore(path) as store:
        records = store.records("run")
        # Everything reported as committed is there (the child may have run ahead of the pipe), in
        # order, with no gap and nothing half-written.
        assert len(records) >= last + 1
        assert records == tuple(make_record(i) for i in range(len(records)))
        assert store.create_run("run", CONFIG, "v1") is True
        assert store.add(make_record(len(records))) is True


def test_two_writer_processes_wait_for_each_other(tmp_path: Path) -> None:
    """Not the intended use (the parent writes), but the busy timeout keeps it correct."""
    path = tmp_path / "run.sqlite"
    writers = [_spawn_writer(path, CONCURRENT_RECORDS, start) for start in (0, CONCURRENT_RECORDS)]
    for writer in writers:
        writer.communicate(timeout=CHILD_TIMEOUT_S)
        assert writer.returncode == 0
    with TrialStore(path) as store:
        assert store.records("run") == tuple(make_record(i) for i in range(2 * CONCURRENT_RECORDS))
