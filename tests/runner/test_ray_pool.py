"""The Ray executor's pool on a real local Ray instance: the `WorkerPool` contract on actors."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import ray

from harness.errors import ConfigError
from harness.runner import ray_pool
from harness.runner.pool import WORKER_MATH_THREADS, WorkerStartError
from harness.runner.ray_pool import RAY_HINT, RayPool, import_ray, ray_session

HERE = Path(__file__).resolve().parent
FACTORY = "pool_jobs:make"


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    """A local Ray instance for this file, its workers able to import the test jobs."""
    saved = {name: os.environ.get(name) for name in ("PYTHONPATH", "OMP_NUM_THREADS")}
    os.environ["PYTHONPATH"] = os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])
    os.environ.pop("OMP_NUM_THREADS", None)
    try:
        with ray_session(None):
            yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    assert not ray.is_initialized()  # the session stopped the instance it started


def test_every_job_runs_once_across_actors(local_ray: None) -> None:
    with RayPool(2, FACTORY, "ok") as pool:
        finished = list(pool.run(list(range(6))))
    assert sorted(f.job for f in finished) == list(range(6))
    assert all(f.result is not None and f.result[0] == 2 * f.job for f in finished)
    pids = {f.result[1] for f in finished if f.result}
    assert 1 <= len(pids) <= 2 and os.getpid() not in pids  # the jobs ran in the actors


def test_a_dying_actor_costs_only_its_job(local_ray: None) -> None:
    with RayPool(2, FACTORY, "ok") as pool:
        finished = {f.job: f for f in pool.run([0, 1, -1, 2, 3, 4])}
    assert set(finished) == {0, 1, -1, 2, 3, 4}
    dead = finished[-1]
    assert dead.result is None and dead.detail is not None and dead.detail.startswith("Ray worker lost")
    assert all(finished[j].result is not None for j in (0, 1, 2, 3, 4))
    assert [finished[j].result[0] for j in (0, 1, 2, 3, 4)] == [0, 2, 4, 6, 8]  # type: ignore[index]


def test_a_runner_that_raises_costs_its_job_and_says_why(local_ray: None) -> None:
    with RayPool(1, FACTORY, "ok") as pool:
        finished = {f.job: f for f in pool.run([1, -4, 2, 3])}
    assert finished[-4].result is None and "RuntimeError: job -4 raised" in (finished[-4].detail or "")
    assert [finished[j].result[0] for j in (1, 2, 3)] == [2, 4, 6]  # type: ignore[index]  # a fresh actor


def test_a_runner_that_cannot_be_built_stops_the_run(local_ray: None) -> None:
    with (
        pytest.raises(WorkerStartError, match="cannot build the runner"),
        RayPool(2, FACTORY, "fail") as pool,
    ):
        list(pool.run([1, 2]))


def test_a_node_with_other_outcome_versions_stops_the_run(
    local_ray: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    here = {**ray_pool.outcome_versions(), "mujoco": "0.0.1"}  # as if this process had another MuJoCo
    monkeypatch.setattr(ray_pool, "outcome_versions", lambda: here)
    with (
        pytest.raises(WorkerStartError, match=r"mujoco .* there, 0\.0\.1 here") as error,
        RayPool(1, FACTORY, "ok") as pool,
    ):
        list(pool.run([1]))
    assert "constraints.txt" in str(error.value)


def test_actors_start_with_the_local_workers_math_threads(local_ray: None) -> None:
    with RayPool(2, FACTORY, "ok") as pool:
        seen = {f.result[0] for f in pool.run([-3, -3]) if f.result}
    assert seen == {WORKER_MATH_THREADS}


def test_workers_zero_takes_one_actor_per_cluster_cpu(local_ray: None) -> None:
    with RayPool(0, FACTORY, "ok") as pool:
        finished = list(pool.run(list(range(4))))
    assert len(finished) == 4 and pool._workers == int(ray.cluster_resources()["CPU"])


def test_a_missing_ray_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # what `import ray` sees where it is not installed
    with pytest.raises(ConfigError) as error:
        import_ray()
    assert RAY_HINT in str(error.value) and "graspbench[ray]" in str(error.value)
