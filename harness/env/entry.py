"""Gymnasium entry points: choose the GL backend, then import and build the env.

`gym.make("graspbench/...")` is often the first thing a script does; importing the env classes
imports mujoco, which fixes its GL backend for the process, so the choice is made here first.
"""

from __future__ import annotations

from typing import Any

from harness.headless import configure_gl


def isolated(**kwargs: Any) -> Any:
    """graspbench/IsolatedGrasp-v0: `IsolatedGraspEnv(**kwargs)`."""
    configure_gl()
    from harness.env.grasp_env import IsolatedGraspEnv  # noqa: PLC0415  (after the GL choice)

    return IsolatedGraspEnv(**kwargs)


def clutter(**kwargs: Any) -> Any:
    """graspbench/ClutterGrasp-v0: `ClutterGraspEnv(**kwargs)`."""
    configure_gl()
    from harness.env.grasp_env import ClutterGraspEnv  # noqa: PLC0415  (after the GL choice)

    return ClutterGraspEnv(**kwargs)
