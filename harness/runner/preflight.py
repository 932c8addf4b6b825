"""Checks a run makes in the parent before any job starts: a systemic fault is not a scene result.

A missing robot model, a machine that cannot render, an object set that does not build or a policy
that cannot be constructed would fail every scene the same way; recorded per scene, they bury the
cause in hundreds of `harness_error` rows after minutes of work. Each check here fails within
seconds with one `PreflightError` line that names the fix, before the store is written.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from harness.errors import GraspbenchError
from harness.headless import INSTALL_HINT, configure_gl, probe_backend


class PreflightError(GraspbenchError):
    """A run cannot start on this machine; the message names what to fix."""


@dataclass(frozen=True)
class PreflightReport:
    """What the checks found.

    Attributes:
        gl_backend: the MUJOCO_GL value the workers will use ("glfw" where MuJoCo's default is used).
        robot: "arm" or "floating", compiled from the Menagerie models.
        policies: the policies constructed.
    """

    gl_backend: str
    robot: str
    policies: tuple[str, ...]
    observation_keys: tuple[str, ...] = ()


def check_gl() -> str:
    """The GL backend, after rendering one depth frame with it in a child process."""
    choice = configure_gl()
    if not choice.ok:
        raise PreflightError(str(choice.error()))
    backend = choice.backend or "glfw"
    if choice.reason != "headless":  # a headless choice was just probed by configure_gl
        why = probe_backend(backend)
        if why is not None:
            raise PreflightError(
                f"MUJOCO_GL={backend} cannot render a depth frame here ({why}). Fix: unset MUJOCO_GL to "
                f"let graspbench pick a headless backend, or {INSTALL_HINT}"
            )
    return backend


def check_robot(robot: str) -> None:
    """Compile the robot from the Menagerie models (MenagerieError names MENAGERIE_ROOT if missing)."""
    import mujoco  # noqa: PLC0415  (after check_gl: the GL backend is read at import)

    from harness.scene.spec import DEFAULT_CELL  # noqa: PLC0415
    from harness.scene.table import floating_config  # noqa: PLC0415
    from harness.sim.floating import add_floating_gripper  # noqa: PLC0415
    from harness.sim.robot import ArmConfig, add_arm  # noqa: PLC0415

    spec = mujoco.MjSpec()
    if robot == "arm":
        add_arm(spec, ArmConfig())
    else:
        add_floating_gripper(spec, floating_config(DEFAULT_CELL))
    try:
        spec.compile()
    except ValueError as exc:
        raise PreflightError(f"the {robot} robot model does not compile: {exc}") from None


def check_policies(policies: Sequence[str]) -> tuple[str, ...]:
    """Construct each policy once (a bad name, a missing weights file, a constructor that raises);
    returns the observation keys they ask for beyond the default ones."""
    from policies.base import observation_keys  # noqa: PLC0415
    from policies.registry import get_policy  # noqa: PLC0415

    keys: set[str] = set()
    for name in policies:
        try:
            keys.update(observation_keys(get_policy(name)))
        except GraspbenchError:
            raise
        except Exception as exc:  # any failure to construct stops the run with its message
            raise PreflightError(
                f"policy {name!r} cannot be constructed: {type(exc).__name__}: {exc}"
            ) from None
    return tuple(sorted(keys))


def preflight(robot: str, policies: Sequence[str]) -> PreflightReport:
    """GL, robot and policies, cheapest first; raises PreflightError (or the check's own error).

    The object set is checked next by the run itself (building it, then drawing the protocol's
    scenes from it), still before anything is written.
    """
    backend = check_gl()
    check_robot(robot)
    keys = check_policies(policies)
    return PreflightReport(backend, robot, tuple(policies), keys)
