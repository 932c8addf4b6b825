"""The one path from a scene's recipe (kind, objects, pose index, seed) to its SceneSpec.

The runner builds every protocol scene here and the Gymnasium envs draw theirs here, so
`env.reset(seed=task.seed)` on a clutter env, or `env.reset(options={"task": task})` on either env,
gives exactly the scene (and, from the same seed, the observations) the benchmark runs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from harness.env.config import EnvConfig
from harness.errors import ConfigError
from harness.protocols.task import SCENE_KINDS, SceneKind, SceneTask
from harness.scene.clutter import packed_scene, pile_scene
from harness.scene.isolated import isolated_scene
from harness.scene.spec import SceneAsset, SceneError, SceneSpec


def build_scene(task: SceneTask, assets: Mapping[str, SceneAsset], env: EnvConfig) -> SceneSpec:
    """The task's scene, drawn from the task's own seed (deterministic, retries included)."""
    missing = [name for name in task.objects if name not in assets]
    if missing:
        raise ConfigError(f"{task.scene_id}: objects {missing} are not in the env's set")
    return draw_scene(task.kind, [assets[name] for name in task.objects], task.pose_index, task.seed, env)


def draw_scene(
    kind: SceneKind, objects: Sequence[SceneAsset], pose_index: int, seed: int, env: EnvConfig
) -> SceneSpec:
    """A scene of `kind` holding `objects`, placed from `np.random.default_rng(seed)`.

    Isolated scenes rest `objects[0]` in stable pose `pose_index` (modulo its pose count). A
    placement that fails (a pile that does not settle in the workspace) is redrawn from the same
    stream, up to `env.max_scene_draws` times; then SceneError (naming the last draw's culprit).
    """
    if kind not in SCENE_KINDS:
        raise ConfigError(f"unknown scene kind {kind!r}; valid: {', '.join(SCENE_KINDS)}")
    rng = np.random.default_rng(seed)
    errors: list[SceneError] = []
    for _ in range(env.max_scene_draws):
        try:
            return _place(kind, objects, pose_index, seed, env, rng)
        except SceneError as exc:
            errors.append(exc)
    raise SceneError(
        f"no {kind} scene (seed {seed}) in {env.max_scene_draws} draws: {errors[-1]}",
        culprit=errors[-1].culprit,
    )


def _place(
    kind: SceneKind,
    objects: Sequence[SceneAsset],
    pose_index: int,
    seed: int,
    env: EnvConfig,
    rng: np.random.Generator,
) -> SceneSpec:
    if kind == "isolated":
        asset = objects[0]
        pose = pose_index % len(asset.stable_poses)
        return isolated_scene(asset, pose, rng, cell=env.cell, robot=env.robot, seed=seed)
    if kind == "pile":
        return pile_scene(
            list(objects), rng, cell=env.cell, robot=env.robot, seed=seed, options=env.sim, config=env.pile
        )
    return packed_scene(
        list(objects), rng, cell=env.cell, robot=env.robot, seed=seed, options=env.sim, config=env.packed
    )
