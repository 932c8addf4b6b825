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
import time
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, get_args

from harness import __version__
from harness.env.config import EnvConfig, load_assets
from harness.errors import ConfigError
from harness.headless import configure_gl
from harness.protocols.protocols import ProtocolScale, check_protocol, protocol_tasks
from harness.protocols.task import SceneTask
from harness.runner.pool import WorkerPool
from harness.runner.preflight import preflight
from harness.runner.ray_pool import RayPool, import_ray, ray_session
from harness.runner.scene_job import RETRY_ON_RESUME, JobRunner, JobSettings, worker_died_record
from harness.store import TrialRecord, TrialStore
from harness.versions import outcome_versions
from policies.observation import CLOUD_INSTANCE
from policies.registry import get_policy

STORE_FILE = "trials.sqlite"
RECORDINGS_DIR = "recordings"
Executor = Literal["local", "ray"]
EXECUTORS: tuple[str, ...] = get_args(Executor)


@dataclass(frozen=True)
class RunConfig:
    """A run: which protocol, on which set, for which policies, with which seed.

    Attributes:
        protocol: a name from harness.protocols.protocols.PROTOCOLS.
        object_set: the object set scenes are drawn from.
        policies: policy names or "module:attr" specs, compared on identical scenes.
        max_objects: use only the first N objects of the set (quick runs; None: all).
        seed: the run seed; scene seeds derive from it.
        scale: multiples of the protocol's counts.
        env: robot, observation, execution and physics settings.
        workers: worker processes (0: all cores). Scenes always run in worker processes, so a
            worker that dies (segfault, OOM kill) costs one scene, recorded as `harness_error`.
        in_process: run the scenes in this process instead (debugging, profiling); a crash of
            the simulation then ends the run.
        out_dir: where the store and reports go.
        record: write a rerun recording of every scene under out_dir/recordings.
        recording_layout: "scene" keeps one .rrd per scene (what workers write); "run" also merges
            each policy's scenes into recordings/<policy>.rrd once the policy's jobs are done.
        executor: "local" (worker processes on this machine) or "ray" (Ray actors, on a local
            Ray instance or the cluster at `address`); the same records either way.
        address: the Ray cluster to join (`ray start --head` prints it; "auto" finds one started
            on this machine); None starts a local Ray instance for the run.
    """

    protocol: str = "paper"
    object_set: str = "realworld"
    policies: tuple[str, ...] = ("antipodal", "random")
    max_objects: int | None = None
    seed: int = 0
    scale: ProtocolScale = field(default_factory=ProtocolScale)
    env: EnvConfig = field(default_factory=EnvConfig)
    workers: int = 0
    in_process: bool = False
    out_dir: Path = Path("runs/paper")
    record: bool = False
    recording_layout: Literal["scene", "run"] = "scene"
    executor: Executor = "local"
    address: str | None = None

    def __post_init__(self) -> None:
        if self.executor not in EXECUTORS:
            raise ConfigError(f"unknown executor {self.executor!r}; valid: {', '.join(EXECUTORS)}")
        if self.executor == "ray" and self.in_process:
            raise ConfigError("in_process runs the scenes in this process: it cannot use the Ray executor")
        if self.address is not None and self.executor != "ray":
            raise ConfigError(f"a cluster address ({self.address!r}) needs --executor ray")
        if self.workers < 0:
            raise ConfigError(f"workers (--workers) must be >= 0 (0: one per core), got {self.workers}")
        if self.max_objects is not None and self.max_objects < 1:
            raise ConfigError(f"max_objects (--objects) must be >= 1, got {self.max_objects}")
        if not self.policies:
            raise ConfigError("give at least one policy (--policies NAME ...)")

    def identity(self, objects: Sequence[str]) -> dict[str, Any]:
        """What must match for a resume: everything that changes the trials (not workers, not
        paths): the settings, the objects scenes are drawn from, and the outcome-deciding versions."""
        env = asdict(self.env)
        env.pop("assets", None)
        return {
            "protocol": self.protocol,
            "object_set": self.object_set,
            "objects": list(objects),
            "seed": self.seed,
            "scale": asdict(self.scale),
            "env": env,
            "versions": outcome_versions(),
        }


@dataclass(frozen=True)
class Progress:
    """What the parent knows after each finished job (for progress bars and log lines).

    Attributes:
        policy: the policy whose job finished.
        scene_id: the scene it ran.
        scene_causes: how each of its attempts ended, in order.
        done_jobs, total_jobs: the policy's scenes done (resumed ones included) and in all.
        attempts, successes: the policy's records so far and how many of them succeeded.
        causes: cause -> records so far, for this policy.
        elapsed_s: seconds since this run (all policies) started.
        remaining_jobs: jobs left in this run, over every policy (for an ETA).
        run_jobs_done: jobs finished in this invocation, over every policy (for an ETA).
    """

    policy: str
    scene_id: str
    scene_causes: tuple[str, ...]
    done_jobs: int
    total_jobs: int
    attempts: int
    successes: int
    causes: dict[str, int]
    elapsed_s: float
    remaining_jobs: int
    run_jobs_done: int

    @property
    def eta_s(self) -> float | None:
        """Seconds left at this invocation's pace so far (None before the first job)."""
        if not self.run_jobs_done:
            return None
        return self.elapsed_s / self.run_jobs_done * self.remaining_jobs


def run_id(policy: str) -> str:
    return f"{policy}"


def pending_tasks(store: TrialStore, rid: str, tasks: Sequence[SceneTask]) -> list[SceneTask]:
    """The tasks whose scene has no final record yet, or ended in a retryable harness error
    (a worker that died): `--resume` runs these again from their seed."""
    done = {
        r.scene_id
        for r in store.records(rid)
        if r.extra.get("scene_done") and not r.extra.get(RETRY_ON_RESUME)
    }
    return [t for t in tasks if t.scene_id not in done]


def run(config: RunConfig, on_progress: Callable[[Progress], None] | None = None) -> Path:
    """Run (or resume) every policy of `config`; returns the store's path.

    Preflight first (GL, robot model, object set, protocol, policies): a fault that would fail
    every scene stops the run here, before the store is written.
    """
    configure_gl()  # exported before the workers start, so they inherit the choice
    check_protocol(config.protocol)
    if config.executor == "ray":
        import_ray()  # a missing extra stops the run here, not at its first scene
    report = preflight(config.env.robot, config.policies)
    if CLOUD_INSTANCE in report.observation_keys and not config.env.observation.cloud_instances:
        observation = replace(config.env.observation, cloud_instances=True)  # a policy's GT masks
        config = replace(config, env=replace(config.env, observation=observation))
    env = config.env
    assets = load_assets(env, config.max_objects, workers=os.cpu_count() or 1)  # a first build
    if config.max_objects is not None:
        env = replace(env, assets=assets)  # the workers get exactly these
    names = [a.name for a in assets]
    tasks = protocol_tasks(config.protocol, names, config.seed, config.scale)
    config.out_dir.mkdir(parents=True, exist_ok=True)
    path = config.out_dir / STORE_FILE
    start = time.perf_counter()
    with _executor_session(config), TrialStore(path) as store:
        plan: list[tuple[str, list[SceneTask]]] = []
        for policy in config.policies:
            rid = run_id(policy)
            store.create_run(rid, {**config.identity(names), "policy": policy}, __version__)
            plan.append((policy, pending_tasks(store, rid, tasks)))
        remaining = sum(len(todo) for _, todo in plan)
        finished_here = 0
        for policy, todo in plan:
            rid = run_id(policy)
            # Absolute: a Ray actor's working directory is not this process's.
            record_dir = config.out_dir.resolve() / RECORDINGS_DIR if config.record else None
            settings = JobSettings(rid, policy, config.object_set, env, record_dir)
            done_jobs = len(tasks) - len(todo)
            rerun = {t.scene_id for t in todo}  # their stored records (if any) are about to be replaced
            kept = [r for r in store.records(rid) if r.scene_id not in rerun]
            causes = Counter(r.outcome.cause.value for r in kept)
            attempts, successes = len(kept), sum(r.success for r in kept)
            for task, records in _execute(settings, todo, config):
                store.replace_scene(rid, task.scene_id, records)
                done_jobs += 1
                finished_here += 1
                remaining -= 1
                attempts += len(records)
                successes += sum(r.success for r in records)
                causes.update(r.outcome.cause.value for r in records)
                if on_progress is not None:
                    on_progress(
                        Progress(
                            policy=policy,
                            scene_id=task.scene_id,
                            scene_causes=tuple(r.outcome.cause.value for r in records),
                            done_jobs=done_jobs,
                            total_jobs=len(tasks),
                            attempts=attempts,
                            successes=successes,
                            causes=dict(causes),
                            elapsed_s=time.perf_counter() - start,
                            remaining_jobs=remaining,
                            run_jobs_done=finished_here,
                        )
                    )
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


def _executor_session(config: RunConfig) -> AbstractContextManager[None]:
    """Connected to Ray for the whole run (every policy's actors) with the Ray executor."""
    return ray_session(config.address) if config.executor == "ray" else nullcontext()


def _execute(
    settings: JobSettings, tasks: Sequence[SceneTask], config: RunConfig
) -> Iterator[tuple[SceneTask, list[TrialRecord]]]:
    """Yield (task, records) as each task finishes: in worker processes, on Ray actors, or in this
    process (`in_process`)."""
    if not tasks:
        return
    if config.in_process:
        runner = make_runner(settings)
        try:
            for task in tasks:
                yield task, runner.run(task)
        finally:
            runner.close()
        return
    # Building a worker's envs, IK and assets costs seconds, a job a fraction of that: each worker
    # builds one JobRunner and keeps it for every job it is handed.
    factory = f"{__name__}:make_runner"
    pool: WorkerPool[SceneTask, list[TrialRecord]] | RayPool[SceneTask, list[TrialRecord]]
    if config.executor == "ray":
        pool = RayPool(min(config.workers, len(tasks)), factory, settings)
    else:
        pool = WorkerPool(min(config.workers or max(1, os.cpu_count() or 1), len(tasks)), factory, settings)
    with pool:
        for finished in pool.run(tasks):
            if finished.result is None:
                record = worker_died_record(settings, finished.job, finished.exitcode, finished.detail)
                yield finished.job, [record]
            else:
                yield finished.job, finished.result


def make_runner(settings: JobSettings) -> JobRunner:
    """One worker's job runner (the pool's factory)."""
    return JobRunner(settings, get_policy(settings.policy), load_assets(settings.env))
