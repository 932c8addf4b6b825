"""Run a protocol for one or more policies: parallel jobs, durable records, resume after a crash.

The parent process is the only writer of the run's SQLite store; workers return each scene's
records and the parent commits them as they arrive. A scene is done when its last record says so
(`extra["scene_done"]`). On resume, unfinished scenes run again from their seed; since a job is
deterministic, the records already committed are reproduced exactly and stored once (the store
ignores identical duplicates and refuses different ones), so nothing is lost or repeated.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Literal

from harness import __version__
from harness.env.config import EnvConfig, load_assets
from harness.protocols.protocols import ProtocolScale, protocol_tasks
from harness.protocols.task import SceneTask
from harness.runner.scene_job import JobRunner, JobSettings
from harness.store import TrialRecord, TrialStore
from policies.registry import get_policy

STORE_FILE = "trials.sqlite"
RECORDINGS_DIR = "recordings"


@dataclass(frozen=True)
class RunConfig:
    """A run: which protocol, on which set, for which policies, with which seed.

    Attributes:
        protocol: a name from harness.protocols.protocols.PROTOCOLS.
        object_set: the object set scenes are drawn from.
        policies: policy names or "module:attr" specs, compared on identical scenes.
        seed: the run seed; scene seeds derive from it.
        scale: multiples of the protocol's counts.
        env: robot, observation, execution and physics settings.
        workers: worker processes (0: all cores).
        out_dir: where the store and reports go.
        record: write a rerun recording of every scene under out_dir/recordings.
        recording_layout: "scene" keeps one .rrd per scene (what workers write); "run" also merges
            each policy's scenes into recordings/<policy>.rrd once the policy's jobs are done.
    """

    protocol: str = "paper"
    object_set: str = "realworld"
    policies: tuple[str, ...] = ("antipodal", "random")
    seed: int = 0
    scale: ProtocolScale = field(default_factory=ProtocolScale)
    env: EnvConfig = field(default_factory=EnvConfig)
    workers: int = 0
    out_dir: Path = Path("runs/paper")
    record: bool = False
    recording_layout: Literal["scene", "run"] = "scene"

    def identity(self) -> dict[str, Any]:
        """What must match for a resume: everything that changes the trials (not workers, not paths)."""
        env = asdict(self.env)
        env.pop("assets", None)
        return {
            "protocol": self.protocol,
            "object_set": self.object_set,
            "seed": self.seed,
            "scale": asdict(self.scale),
            "env": env,
        }


@dataclass(frozen=True)
class Progress:
    """What the parent knows after each finished job (for progress bars)."""

    policy: str
    done_jobs: int
    total_jobs: int
    attempts: int
    successes: int


def run_id(policy: str) -> str:
    return f"{policy}"


def pending_tasks(store: TrialStore, rid: str, tasks: Sequence[SceneTask]) -> list[SceneTask]:
    """The tasks whose scene has no final record yet."""
    done = {r.scene_id for r in store.records(rid) if r.extra.get("scene_done")}
    return [t for t in tasks if t.scene_id not in done]


def run(config: RunConfig, on_progress: Callable[[Progress], None] | None = None) -> Path:
    """Run (or resume) every policy of `config`; returns the store's path."""
    config.out_dir.mkdir(parents=True, exist_ok=True)
    path = config.out_dir / STORE_FILE
    env = config.env
    assets = load_assets(env)
    names = [a.name for a in assets]
    tasks = protocol_tasks(config.protocol, names, config.seed, config.scale)
    workers = config.workers or max(1, os.cpu_count() or 1)
    with TrialStore(path) as store:
        for policy in config.policies:
            rid = run_id(policy)
            store.create_run(rid, {**config.identity(), "policy": policy}, __version__)
            todo = pending_tasks(store, rid, tasks)
            record_dir = config.out_dir / RECORDINGS_DIR if config.record else None
            settings = JobSettings(rid, policy, config.object_set, env, record_dir)
            done_jobs = len(tasks) - len(todo)
            stats = _tally(store.records(rid))
            for records in _execute(settings, todo, workers):
                for record in records:
                    store.add(record)
                done_jobs += 1
                stats = (stats[0] + len(records), stats[1] + sum(r.success for r in records))
                if on_progress is not None:
                    on_progress(Progress(policy, done_jobs, len(tasks), stats[0], stats[1]))
            if record_dir is not None and config.recording_layout == "run":
                merge_recordings(
                    record_dir / rid.replace(":", "_"), record_dir / f"{rid.replace(':', '_')}.rrd"
                )
    return path


def merge_recordings(scene_dir: Path, out: Path) -> Path:
    """Merge a policy's per-scene .rrd files into one with `rerun rrd merge` (rerun's own CLI)."""
    files = sorted(scene_dir.glob("*.rrd"))
    if not files:
        raise FileNotFoundError(f"no recordings in {scene_dir} to merge")
    with out.open("wb") as fh:
        subprocess.run(
            [sys.executable, "-m", "rerun", "rrd", "merge", *map(str, files)],
            stdout=fh,
            stderr=subprocess.PIPE,
            check=True,
        )
    return out


def _tally(records: Sequence[TrialRecord]) -> tuple[int, int]:
    return len(records), sum(r.success for r in records)


def _execute(settings: JobSettings, tasks: Sequence[SceneTask], workers: int) -> Iterator[list[TrialRecord]]:
    """Yield each task's records as it finishes (in a worker pool, or inline for one worker)."""
    if not tasks:
        return
    if workers <= 1:
        runner = _make_runner(settings)
        try:
            for task in tasks:
                yield runner.run(task)
        finally:
            runner.close()
        return
    with ProcessPoolExecutor(
        max_workers=workers, mp_context=get_context("spawn"), initializer=_init_worker, initargs=(settings,)
    ) as pool:
        pending: set[Future[list[TrialRecord]]] = {pool.submit(_run_in_worker, t) for t in tasks}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                yield future.result()


def _make_runner(settings: JobSettings) -> JobRunner:
    return JobRunner(settings, get_policy(settings.policy), load_assets(settings.env))


# A worker process's job runner, built once by the pool initializer (process-local by design:
# building the envs, the IK and loading the assets costs seconds, a job a fraction of that).
_WORKER: dict[str, JobRunner] = {}


def _init_worker(settings: JobSettings) -> None:
    _WORKER["runner"] = _make_runner(settings)


def _run_in_worker(task: SceneTask) -> list[TrialRecord]:
    return _WORKER["runner"].run(task)
