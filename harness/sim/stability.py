"""Detect a simulation that has gone unstable, from MuJoCo's own warning counters."""

from __future__ import annotations

import mujoco
import numpy as np


def check_stable(model: mujoco.MjModel, data: mujoco.MjData) -> str | None:
    """None if the simulation looks healthy, else a short reason.

    Unhealthy: any `data.warning[i].number > 0` (named by its `mujoco.mjtWarning`, e.g.
    mjWARN_BADQACC, which MuJoCo also logs to MUJOCO_LOG.TXT), or non-finite qpos, qvel or qacc.
    `model` is accepted so callers can pass the pair they step; only `data` is read.
    """
    del model  # the state and counters live in data
    state = (data.qpos, data.qvel, data.qacc)
    if not data.warning.number.any() and all(np.isfinite(v).all() for v in state):
        return None  # the healthy case, every step of every attempt, decided in four array reads
    return _reasons(data)


def _reasons(data: mujoco.MjData) -> str | None:
    """What check_stable reports once its quick test has failed (None if nothing is wrong)."""
    state = (data.qpos, data.qvel, data.qacc)
    reasons: list[str] = []
    for index in range(int(mujoco.mjtWarning.mjNWARNING)):
        stat = data.warning[index]
        if stat.number > 0:
            name = mujoco.mjtWarning(index).name
            reasons.append(f"{name} x{stat.number} (info {stat.lastinfo})")
    for label, values in zip(("qpos", "qvel", "qacc"), state, strict=True):
        if not np.all(np.isfinite(values)):
            reasons.append(f"non-finite {label}")
    return "; ".join(reasons) if reasons else None


class StabilityWatch:
    """`check_stable` for one MjData stepped many times (an attempt's every physics step): the
    arrays it reads are views into the data's fixed buffers, looked up once instead of every step."""

    def __init__(self, data: mujoco.MjData) -> None:
        self._data = data
        self._warnings = data.warning.number
        self._state = (data.qpos, data.qvel, data.qacc)

    def check(self) -> str | None:
        """`check_stable(model, data)`, the same answer."""
        if not self._warnings.any() and all(np.isfinite(v).all() for v in self._state):
            return None
        return _reasons(self._data)
