"""Scene jobs on a Ray cluster: the same contract as `WorkerPool`, on actors instead of processes.

Each Ray actor is one worker: it picks its node's GL backend, builds the runner from the payload
once and runs one job at a time, so a dead actor (segfault, OOM kill, a lost node) costs exactly
the job it held, which comes back as `Finished(result=None)` and is recorded as a retryable harness
error; a fresh actor takes its place. An actor that cannot build its runner, or whose node has other
outcome-deciding package versions than this process (`harness.versions`), is a systemic fault and
stops the run before its first job. The parent stays the store's only writer: actors return
records, they never write.

Actors start with the same math-thread count as local workers (`WORKER_MATH_THREADS`, a user's own
`OMP_NUM_THREADS` winning), so a learned policy's floats match the local executor's.
"""

from __future__ import annotations

import os
import pickle
import sys
from collections import deque
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType, TracebackType
from typing import Any, Generic, TypeVar

from harness.errors import ConfigError
from harness.headless import configure_gl
from harness.runner.pool import MAX_START_FAILURES, WORKER_MATH_THREADS, Finished, WorkerStartError
from harness.runner.worker import build_runner, thread_defaults
from harness.versions import outcome_versions

J = TypeVar("J")
R = TypeVar("R")

START_TIMEOUT_S = 300.0
"""How long a replacement actor may wait for a CPU while no other actor is working."""
RAY_HINT = "the Ray executor needs Ray: pip install 'graspbench[ray]' (or pip install ray)"


def import_ray() -> ModuleType:
    """The `ray` module, or a ConfigError saying how to install it."""
    try:
        import ray  # noqa: PLC0415 (optional: only the Ray executor needs it)
    except ImportError as exc:
        raise ConfigError(f"{RAY_HINT} ({exc})") from exc
    return ray


@contextmanager
def ray_session(address: str | None) -> Iterator[None]:
    """Connected to Ray for the block: the cluster at `address` ("auto": the one `ray start` runs on
    this machine; "ray://host:10001": a remote one), or, with None, a Ray already initialised in
    this process or else a local instance started here and shut down on exit."""
    ray = import_ray()
    started = False
    if not ray.is_initialized():
        # A local instance's workers can import what this process can (`module:attr` policies),
        # as spawned local workers can.
        local: dict[str, Any] = {}
        if address is None:
            local["runtime_env"] = {"env_vars": {"PYTHONPATH": _import_path()}}
        try:
            # "local": always a new instance, never a cluster RAY_ADDRESS or `ray start` points at.
            ray.init(address=address or "local", include_dashboard=False, logging_level="WARNING", **local)
        except ConnectionError as exc:
            raise ConfigError(f"cannot reach the Ray cluster at {address!r}: {exc}") from exc
        started = True
    try:
        yield
    finally:
        if started:
            ray.shutdown()


def _import_path() -> str:
    """This process's import path beyond the interpreter's own (which every worker has)."""
    own = (sys.prefix, sys.base_prefix, sys.exec_prefix)
    extra = [p for p in sys.path if p and Path(p).is_dir() and not p.startswith(own)]
    return os.pathsep.join(dict.fromkeys(extra))


class _Actor:
    """The body of one Ray worker (wrapped by `ray.remote` when the pool starts)."""

    def __init__(self, factory: str, payload: bytes) -> None:
        configure_gl()  # before the payload's unpickling imports mujoco
        self._runner = build_runner(factory, payload)

    def ready(self) -> dict[str, str]:
        """This node's outcome-deciding package versions (the pool refuses a node that differs)."""
        return outcome_versions()

    def run(self, job: Any) -> Any:
        """The runner's result for one job (its records)."""
        return self._runner.run(job)


def _why(exc: BaseException) -> str:
    """The first line of what went wrong: the runner's own exception where Ray wraps one."""
    cause = getattr(exc, "cause", None)
    if isinstance(cause, BaseException):
        return f"{type(cause).__name__}: {cause}".splitlines()[0]
    lines = [line for line in str(exc).splitlines() if line.strip()]
    return lines[0] if lines else type(exc).__name__


class RayPool(Generic[J, R]):
    """`workers` Ray actors running `factory(payload).run(job)`, inside a `ray_session`; use as a
    context manager. `workers` 0 takes one actor per CPU of the cluster."""

    def __init__(self, workers: int, factory: str, payload: object) -> None:
        if workers < 0:
            raise ValueError(f"workers must be >= 0, got {workers}")
        self._ray = import_ray()
        if not self._ray.is_initialized():
            raise RuntimeError("RayPool needs a connected Ray (use it inside ray_session)")
        self._workers = workers or max(1, int(self._ray.cluster_resources().get("CPU", 1)))
        self._factory, self._payload = factory, pickle.dumps(payload)
        self._remote = self._ray.remote(num_cpus=1, max_restarts=0)(_Actor)
        self._actors: list[Any] = []
        self._start_failures = 0

    def __enter__(self) -> RayPool[J, R]:
        return self

    def __exit__(self, *exc: type[BaseException] | BaseException | TracebackType | None) -> None:
        self.close()

    def _launch(self) -> tuple[Any, Any]:
        """A new actor and the reference its `ready` answers on (its runner built)."""
        options = {"runtime_env": {"env_vars": thread_defaults(WORKER_MATH_THREADS)}}
        actor = self._remote.options(**options).remote(self._factory, self._payload)
        self._actors.append(actor)
        return actor, actor.ready.remote()

    def _check_ready(self, actor: Any, ready: Any, *, first: bool) -> bool:
        """Whether a started actor can take jobs; a WorkerStartError for a node with other versions,
        for any failure of the `first` actors, and for `MAX_START_FAILURES` failed replacements in a
        row (a lost node's replacement may fail once)."""
        try:
            install = self._ray.get(ready)
        except self._ray.exceptions.RayError as exc:
            self._discard(actor)
            self._start_failures += 1
            if first or self._start_failures >= MAX_START_FAILURES:
                raise WorkerStartError(f"a Ray worker could not start: {exc}") from exc
            return False
        ours = outcome_versions()
        if install != ours:
            differ = ", ".join(
                f"{name} {install.get(name)} there, {ours.get(name)} here"
                for name in sorted(set(ours) | set(install))
                if install.get(name) != ours.get(name)
            )
            raise WorkerStartError(
                f"a Ray node has other outcome-deciding versions ({differ}): its trials would "
                "differ. Fix: install the same versions on every node (pip install -c "
                "constraints.txt -e '.[ray]')"
            )
        self._start_failures = 0
        return True

    def _discard(self, actor: Any) -> None:
        if actor in self._actors:
            self._actors.remove(actor)
        self._ray.kill(actor, no_restart=True)

    def run(self, jobs: Sequence[J]) -> Iterator[Finished[J, R]]:
        """Yield every job's `Finished`, in completion order; each job runs exactly once.

        The first actors must all start before any job is handed out (a systemic fault stops the
        run before its first scene); a replacement starts while the others go on working."""
        queue: deque[J] = deque(jobs)
        for actor, ready in [self._launch() for _ in range(min(self._workers, len(queue)))]:
            self._check_ready(actor, ready, first=True)
        idle = list(self._actors)
        starting: dict[Any, Any] = {}  # replacement actor -> its ready reference
        pending: dict[Any, tuple[Any, J]] = {}  # job result ref -> (actor, job)
        while queue or pending:
            while idle and queue:
                actor, job = idle.pop(), queue.popleft()
                pending[actor.run.remote(job)] = (actor, job)
            if not pending and not starting:  # every actor lost and none to replace it
                raise WorkerStartError("every Ray worker was lost; see the messages above")
            refs = [*pending, *starting.values()]
            done, _ = self._ray.wait(refs, num_returns=1, timeout=None if pending else START_TIMEOUT_S)
            if not done:
                raise WorkerStartError(
                    f"no Ray worker could start within {START_TIMEOUT_S:.0f} s and none is running: "
                    "the cluster has no free CPU (a node was lost?)"
                )
            ref = done[0]
            if ref not in pending:
                actor = next(a for a, r in starting.items() if r == ref)
                del starting[actor]
                if self._check_ready(actor, ref, first=False):
                    idle.append(actor)
                elif queue:
                    actor, ready = self._launch()
                    starting[actor] = ready
                continue
            actor, job = pending.pop(ref)
            try:
                result = self._ray.get(ref)
            except self._ray.exceptions.RayError as exc:
                # The actor died, or its runner raised (a local worker would die of it): either way
                # only this job is lost, and the actor is replaced (its state is not to be trusted).
                self._discard(actor)
                if queue:
                    actor, ready = self._launch()
                    starting[actor] = ready
                yield Finished(job, None, None, f"Ray worker lost: {_why(exc)}")
                continue
            idle.append(actor)
            yield Finished(job, result)

    def close(self) -> None:
        """Kill every actor (a busy one's job is abandoned, as the local pool's is)."""
        actors, self._actors = self._actors, []
        for actor in actors:
            self._ray.kill(actor, no_restart=True)
