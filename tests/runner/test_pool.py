"""The worker pool: a dead worker costs exactly its job, start failures stop the run, close stops all."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from harness.runner.pool import WORKER_MATH_THREADS, WorkerPool, WorkerStartError

HERE = Path(__file__).resolve().parent
FACTORY = "pool_jobs:make"


@pytest.fixture(autouse=True)
def _importable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]))


def test_every_job_runs_once_across_workers() -> None:
    with WorkerPool(2, FACTORY, "ok") as pool:
        finished = list(pool.run(list(range(6))))
    assert sorted(f.job for f in finished) == list(range(6))
    assert all(f.result is not None and f.result[0] == 2 * f.job for f in finished)
    assert len({f.result[1] for f in finished if f.result}) <= 2


def test_a_dying_worker_costs_only_its_job() -> None:
    with WorkerPool(2, FACTORY, "ok") as pool:
        finished = {f.job: f for f in pool.run([0, 1, -1, 2, 3, 4])}
    assert set(finished) == {0, 1, -1, 2, 3, 4}
    dead = finished[-1]
    assert dead.result is None and dead.exitcode == 7
    assert all(finished[j].result == (2 * j, finished[j].result[1]) for j in (0, 1, 2, 3, 4))  # type: ignore[index]


def test_a_runner_that_cannot_be_built_stops_the_run() -> None:
    with (
        pytest.raises(WorkerStartError, match="cannot build the runner"),
        WorkerPool(2, FACTORY, "fail") as pool,
    ):
        list(pool.run([1, 2]))


def test_close_stops_busy_workers() -> None:
    pool: WorkerPool[int, tuple[int, int]] = WorkerPool(1, FACTORY, "ok")
    jobs = pool.run([1, -2])
    first = next(jobs)  # job 1 done; the worker now sleeps in job -2
    time.sleep(0.5)
    pids = pool.worker_pids()
    started = time.perf_counter()
    pool.close()
    assert first.result is not None and time.perf_counter() - started < 10
    assert len(pids) == 1
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def test_workers_start_with_one_math_thread_whatever_their_number(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each worker's OpenMP threads are fixed (oversubscription slows torch; a count that followed
    --workers could change a learned policy's floats), a user's own OMP_NUM_THREADS wins, and the
    parent's environment is left as it was."""
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    for workers in (1, 2):
        with WorkerPool(workers, FACTORY, "ok") as pool:
            seen = {f.result[0] for f in pool.run([-3] * workers) if f.result}
        assert seen == {WORKER_MATH_THREADS} == {1}
    assert "OMP_NUM_THREADS" not in os.environ
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    with WorkerPool(1, FACTORY, "ok") as pool:
        assert [f.result[0] for f in pool.run([-3]) if f.result] == [3]
