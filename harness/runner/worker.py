"""The body of a pool worker process: choose GL, build the runner, then run one job per message.

Kept free of heavy imports: the spawned process imports this module first, and the GL backend must
be exported before anything imports mujoco (the payload's unpickling does).
"""

from __future__ import annotations

import importlib
import os
import pickle
import signal
import threading
import time
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from multiprocessing.connection import Connection
from typing import Any

from harness.headless import configure_gl

PARENT_CHECK_S = 1.0
"""How often a worker checks that the process that started it is still there."""
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
"""What OpenMP (torch), MKL and OpenBLAS (numpy) read for their thread counts when first loaded."""


def _watch_parent(parent_pid: int) -> None:
    """Exit this process soon after the parent is gone (kill -9 of the parent leaves no orphans)."""
    while True:
        time.sleep(PARENT_CHECK_S)
        if os.getppid() != parent_pid:
            os._exit(1)


def thread_defaults(threads: int) -> dict[str, str]:
    """THREAD_VARIABLES as a worker starts with them: this process's own where set (a user's
    setting wins), else `threads`."""
    return {name: os.environ.get(name, str(threads)) for name in THREAD_VARIABLES}


@contextmanager
def math_threads(threads: int) -> Iterator[None]:
    """Within the block, THREAD_VARIABLES default to `threads` (a user's own setting wins), so a
    process started inside it has them from its first instruction; restored on exit."""
    missing = [name for name in THREAD_VARIABLES if name not in os.environ]
    os.environ.update({name: str(threads) for name in missing})
    try:
        yield
    finally:
        for name in missing:
            os.environ.pop(name, None)


def build_runner(factory: str, payload: bytes) -> Any:
    """`factory` ("module:function") applied to the unpickled payload: a worker's runner."""
    module, _, attr = factory.partition(":")
    build = getattr(importlib.import_module(module), attr)
    return build(pickle.loads(payload))


def serve(conn: Connection, factory: str, payload: bytes, parent_pid: int) -> None:
    """Answer ("job", j) with ("result", runner.run(j)) until ("stop", None) or the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group; the parent decides
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
    configure_gl()
    try:
        runner = build_runner(factory, payload)
    except Exception as exc:  # reported to the parent, which stops the run with this message
        detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        conn.send(("init_error", detail))
        return
    conn.send(("ready", None))
    try:
        while True:
            try:
                kind, job = conn.recv()
            except (EOFError, OSError):
                return
            if kind != "job":
                return
            conn.send(("result", runner.run(job)))
    finally:
        close = getattr(runner, "close", None)
        if close is not None:
            close()
