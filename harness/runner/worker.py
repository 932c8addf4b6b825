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


def limit_threads(threads: int) -> None:
    """Cap this process's math-library threads at `threads` (the user's own settings win).

    Each worker would otherwise start one thread per core, so workers x cores threads share the
    cores, and the many small tensor operations of C-SJO's 300 steps wait on each other (two
    2-thread workers on 2 cores: 2.4 to 3.4 s per isolated `pcr+csjo` plan, against 1.8 to 2.9 s
    with one thread each). Called before anything loads those libraries."""
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, str(threads))


def _build(factory: str, payload: bytes) -> Any:
    module, _, attr = factory.partition(":")
    build = getattr(importlib.import_module(module), attr)
    return build(pickle.loads(payload))


def serve(conn: Connection, factory: str, payload: bytes, parent_pid: int, threads: int = 1) -> None:
    """Answer ("job", j) with ("result", runner.run(j)) until ("stop", None) or the pipe closes;
    `threads` caps the math libraries' threads (`limit_threads`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group; the parent decides
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
    limit_threads(threads)
    configure_gl()
    try:
        runner = _build(factory, payload)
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
