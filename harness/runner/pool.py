"""Worker processes that hold one job each, so a worker that dies costs only the job it held.

`concurrent.futures.ProcessPoolExecutor` cannot say which job a dead worker was running: one
segfault breaks the pool and fails every pending future. Here the parent hands each worker one
job at a time over its own pipe and watches the worker's process sentinel, so a death (segfault,
`os._exit`, the OOM killer) is pinned on exactly one job; a fresh worker takes the dead one's place
and the other jobs go on.

Workers are spawned (no inherited GL contexts or threads) and run `harness.runner.worker.serve`,
which ignores SIGINT (the parent decides when to stop), exits when the parent is gone, and picks
the GL backend before anything imports mujoco. Leaving the pool (normally, on Ctrl-C, on SIGTERM
turned into an exception) terminates every worker.
"""

from __future__ import annotations

import os
import pickle
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from multiprocessing import get_context
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from types import TracebackType
from typing import Any, Generic, TypeVar

from harness.errors import GraspbenchError
from harness.runner import worker

J = TypeVar("J")
R = TypeVar("R")

MAX_START_FAILURES = 3
"""Workers that die or fail before taking their first job, in a row, before the run stops."""
STOP_WAIT_S = 5.0
"""How long a terminated worker gets to exit before it is killed."""


WORKER_MATH_THREADS = 1
"""OpenMP / MKL / OpenBLAS threads of each worker (`worker.math_threads`). Parallelism comes from
the processes. Left at their defaults, each worker would start a thread per core: workers x cores
threads on the cores, and C-SJO's many small tensor operations wait on each other (two 2-thread
workers on 2 cores: 2.4 to 3.4 s per isolated `pcr+csjo` plan, against 1.8 to 2.9 s with one thread
each). A fixed count, not cores / workers, also keeps a learned policy's floats (which can change
with torch's thread count) the same whatever `--workers` is and whichever machine runs it."""


class WorkerStartError(GraspbenchError):
    """Workers cannot start (a systemic fault, not a scene result); the message says why."""


@dataclass(frozen=True)
class Finished(Generic[J, R]):
    """A job's result, or `result is None` when its worker died running it: `exitcode` the
    process's exit code where known, `detail` what the executor knows of the death."""

    job: J
    result: R | None
    exitcode: int | None = None
    detail: str | None = None


@dataclass
class _Slot:
    process: BaseProcess
    conn: Connection
    ready: bool = False
    job: Any = None
    busy: bool = False


class WorkerPool(Generic[J, R]):
    """`workers` processes running `factory(payload).run(job)`; use as a context manager.

    Args:
        workers: how many processes.
        factory: "module:function" building the per-worker runner from the payload; its result
            needs `run(job)` and may have `close()`.
        payload: handed to the factory in each worker (pickled here, unpickled there after the GL
            backend is chosen, so that unpickling may import mujoco).
    """

    def __init__(self, workers: int, factory: str, payload: object) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self._workers = workers
        self._factory = factory
        self._payload = pickle.dumps(payload)
        self._ctx = get_context("spawn")
        self._slots: list[_Slot] = []
        self._start_failures = 0

    def __enter__(self) -> WorkerPool[J, R]:
        return self

    def __exit__(self, *exc: type[BaseException] | BaseException | TracebackType | None) -> None:
        self.close()

    def _spawn(self) -> _Slot:
        parent, child = self._ctx.Pipe(duplex=True)
        process = self._ctx.Process(
            target=worker.serve,
            args=(child, self._factory, self._payload, os.getpid()),
            name="graspbench-worker",
            daemon=True,
        )
        with worker.math_threads(WORKER_MATH_THREADS):
            process.start()
        child.close()
        return _Slot(process, parent)

    def run(self, jobs: Sequence[J]) -> Iterator[Finished[J, R]]:
        """Yield every job's `Finished`, in completion order; each job runs exactly once."""
        queue: deque[J] = deque(jobs)
        remaining = len(queue)
        while len(self._slots) < min(self._workers, remaining):
            self._slots.append(self._spawn())
        while remaining:
            for slot in self._slots:
                if slot.ready and not slot.busy and queue:
                    slot.job, slot.busy = queue.popleft(), True
                    slot.conn.send(("job", slot.job))
            handles: dict[Any, _Slot] = {}
            for slot in self._slots:
                handles[slot.conn] = slot
                handles[slot.process.sentinel] = slot
            for handle in wait(list(handles)):
                slot = handles[handle]
                if slot not in self._slots:
                    continue  # already found dead in this round
                message = _try_receive(slot.conn)
                if message is not None:
                    finished = self._handle(slot, message)
                    if finished is not None:
                        remaining -= 1
                        yield finished
                    continue
                if handle is slot.conn or not slot.process.is_alive():
                    dead = self._bury(slot)
                    if dead is not None:
                        remaining -= 1
                        yield dead
                    if queue:
                        self._slots.append(self._spawn())

    def _bury(self, slot: _Slot) -> Finished[J, R] | None:
        """Reap a worker whose pipe closed or whose process exited; its job, if it held one."""
        slot.process.join(STOP_WAIT_S)
        if slot.process.is_alive():
            slot.process.kill()
            slot.process.join(STOP_WAIT_S)
        self._slots.remove(slot)
        slot.conn.close()
        code = slot.process.exitcode
        if slot.busy:
            return Finished(slot.job, None, code)
        if not slot.ready:
            self._start_failed(f"a worker exited with code {code} before it was ready")
        return None

    def _handle(self, slot: _Slot, message: tuple[str, Any]) -> Finished[J, R] | None:
        kind, body = message
        if kind == "ready":
            slot.ready = True
            self._start_failures = 0
            return None
        if kind == "init_error":
            raise WorkerStartError(f"a worker could not start: {body}")
        if kind == "result":
            job, slot.job, slot.busy = slot.job, None, False
            return Finished(job, body)
        raise RuntimeError(f"unknown worker message {kind!r}")

    def _start_failed(self, why: str) -> None:
        self._start_failures += 1
        if self._start_failures >= MAX_START_FAILURES:
            raise WorkerStartError(f"{why}, {self._start_failures} times in a row; see the messages above")

    def worker_pids(self) -> list[int]:
        """Process ids of the live workers (for monitoring and tests)."""
        return [s.process.pid for s in self._slots if s.process.pid is not None]

    def close(self) -> None:
        """Stop every worker: ask, then terminate, then kill; never leaves one running."""
        slots, self._slots = self._slots, []
        for slot in slots:
            try:
                slot.conn.send(("stop", None))
            except (OSError, ValueError):
                pass
        for slot in slots:
            slot.process.join(0.5)
            if slot.process.is_alive():
                slot.process.terminate()
                slot.process.join(STOP_WAIT_S)
            if slot.process.is_alive():
                slot.process.kill()
                slot.process.join(STOP_WAIT_S)
            slot.conn.close()


def _try_receive(conn: Connection) -> tuple[str, Any] | None:
    """The next message if one is waiting; None if there is none or the pipe is closed."""
    try:
        return conn.recv() if conn.poll() else None
    except (EOFError, OSError):
        return None
