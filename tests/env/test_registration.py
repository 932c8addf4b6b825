"""Registration happens on `import harness.env` only, is idempotent, and gym.make builds the envs."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import pytest
from tiny_assets import TinyAsset

import harness.env
from harness.env.config import EnvConfig
from harness.env.grasp_env import ClutterGraspEnv, IsolatedGraspEnv
from harness.perception.observation import ObservationConfig


def test_import_harness_registers_nothing() -> None:
    code = (
        "import gymnasium, harness; "
        "assert not [k for k in gymnasium.registry if k.startswith('graspbench/')]; "
        "import harness.env; "
        "assert {'graspbench/IsolatedGrasp-v0', 'graspbench/ClutterGrasp-v0'} <= set(gymnasium.registry)"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_register_envs_is_idempotent() -> None:
    before = {k: gym.registry[k] for k in harness.env.ENTRY_POINTS}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        harness.env.register_envs()
        harness.env.register_envs()
    assert all(gym.registry[k] is spec for k, spec in before.items())
    assert gym.registry[harness.env.CLUTTER_ID].entry_point == "harness.env.entry:clutter"


@pytest.mark.usefixtures("sim_ready")
def test_make_builds_the_envs(cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig) -> None:
    cfg = EnvConfig(assets=cubes, observation=small_obs, objects_per_scene=2)
    for env_id, cls in (
        (harness.env.ISOLATED_ID, IsolatedGraspEnv),
        (harness.env.CLUTTER_ID, ClutterGraspEnv),
    ):
        env = gym.make(env_id, config=cfg, clutter_kind="packed")
        assert isinstance(env.unwrapped, cls) and env.unwrapped.config.clutter_kind == "packed"
        obs, info = env.reset(seed=0)
        assert obs in env.observation_space and info["instances"]
        env.close()
