"""CoACD in a child process: a time budget it cannot overrun, and a crash that cannot take us down.

This module imports only numpy and coacd so that a spawned child starts in well under a second.
"""

from __future__ import annotations

import multiprocessing
import queue
from typing import Any

import coacd
import numpy as np

# How long to wait for a child that finished to hand its result over.
_RESULT_GRACE_S = 5.0


def _run(vertices: np.ndarray, faces: np.ndarray, kwargs: dict[str, Any], out: Any) -> None:
    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(vertices, faces), **kwargs)
    out.put([(np.asarray(v, np.float64), np.asarray(f, np.int64)) for v, f in parts])


def run_coacd_bounded(
    vertices: np.ndarray, faces: np.ndarray, kwargs: dict[str, Any], budget_s: float
) -> list[tuple[np.ndarray, np.ndarray]] | None:
    """CoACD's parts for the mesh (vertices (n, 3) float64, faces (m, 3) int32), or None on timeout.

    Raises RuntimeError if the child dies (CoACD segfaults on some degenerate inputs). A daemonic
    process (a multiprocessing.Pool worker) may not have children: there CoACD runs in-process,
    without a budget, and the caller's process pool is what bounds it.
    """
    if multiprocessing.current_process().daemon:
        coacd.set_log_level("error")
        parts = coacd.run_coacd(coacd.Mesh(vertices, faces), **kwargs)
        return [(np.asarray(v, np.float64), np.asarray(f, np.int64)) for v, f in parts]
    ctx = multiprocessing.get_context("spawn")
    out = ctx.Queue()
    child = ctx.Process(target=_run, args=(vertices, faces, kwargs, out), daemon=True)
    child.start()
    try:
        return out.get(timeout=budget_s)
    except queue.Empty:
        if child.is_alive():
            child.kill()
            child.join()
            return None
        raise RuntimeError(f"CoACD exited with code {child.exitcode} without a result") from None
    finally:
        if child.is_alive():
            child.join(timeout=_RESULT_GRACE_S)
            if child.is_alive():
                child.kill()
        out.close()
