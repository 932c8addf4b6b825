"""`run` with the Ray executor: the local executor's records, on a Ray instance the run starts and stops."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
import ray
from runner_setup import essence, run_config

from harness.errors import ConfigError
from harness.runner.run import STORE_FILE, RunConfig, run
from harness.store import TrialStore


@pytest.mark.slow
def test_the_ray_executor_gives_the_local_executors_records(tmp_path: Path) -> None:
    local = run_config(tmp_path / "local", 1, objects=2, in_process=True)
    run(local)
    assert not ray.is_initialized()
    run(replace(local, out_dir=tmp_path / "ray", in_process=False, executor="ray", workers=2))
    assert not ray.is_initialized()  # the run stopped the local instance it started
    with TrialStore(tmp_path / "local" / STORE_FILE) as a, TrialStore(tmp_path / "ray" / STORE_FILE) as b:
        here, there = a.records("runner_policies:TopDown"), b.records("runner_policies:TopDown")
    assert len(here) == 6 and essence(here) == essence(there)
    assert sum(r.success for r in here) >= 1


def test_ray_settings_are_checked_before_anything_runs() -> None:
    with pytest.raises(ConfigError, match="valid: local, ray"):
        RunConfig(executor="slurm")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="cannot use the Ray executor"):
        RunConfig(executor="ray", in_process=True)
    with pytest.raises(ConfigError, match="needs --executor ray"):
        RunConfig(address="auto")
