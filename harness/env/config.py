"""The grasp environments' settings, and the object set they draw scenes from."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, get_args

from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import build_entries, set_entries
from harness.errors import ConfigError
from harness.execution.executor import ExecutionConfig
from harness.perception.observation import ObservationConfig
from harness.scene.clutter import PackedConfig, PileConfig
from harness.scene.spec import DEFAULT_CELL, Cell, SceneAsset
from harness.sim.options import SimOptions

EnvRobot = Literal["arm", "floating"]
ClutterKind = Literal["pile", "packed"]
ENV_ROBOTS: tuple[str, ...] = get_args(EnvRobot)
CLUTTER_KINDS: tuple[str, ...] = get_args(ClutterKind)


@dataclass(frozen=True)
class EnvConfig:
    """What an episode is made of.

    Attributes:
        object_set: the set scenes are drawn from (`harness.assets.library`; built through the
            asset cache on first use) unless `assets` is given.
        assets: explicit assets (any `SceneAsset`, e.g. ObjectAssets); names must be unique.
        set_seed: seed of the procedural sets.
        robot: "arm" (UR10e + 2F-85) or "floating" (a free 2F-85).
        observation: what the policy sees.
        attempts_per_scene: grasp attempts before the episode truncates; None is the env's own
            default (clutter: 10, isolated: 1, the only value isolated allows).
        clutter_kind: "pile" (dropped) or "packed" (standing upright), clutter only.
        objects_per_scene: distinct objects per clutter scene.
        max_scene_draws: placements tried (same objects, continuing the scene's stream) before a
            scene is given up (harness.env.scenes, for the runner and the envs alike).
        execution: the grasp sequence's timing and the success criteria.
        cell: table and workspace; the action's position bounds are its workspace.
        sim: physics settings for every model, settling included.
        pile, packed: the clutter generators' settings.
    """

    object_set: str = "realworld"
    assets: tuple[SceneAsset, ...] | None = None
    set_seed: int = 0
    robot: EnvRobot = "arm"
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    attempts_per_scene: int | None = None
    clutter_kind: ClutterKind = "pile"
    objects_per_scene: int = 5
    max_scene_draws: int = 5
    execution: ExecutionConfig = field(default_factory=ExecutionConfig)
    cell: Cell = DEFAULT_CELL
    sim: SimOptions = field(default_factory=SimOptions)
    pile: PileConfig = field(default_factory=PileConfig)
    packed: PackedConfig = field(default_factory=PackedConfig)

    def __post_init__(self) -> None:
        if self.assets is not None:
            object.__setattr__(self, "assets", tuple(self.assets))
            names = [a.name for a in self.assets]
            if not names or len(set(names)) != len(names):
                raise ConfigError(f"assets must be non-empty with unique names, got {names}")
        if self.robot not in ENV_ROBOTS:
            raise ConfigError(f"robot {self.robot!r} is not one of {ENV_ROBOTS}")
        if self.clutter_kind not in CLUTTER_KINDS:
            raise ConfigError(f"clutter_kind {self.clutter_kind!r} is not one of {CLUTTER_KINDS}")
        if self.attempts_per_scene is not None and self.attempts_per_scene < 1:
            raise ConfigError(f"attempts_per_scene {self.attempts_per_scene} must be >= 1 (or None)")
        if self.objects_per_scene < 1 or self.max_scene_draws < 1:
            raise ConfigError("objects_per_scene and max_scene_draws must be >= 1")


def load_assets(config: EnvConfig, limit: int | None = None, workers: int = 1) -> tuple[SceneAsset, ...]:
    """`config.assets`, else the built assets of `config.object_set` in set order (only the first
    `limit` entries are built when it is given).

    Entries that fail to build are left out (the library never lets one bad mesh stop a set);
    ConfigError if none builds. Objects missing from the cache build in up to `workers` processes
    at once (the run's parent passes one per core; workers and envs, which may be daemonic
    processes or Ray actors given one CPU, build one at a time).
    """
    if config.assets is not None:
        return config.assets[:limit]
    cache = AssetCache()
    entries = set_entries(config.object_set, cache, config.set_seed)[:limit]
    results = build_entries(entries, PipelineConfig(), cache, workers=workers)
    assets: list[SceneAsset] = [r.asset for r in results if r.asset is not None]
    if not assets:
        errors = "; ".join(r.error or "" for r in results[:3])
        raise ConfigError(f"no object of set {config.object_set!r} could be built: {errors}")
    return tuple(assets)


def check_assets(assets: Sequence[SceneAsset], needed: int, what: str) -> None:
    """ConfigError unless there are `needed` distinct assets, each with a stable pose."""
    if len(assets) < needed:
        raise ConfigError(
            f"{what} needs {needed} distinct objects but the set has {len(assets)}; "
            "lower objects_per_scene or use a larger set"
        )
    posed = [a.name for a in assets if not a.stable_poses]
    if posed:
        raise ConfigError(f"assets without stable poses: {posed}; rebuild them")
