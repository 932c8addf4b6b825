"""CoACD in a child process: a time budget it cannot overrun, and a crash that cannot take us down.

The child is `python -m harness.assets.coacd_worker`, fed the mesh on stdin and answering on
stdout, rather than a multiprocessing child: it does not re-import the caller's `__main__`
(scripts without a main guard work) and it may be started from daemonic pool workers.
This module imports only numpy and coacd so that the child starts in a fraction of a second.
"""

from __future__ import annotations

import io
import json
import subprocess
import sys
from typing import Any

import coacd
import numpy as np

# Seconds a killed child gets to go away.
_KILL_WAIT_S = 5.0


def run_coacd_bounded(
    vertices: np.ndarray, faces: np.ndarray, kwargs: dict[str, Any], budget_s: float
) -> list[tuple[np.ndarray, np.ndarray]] | None:
    """CoACD's parts for the mesh (vertices (n, 3) float64, faces (m, 3) int32), or None on timeout.

    Raises RuntimeError if the child fails (CoACD can crash on degenerate input).
    """
    request = io.BytesIO()
    np.savez(request, vertices=vertices, faces=faces, kwargs=np.array(json.dumps(kwargs)))
    proc = subprocess.Popen(
        [sys.executable, "-m", "harness.assets.coacd_worker"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        out, err = proc.communicate(request.getvalue(), timeout=budget_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate(timeout=_KILL_WAIT_S)
        return None
    if proc.returncode != 0:
        tail = err.decode(errors="replace").strip().splitlines()[-1:] or ["no message"]
        raise RuntimeError(f"CoACD exited with code {proc.returncode}: {tail[0]}")
    with np.load(io.BytesIO(out)) as npz:
        count = int(npz["count"])
        return [(npz[f"v{i}"].astype(np.float64), npz[f"f{i}"].astype(np.int64)) for i in range(count)]


def _serve() -> None:
    with np.load(io.BytesIO(sys.stdin.buffer.read())) as npz:
        vertices, faces = npz["vertices"], npz["faces"]
        kwargs = json.loads(str(npz["kwargs"]))
    coacd.set_log_level("off")
    parts = coacd.run_coacd(coacd.Mesh(vertices, faces), **kwargs)
    arrays: dict[str, Any] = {"count": np.array(len(parts))}
    for i, (v, f) in enumerate(parts):
        arrays[f"v{i}"] = np.asarray(v, np.float64)
        arrays[f"f{i}"] = np.asarray(f, np.int64)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    sys.stdout.buffer.write(buffer.getvalue())
    sys.stdout.buffer.flush()


if __name__ == "__main__":
    _serve()
