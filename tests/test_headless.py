"""The GL backend choice: the user's MUJOCO_GL wins, a display keeps MuJoCo's default, and a
headless machine gets the first backend that renders, or one message saying what to install."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from harness.headless import HEADLESS_BACKENDS, configure_gl


def _headless_env() -> dict[str, str]:
    """This process's environment as a new user's headless shell has it: no GL choice, no display."""
    return {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}


def _never(backend: str) -> str | None:
    raise AssertionError(f"probed {backend} although nothing needed probing")


def test_user_choice_wins() -> None:
    env = {"MUJOCO_GL": "osmesa", "DISPLAY": ":0"}
    choice = configure_gl(env, probe=_never)
    assert (choice.backend, choice.reason, choice.ok) == ("osmesa", "set", True)
    assert env["PYOPENGL_PLATFORM"] == "osmesa"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="displays are an X/Wayland notion")
def test_a_display_keeps_mujocos_default() -> None:
    env = {"DISPLAY": ":0"}
    choice = configure_gl(env, probe=_never)
    assert choice.ok and choice.backend is None and "MUJOCO_GL" not in env


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="headless means Linux here")
def test_headless_takes_the_first_backend_that_renders() -> None:
    tried: list[str] = []

    def probe(backend: str) -> str | None:
        tried.append(backend)
        return None if backend == "osmesa" else "eglInitialize failed"

    env: dict[str, str] = {}
    choice = configure_gl(env, probe=probe)
    assert tried == list(HEADLESS_BACKENDS) and choice.backend == "osmesa"
    assert env["MUJOCO_GL"] == env["PYOPENGL_PLATFORM"] == "osmesa"
    assert choice.failures == (("egl", "eglInitialize failed"),)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="headless means Linux here")
def test_no_backend_is_one_message_naming_what_to_install() -> None:
    env: dict[str, str] = {}
    choice = configure_gl(env, probe=lambda backend: f"{backend} missing")
    assert not choice.ok and "MUJOCO_GL" not in env
    message = str(choice.error())
    assert "egl: egl missing" in message and "osmesa: osmesa missing" in message
    assert "apt-get install libegl1" in message and "libosmesa6" in message and "\n" not in message


@pytest.mark.render
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="headless means Linux here")
def test_renders_with_no_mujoco_gl_and_no_display() -> None:
    env = _headless_env()
    code = (
        "from harness.headless import configure_gl\n"
        "choice = configure_gl()\n"
        "import mujoco\n"
        "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"0.1\"/></worldbody></mujoco>')\n"
        "r = mujoco.Renderer(m, 16, 16)\n"
        "r.enable_depth_rendering()\n"
        "r.update_scene(mujoco.MjData(m))\n"
        "assert r.render().shape == (16, 16)\n"
        "print(choice.backend)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() in HEADLESS_BACKENDS


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="headless means Linux here")
def test_glfw_without_display_is_an_error_not_an_abort() -> None:
    env = _headless_env()
    code = (
        "import mujoco\n"  # before any choice: mujoco settles on GLFW
        "from harness.perception.render import probe_gl\n"
        "print(probe_gl())\n"
    )
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert "GLFW, which needs a display" in done.stdout and "MUJOCO_GL=egl" in done.stdout


@pytest.mark.render
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="headless means Linux here")
def test_gym_make_renders_headless_with_no_setup() -> None:
    env = _headless_env()
    code = (
        "import gymnasium as gym\n"
        "import harness.env\n"
        "from harness.headless import mujoco_backend\n"
        "import sys\n"
        "sys.path.insert(0, 'tests')\n"
        "from tiny_assets import tiny_asset\n"
        "import trimesh\n"
        "from harness.env.config import EnvConfig\n"
        "asset = tiny_asset('box', trimesh.creation.box((0.05, 0.05, 0.05)))\n"
        "env = gym.make('graspbench/IsolatedGrasp-v0', config=EnvConfig(assets=(asset,)))\n"
        "obs, _ = env.reset(seed=0)\n"
        "print(mujoco_backend(), obs['depth'].shape)\n"
    )
    root = Path(__file__).resolve().parents[1]
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=root, capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split()[0] in HEADLESS_BACKENDS
