"""The grasp envs through Gymnasium's own checker, and the episode semantics they promise."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env, data_equivalence
from tiny_assets import CUBE_M, TinyAsset

import harness.env
from harness.env.config import EnvConfig
from harness.env.grasp_env import ClutterGraspEnv, GraspEnv, IsolatedGraspEnv
from harness.execution.executor import ArmExecutor
from harness.execution.outcome import Cause, GraspOutcome
from harness.perception.observation import ObservationConfig
from harness.scene.spec import PlacedObject, SceneSpec

pytestmark = pytest.mark.usefixtures("sim_ready")
GRASP_DEPTH_M = 0.03
GRASP_WIDTH_M = 0.06


def top_down_action(pose: list[list[float]]) -> np.ndarray:
    """A top-down grasp on a cube with pose `pose` (4 x 4), closing along its most horizontal axis."""
    tf = np.asarray(pose)
    closing = tf[:3, int(np.argmin(np.abs(tf[2, :3])))].copy()
    closing[2] = 0.0
    closing /= np.linalg.norm(closing)
    top = tf[2, 3] + CUBE_M / 2
    action = np.concatenate(
        [[tf[0, 3], tf[1, 3], top], [0.0, 0.0, -1.0], closing, [GRASP_WIDTH_M, GRASP_DEPTH_M]]
    )
    return action.astype(np.float32)


def two_cubes(cubes: tuple[TinyAsset, ...]) -> SceneSpec:
    """cube_a and cube_b resting 20 cm apart: room for the fingers around either."""
    objects = []
    for asset, xy in zip(cubes[:2], ((-0.1, -0.05), (0.1, 0.05)), strict=True):
        tf = cubes[0].stable_poses[0].transform()
        tf[:2, 3] += xy
        objects.append(PlacedObject.from_transform(asset.name, asset.name, tf))
    return SceneSpec(objects=tuple(objects), robot="arm")


def config(cubes: tuple[TinyAsset, ...], obs: ObservationConfig, **fields: Any) -> EnvConfig:
    return EnvConfig(assets=cubes, observation=obs, objects_per_scene=3, **fields)


@pytest.mark.parametrize("env_id", [harness.env.ISOLATED_ID, harness.env.CLUTTER_ID])
def test_check_env_passes(env_id: str, cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig) -> None:
    env = gym.make(env_id, config=config(cubes, small_obs), render_mode="rgb_array")
    check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("mode", ["single", "fused"])
def test_observations_match_the_space(
    mode: str, cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    obs_config = ObservationConfig(
        mode=mode,  # pyright: ignore[reportArgumentType]
        intrinsics=small_obs.intrinsics,
        rgb=True,
        max_points=256,
    )
    with ClutterGraspEnv(config(cubes, obs_config)) as env:
        space = env.observation_space
        assert isinstance(space, gym.spaces.Dict)
        obs, info = env.reset(seed=0)
        after, *_ = env.step(top_down_action(info["scene"]["objects"][0]["pose"]))
        for o in (obs, after):
            assert set(o) == set(space.spaces)
            for key, sub in space.spaces.items():
                assert o[key].shape == sub.shape and o[key].dtype == sub.dtype, key
            assert o in space
        assert obs["cloud_mask"].any()


def test_centred_top_down_grasp_on_an_isolated_cube_succeeds(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    with IsolatedGraspEnv(config(cubes, small_obs)) as env:
        _, info = env.reset(seed=3)
        (placed,) = info["scene"]["objects"]
        _, reward, terminated, truncated, info = env.step(top_down_action(placed["pose"]))
        assert (reward, terminated, truncated) == (1.0, True, False)
        assert info["cause"] == "success" and info["outcome"]["target"] == placed["instance"]
        assert info["outcome"]["held"] == placed["instance"] and info["attempt"] == 1
        with pytest.raises(ResetNeeded):
            env.step(top_down_action(placed["pose"]))


def test_clutter_success_removes_the_object(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    with ClutterGraspEnv(config(cubes, small_obs)) as env:
        obs, info = env.reset(seed=0, options={"scene": two_cubes(cubes).to_json()})
        ids = info["segmentation_ids"]
        assert set(np.unique(obs["segmentation"])) == {-1, ids["cube_a"], ids["cube_b"]}
        poses = {o["instance"]: o["pose"] for o in info["scene"]["objects"]}
        obs, reward, terminated, truncated, info = env.step(top_down_action(poses["cube_a"]))
        assert (reward, terminated, truncated, info["cause"]) == (1.0, False, False, "success")
        assert info["removed"] == "cube_a" and info["fell_off"] == []
        assert info["instances"] == ["cube_b"] and list(info["segmentation_ids"]) == ["cube_b"]
        assert [o["instance"] for o in info["scene"]["objects"]] == ["cube_b"]
        assert set(np.unique(obs["segmentation"])) == {-1, ids["cube_b"]}  # ids stay fixed per episode
        b_after = np.asarray(info["scene"]["objects"][0]["pose"])
        assert np.allclose(b_after[:3, 3], np.asarray(poses["cube_b"])[:3, 3], atol=2e-3)
        obs, reward, terminated, truncated, info = env.step(top_down_action(b_after.tolist()))
        assert (reward, terminated, truncated) == (1.0, True, False)
        assert info["instances"] == [] and set(np.unique(obs["segmentation"])) == {-1}


def test_invalid_actions_are_invalid_action(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    with ClutterGraspEnv(config(cubes, small_obs, attempts_per_scene=4)) as env:
        _, first = env.reset(seed=1)
        valid = top_down_action(first["scene"]["objects"][0]["pose"])
        nan = valid.copy()
        nan[4] = np.nan
        outside = valid.copy()
        outside[0] = 5.0
        no_axis = valid.copy()
        no_axis[3:6] = 0.0
        for i, action in enumerate([nan, outside, no_axis, np.zeros(3)]):
            _, reward, terminated, truncated, info = env.step(action)
            assert (reward, info["cause"], info["outcome"]["target"]) == (0.0, "invalid_action", None)
            assert info["outcome"]["detail"] and info["scene"] == first["scene"]  # nothing moved
            assert (terminated, truncated) == (False, i == 3)  # the budget counts them


def test_same_seed_gives_identical_trajectories(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    obs_config = ObservationConfig(intrinsics=small_obs.intrinsics, noise="realsense", max_points=256)
    envs = [ClutterGraspEnv(config(cubes, obs_config)) for _ in range(2)]
    resets = [env.reset(seed=11) for env in envs]
    for (obs_a, info_a), (obs_b, info_b) in [resets]:
        assert data_equivalence(obs_a, obs_b, exact=True) and data_equivalence(info_a, info_b, exact=True)
    envs[0].action_space.seed(5)
    actions = [
        top_down_action(resets[0][1]["scene"]["objects"][0]["pose"]),
        envs[0].action_space.sample(),
        np.full(11, np.nan, np.float32),
    ]
    for action in actions:
        a, b = (env.step(action.copy()) for env in envs)
        for x, y in zip(a, b, strict=True):
            assert data_equivalence(x, y, exact=True)
    other = ClutterGraspEnv(config(cubes, obs_config))
    assert not data_equivalence(other.reset(seed=12)[0], resets[0][0])
    for env in (*envs, other):
        env.close()


def test_execute_then_observe_is_step_and_skip_attempt_then_observe_is_pass_attempt(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    """The runner executes without observing after a scene's last attempt: the trials must be the
    ones `step` gives, and the observation `observe()` then takes the one `step` returns."""
    obs_config = ObservationConfig(intrinsics=small_obs.intrinsics, noise="realsense", max_points=256)
    envs = [ClutterGraspEnv(config(cubes, obs_config)) for _ in range(2)]
    resets = [env.reset(seed=3, options={"scene": two_cubes(cubes).to_json()}) for env in envs]
    poses = {o["instance"]: o["pose"] for o in resets[0][1]["scene"]["objects"]}
    stepped = envs[0].step(top_down_action(poses["cube_a"]))
    reward, terminated, truncated, info = envs[1].execute(top_down_action(poses["cube_a"]))
    assert data_equivalence(stepped[1:], (reward, terminated, truncated, info), exact=True)
    assert "observe" not in envs[1].last_timings_s
    assert data_equivalence(stepped[0], envs[1].observe(), exact=True)
    assert envs[1].last_timings_s["observe/render"] > 0.0
    passed = envs[0].pass_attempt(GraspOutcome(Cause.NO_GRASP))
    assert data_equivalence(passed[1:], envs[1].skip_attempt(GraspOutcome(Cause.NO_GRASP)), exact=True)
    assert data_equivalence(passed[0], envs[1].observe(), exact=True)
    for env in envs:
        env.close()


def test_render_gives_an_rgb_frame(cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig) -> None:
    with IsolatedGraspEnv(config(cubes, small_obs), render_mode="rgb_array") as env:
        env.reset(seed=0)
        frame = env.render()
        assert frame is not None and frame.shape == (120, 160, 3) and frame.dtype == np.uint8
        assert frame.std() > 0
    with IsolatedGraspEnv(config(cubes, small_obs)) as env:
        env.reset(seed=0)
        assert env.render() is None


def test_floating_gripper_grasps_through_the_env(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    pytest.importorskip("harness.execution.floating")
    with IsolatedGraspEnv(config(cubes, small_obs, robot="floating")) as env:
        _, info = env.reset(seed=4)
        assert info["scene"]["robot"] == "floating"
        _, reward, *_, info = env.step(top_down_action(info["scene"]["objects"][0]["pose"]))
        assert (reward, info["cause"]) == (1.0, "success"), info["outcome"]


def test_isolated_env_allows_one_attempt_only(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    with pytest.raises(Exception, match="exactly one attempt"):
        IsolatedGraspEnv(config(cubes, small_obs, attempts_per_scene=3))
    with pytest.raises(Exception, match="distinct objects"):
        ClutterGraspEnv(config(cubes, small_obs), objects_per_scene=5)
    assert issubclass(IsolatedGraspEnv, GraspEnv) and issubclass(ClutterGraspEnv, GraspEnv)


def test_sim_unstable_attempt_restores_the_scene_and_spends_the_attempt(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig, monkeypatch: pytest.MonkeyPatch
) -> None:
    def blow_up(self: ArmExecutor, grasp: object, target: str | None) -> GraspOutcome:
        # What an unstable attempt leaves behind: objects flung far from where they were.
        self.data.qpos[:] += 10.0
        return GraspOutcome(Cause.SIM_UNSTABLE, target=target, detail="test: simulated blow-up")

    monkeypatch.setattr(ArmExecutor, "execute", blow_up)
    with ClutterGraspEnv(config(cubes, small_obs, attempts_per_scene=2)) as env:
        _, before = env.reset(seed=0, options={"scene": two_cubes(cubes).to_json()})
        poses = {o["instance"]: o["pose"] for o in before["scene"]["objects"]}
        _, reward, terminated, truncated, info = env.step(top_down_action(poses["cube_a"]))
        assert (reward, info["cause"], info["restored"], terminated, truncated) == (
            0.0, "sim_unstable", True, False, False
        )  # fmt: skip
        assert info["scene"] == before["scene"]  # the scene from before the attempt, not the debris
        model, data, _ = env.sim_state()
        for name, pose in poses.items():
            assert np.allclose(data.xpos[model.body(name).id], np.asarray(pose)[:3, 3], atol=1e-6)
        _, _, terminated, truncated, info = env.step(top_down_action(poses["cube_a"]))
        assert info["cause"] == "sim_unstable" and (terminated, truncated) == (False, True)  # budget spent
