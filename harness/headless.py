"""Pick an OpenGL backend for MuJoCo before it is imported, so headless machines render by default.

MuJoCo reads `MUJOCO_GL` once, when `mujoco` is first imported; unset, it uses GLFW, which needs a
display: on a headless server a Renderer then fails, and in a spawned worker the failed GLFW
initialisation has been seen to abort the process (`__cxa_guard_acquire detected recursive
initialization`). So `import harness`, the CLI and every runner worker call `configure_gl()`
before mujoco is imported. A backend the user set always wins; with a display, MuJoCo's default
stays; without one, EGL then OSMesa are each tried in a short child process (exactly what
mujoco.Renderer does), and the first that renders is exported, so worker processes inherit it.

This module imports nothing heavy: it must run before mujoco is imported.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, MutableMapping
from dataclasses import dataclass

from harness.errors import GraspbenchError

HEADLESS_BACKENDS = ("egl", "osmesa")
"""Offscreen backends tried in order when there is no display (both are Mesa on Linux)."""
PROBE_TIMEOUT_S = 60.0
"""A backend probe that takes longer than this is taken as not working (a hung driver)."""
INSTALL_HINT = (
    "install Mesa's EGL (Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri) or OSMesa "
    "(apt-get install libosmesa6), or set MUJOCO_GL to a backend that works here (egl, osmesa, glfw)"
)
# Creates a tiny model and renders one depth frame: the same calls the harness makes.
_PROBE = (
    "import mujoco\n"
    "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"0.1\"/></worldbody></mujoco>')\n"
    "r = mujoco.Renderer(m, 8, 8)\n"
    "r.enable_depth_rendering()\n"
    "r.update_scene(mujoco.MjData(m))\n"
    "r.render()\n"
    "r.close()\n"
)


class GlBackendError(GraspbenchError):
    """No OpenGL backend can render offscreen on this machine."""


@dataclass(frozen=True)
class GlChoice:
    """What `configure_gl` decided.

    Attributes:
        backend: the MUJOCO_GL value in effect (None: MuJoCo's default, GLFW).
        reason: why, in a few words (for logs and error messages).
        failures: backend -> why its probe failed, for the backends tried.
    """

    backend: str | None
    reason: str
    failures: tuple[tuple[str, str], ...] = ()

    @property
    def ok(self) -> bool:
        return self.backend is not None or self.reason == "display"

    def error(self) -> GlBackendError:
        tried = "; ".join(f"{name}: {why}" for name, why in self.failures) or "nothing tried"
        return GlBackendError(
            f"no OpenGL backend can render offscreen (no display, MUJOCO_GL unset; tried {tried}). "
            f"Fix: {INSTALL_HINT}"
        )


def mujoco_backend() -> str | None:
    """The backend an already imported mujoco chose ("" for its default, GLFW); None if mujoco's
    GL module is not imported yet (then MUJOCO_GL will decide when it is)."""
    module = sys.modules.get("mujoco.rendering.classic.gl_context") or sys.modules.get("mujoco.gl_context")
    chosen = getattr(module, "_MUJOCO_GL", None) if module is not None else None
    return chosen if isinstance(chosen, str) else None


def check_renderer_backend() -> None:
    """Raise GlBackendError where creating a mujoco.Renderer would abort the whole process.

    GLFW without a display does not raise: it has been seen to abort in libc++ (`__cxa_guard_acquire
    detected recursive initialization`). That happens when mujoco is imported before the backend is
    chosen, e.g. a script that imports mujoco itself before using the harness.
    """
    chosen = mujoco_backend()
    if chosen is None:
        chosen = os.environ.get("MUJOCO_GL", "")
    if chosen.lower() in ("", "glfw", "enable", "enabled", "on", "true", "1") and not has_display(os.environ):
        raise GlBackendError(
            "mujoco would render with GLFW, which needs a display, and there is none (mujoco was "
            "imported before graspbench chose a headless backend). Fix: set MUJOCO_GL=egl (or osmesa) "
            "before starting Python, or call harness.headless.configure_gl() before importing mujoco"
        )


def has_display(environ: MutableMapping[str, str]) -> bool:
    """True where MuJoCo's default (GLFW) can open a context: an X or Wayland display, or not Linux."""
    if not sys.platform.startswith("linux"):
        return True  # macOS (CGL) and Windows (WGL) need no display server
    return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))


def probe_backend(backend: str) -> str | None:
    """None if `MUJOCO_GL=backend` renders a depth frame in a fresh child process, else why not."""
    env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE],
            env=env,
            capture_output=True,
            text=True,
            timeout=PROBE_TIMEOUT_S,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return f"no answer in {PROBE_TIMEOUT_S:.0f} s"
    if done.returncode == 0:
        return None
    lines = [line for line in done.stderr.strip().splitlines() if line.strip()]
    return lines[-1].strip() if lines else f"exit code {done.returncode}"


def configure_gl(
    environ: MutableMapping[str, str] | None = None, probe: Callable[[str], str | None] = probe_backend
) -> GlChoice:
    """Choose MuJoCo's GL backend and export it in `environ` (default: this process's environment).

    Call before `mujoco` is imported; later calls are cheap (the exported choice is then "set").
    Never raises: a machine with no working backend gets a GlChoice whose `error()` says what to
    install, and callers that must render raise it (the run preflight does, before any job).
    """
    env = os.environ if environ is None else environ
    chosen = env.get("MUJOCO_GL")
    if chosen:
        if chosen in HEADLESS_BACKENDS:
            env.setdefault("PYOPENGL_PLATFORM", chosen)
        return GlChoice(chosen, "set")
    if has_display(env):
        return GlChoice(None, "display")
    failures: list[tuple[str, str]] = []
    for backend in HEADLESS_BACKENDS:
        why = probe(backend)
        if why is None:
            env["MUJOCO_GL"] = backend
            env["PYOPENGL_PLATFORM"] = backend
            return GlChoice(backend, "headless", tuple(failures))
        failures.append((backend, why))
    return GlChoice(None, "none works", tuple(failures))
