"""One scene-drawing path: the env reproduces exactly the scenes (and observations) the runner runs."""

from __future__ import annotations

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import data_equivalence
from tiny_assets import TinyAsset

import harness.env
from harness.env.config import EnvConfig
from harness.env.scenes import build_scene, draw_scene
from harness.errors import ConfigError
from harness.perception.observation import ObservationConfig
from harness.protocols.protocols import ProtocolScale, protocol_tasks
from harness.protocols.task import SceneTask, draw_objects


def _config(cubes: tuple[TinyAsset, ...], obs: ObservationConfig) -> EnvConfig:
    return EnvConfig(assets=cubes, observation=obs, objects_per_scene=2)


@pytest.mark.usefixtures("sim_ready")
def test_clutter_env_reset_seed_is_the_protocols_scene(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    cfg = _config(cubes, small_obs)
    names = [c.name for c in cubes]
    seed = 1234
    task = SceneTask("cluttered", "cluttered/0000", 0, "pile", draw_objects(names, seed, 2), 0, seed, 10)
    runner_scene = build_scene(task, {c.name: c for c in cubes}, cfg)
    with gym.make(harness.env.CLUTTER_ID, config=cfg) as env:
        obs_env, info = env.reset(seed=seed)
        obs_runner, info_runner = env.reset(seed=seed, options={"scene": runner_scene})  # the runner's call
        _, info_task = env.reset(seed=seed, options={"task": task})
        assert info["scene"] == runner_scene.to_json() == info_task["scene"] == info_runner["scene"]
        assert data_equivalence(obs_env, obs_runner)


@pytest.mark.usefixtures("sim_ready")
def test_isolated_env_builds_a_protocol_task_exactly(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    cfg = _config(cubes, small_obs)
    task = protocol_tasks("isolated", [c.name for c in cubes], 0)[4]
    with gym.make(harness.env.ISOLATED_ID, config=cfg) as env:
        _, info = env.reset(seed=task.seed, options={"task": task.to_json()})
        assert info["scene"] == build_scene(task, {c.name: c for c in cubes}, cfg).to_json()


def test_protocol_scenes_hold_draw_objects_choice() -> None:
    names = [f"obj_{i}" for i in range(8)]
    for task in protocol_tasks("cluttered", names, 7, ProtocolScale(scenes=4)):
        assert task.objects == draw_objects(names, task.seed, 5)


def test_unknown_kind_lists_the_kinds(cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig) -> None:
    with pytest.raises(ConfigError, match="valid: isolated, pile, packed"):
        draw_scene("heap", list(cubes), 0, 0, _config(cubes, small_obs))  # type: ignore[arg-type]
