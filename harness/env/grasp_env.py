"""Gymnasium environments: one grasp per step, in isolated or cluttered scenes.

An env is thin glue over the pipeline: a scene generator (harness.scene) draws a SceneSpec from
`self.np_random`, it is compiled with the observation camera (harness.perception.observation),
a step decodes the action into a Grasp and runs it with the executor (harness.execution), and in
clutter the aftermath becomes the next scene (harness.scene.removal). Everything random comes from
`np_random` (the scene, then a child Generator for depth noise and cloud sampling), so the same
seed and actions give identical observations, rewards and infos; wall-clock timings are therefore
kept out of `info` (in `last_timings_s` instead).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.error import ResetNeeded

from harness.env.action import TargetFinder, action_space, decode_action
from harness.env.config import EnvConfig, check_assets, load_assets
from harness.env.scenes import build_scene, draw_scene
from harness.errors import ConfigError
from harness.execution.factory import Executor, make_executor
from harness.execution.ik import ArmIK
from harness.execution.outcome import Cause, GraspOutcome
from harness.perception.observation import Observer, observation_space, prepare_spec
from harness.protocols.stop_rules import NOTHING_EXECUTED
from harness.protocols.task import SceneTask, draw_objects
from harness.scene.build import build_mjspec, set_scene_state
from harness.scene.removal import resettle
from harness.scene.spec import SceneError, SceneSpec
from harness.sim.robot import ArmConfig
from policies.gripper import ROBOTIQ_2F85

Observation = dict[str, Any]  # str -> np.ndarray, as spaces.Dict types it
Transition = tuple[float, bool, bool, dict[str, Any]]  # step's (reward, terminated, truncated, info)
UNTOUCHED = NOTHING_EXECUTED | {Cause.INVALID_ACTION}
"""Attempt causes in which the robot never moved, so the scene needs no resettling."""
_SEED_BOUND = 2**63


class GraspEnv(gym.Env[Observation, np.ndarray]):
    """Base of the grasp envs; `import harness.env` registers them as graspbench/*-v0.

    Observation: `harness.perception.observation.Observer.observe`'s dict (see
    `observation_space`); segmentation ids are fixed per episode: `info["segmentation_ids"]`.
    Action: one grasp, (11,) float32 (`harness.env.action`). Reward: 1.0 on success, else 0.0.
    info: scene (SceneSpec.to_json()), instances (names now in the scene), segmentation_ids;
    after a step also outcome (GraspOutcome.to_json() without timings), cause, attempt.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012 (gym.Env declares it so)
    default_attempts: ClassVar[int] = 1

    def __init__(self, config: EnvConfig | None = None, render_mode: str | None = None, **overrides: Any):
        """`overrides` replace fields of `config` (so `gym.make(id, robot="floating")` works)."""
        self.config = replace(config or EnvConfig(), **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.assets = load_assets(self.config)
        self.assets_by_name = {a.name: a for a in self.assets}
        self.attempts_per_scene = self.config.attempts_per_scene or self.default_attempts
        self.observation_space = observation_space(self.config.observation, self.max_instances)
        self._action_box = action_space(self.config.cell)
        self.action_space = self._action_box
        self.last_timings_s: dict[str, float] = {}
        self._targets = TargetFinder(self.assets_by_name, ROBOTIQ_2F85)
        self._ik: tuple[ArmConfig, ArmIK] | None = None
        self._step_observer: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None
        self._phase_observer: Callable[[str, mujoco.MjData], None] | None = None
        self._scene: SceneSpec | None = None
        self._model: mujoco.MjModel | None = None
        self._data: mujoco.MjData | None = None
        self._executor: Executor | None = None
        self._observer: Observer | None = None
        self._obs_rng = np.random.default_rng(0)
        self._ids: dict[str, int] = {}
        self._attempts = 0
        self._done = True

    @property
    def max_instances(self) -> int:
        """Most objects a scene holds (segmentation ids lie below it)."""
        return 1

    @property
    def scene(self) -> SceneSpec:
        if self._scene is None:
            raise ResetNeeded("call reset() first")
        return self._scene

    def _draw_scene(self, rng: np.random.Generator, seed: int | None) -> SceneSpec:
        raise NotImplementedError

    def _after_attempt(self, outcome: GraspOutcome) -> tuple[bool, bool, dict[str, Any]]:
        """(terminated, truncated, extra info) once an attempt ended; may load the next scene."""
        raise NotImplementedError

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """A new scene. `options={"task": SceneTask or its JSON}` builds a protocol's scene exactly as
        the runner does; `options={"scene": SceneSpec or its JSON}` replays a given scene."""
        super().reset(seed=seed)
        start = time.perf_counter()
        self._obs_rng = np.random.default_rng(int(self.np_random.integers(_SEED_BOUND)))
        opts = options or {}
        given, task = opts.get("scene"), opts.get("task")
        if given is not None:
            scene = given if isinstance(given, SceneSpec) else SceneSpec.from_json(given)
        elif task is not None:
            task = task if isinstance(task, SceneTask) else SceneTask.from_json(task)
            scene = build_scene(task, self.assets_by_name, self.config)
        else:
            scene = self._draw_scene(self.np_random, seed)
        if len(scene.objects) > self.max_instances:
            raise ConfigError(f"the scene holds more than {self.max_instances} objects")
        drawn = time.perf_counter()
        self._ids = {o.instance: i for i, o in enumerate(scene.objects)}
        self._load(scene)
        loaded = time.perf_counter()
        self._attempts, self._done = 0, False
        obs = self._observe()
        self.last_timings_s = {
            "scene": drawn - start,
            "compile": loaded - drawn,
            "observe": time.perf_counter() - loaded,
            **self._observe_timings(),
        }
        return obs, self._info()

    def step(self, action: np.ndarray) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        """One grasp attempt; an action that encodes no grasp is the attempt `invalid_action`
        (it spends the attempt, never raises)."""
        reward, terminated, truncated, info = self.execute(action)
        return self.observe(), reward, terminated, truncated, info

    def execute(self, action: np.ndarray) -> Transition:
        """`step` without its observation, which `observe()` then takes: the runner leaves out the
        observation after a scene's last attempt, which nothing reads (the same trials: it is the
        last draw of the scene's observation stream)."""
        self._check_running()
        assert self._model is not None and self._data is not None and self._executor is not None
        start = time.perf_counter()
        grasp = decode_action(action, self._action_box)
        if isinstance(grasp, str):
            outcome = GraspOutcome(Cause.INVALID_ACTION, detail=grasp)
        else:
            target = self._targets.nearest(self._model, self._data, self.scene, grasp)
            outcome = self._executor.execute(grasp, target)
        return self._finish_attempt(outcome, start)

    def encodes_grasp(self, action: np.ndarray) -> bool:
        """Whether `step(action)` would execute a grasp rather than end as `invalid_action`."""
        return not isinstance(decode_action(action, self._action_box), str)

    def pass_attempt(self, outcome: GraspOutcome) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        """An attempt in which nothing reached the robot (`outcome.cause` is no_grasp or
        policy_error): it spends one attempt of the budget, the scene is unchanged, and the next
        observation is a new one (new camera noise), as a real cell would capture again."""
        reward, terminated, truncated, info = self.skip_attempt(outcome)
        return self.observe(), reward, terminated, truncated, info

    def skip_attempt(self, outcome: GraspOutcome) -> Transition:
        """`pass_attempt` without its observation (see `execute`)."""
        self._check_running()
        if outcome.cause not in NOTHING_EXECUTED:
            raise ConfigError(
                f"pass_attempt and skip_attempt take a {sorted(c.value for c in NOTHING_EXECUTED)} "
                f"outcome, got {outcome.cause.value!r}; execute grasps with step() or execute()"
            )
        return self._finish_attempt(outcome, time.perf_counter())

    def observe(self) -> Observation:
        """The scene as it is now, observed anew (new camera noise): what `step` returns."""
        if self._observer is None or self._data is None:
            raise ResetNeeded("call reset() before observe()")
        start = time.perf_counter()
        obs = self._observe()
        self.last_timings_s.update({"observe": time.perf_counter() - start, **self._observe_timings()})
        return obs

    def _check_running(self) -> None:
        if self._done:
            raise ResetNeeded("the episode ended; call reset()")

    def _finish_attempt(self, outcome: GraspOutcome, start: float) -> Transition:
        executed = time.perf_counter()
        self._attempts += 1
        terminated, truncated, extra = self._after_attempt(outcome)
        self._done = terminated or truncated
        self.last_timings_s = {
            "execute": executed - start,
            "next_scene": time.perf_counter() - executed,
            **{f"outcome/{k}": v for k, v in outcome.timings_s.items()},
        }
        info = self._info()
        info.update(
            outcome={**outcome.to_json(), "timings_s": {}},
            cause=outcome.cause.value,
            attempt=self._attempts,
            **extra,
        )
        return 1.0 if outcome.success else 0.0, terminated, truncated, info

    def render(self) -> np.ndarray | None:  # pyright: ignore[reportIncompatibleMethodOverride]
        """The observation camera in colour, (H, W, 3) uint8, for render_mode "rgb_array"."""
        if self.render_mode is None:
            return None
        return self.camera_rgb()

    def camera_rgb(self) -> np.ndarray:
        """The observation camera in colour now, (H, W, 3) uint8, whatever the render mode."""
        if self._observer is None or self._data is None:
            raise ResetNeeded("call reset() before render()")
        return self._observer.render_rgb(self._data)

    def set_step_observer(
        self,
        observer: Callable[[mujoco.MjModel, mujoco.MjData], None] | None,
        phase_observer: Callable[[str, mujoco.MjData], None] | None = None,
    ) -> None:
        """Have every grasp call `observer(model, data)` as it simulates and `phase_observer(name,
        data)` as each of its phases begins (for recordings); None: nothing."""
        self._step_observer, self._phase_observer = observer, phase_observer
        if self._executor is not None:
            self._attach_observers(self._executor)

    def _attach_observers(self, executor: Executor) -> None:
        if hasattr(executor, "step_observer"):
            executor.step_observer = self._step_observer  # type: ignore[attr-defined]
        if hasattr(executor, "phase_observer"):
            executor.phase_observer = self._phase_observer  # type: ignore[attr-defined]

    def sim_state(self) -> tuple[mujoco.MjModel, mujoco.MjData, SceneSpec]:
        """The current compiled scene (read-only use: recordings, debugging)."""
        if self._model is None or self._data is None:
            raise ResetNeeded("call reset() first")
        return self._model, self._data, self.scene

    def close(self) -> None:
        if self._observer is not None:
            self._observer.close()
            self._observer = None
        super().close()

    def _load(self, scene: SceneSpec) -> None:
        """Compile `scene` with the observation camera, at rest with the robot at home."""
        cfg = self.config
        spec = build_mjspec(scene, self.assets_by_name, cfg.sim)
        prepare_spec(spec, cfg.observation, scene.cell)
        model = spec.compile()
        data = mujoco.MjData(model)
        set_scene_state(model, data, scene)
        instances = {o.instance: model.body(o.instance).id for o in scene.objects}
        executor = make_executor(model, data, scene, cfg.execution, ik=self._arm_ik)
        if self._observer is not None:
            self._observer.close()
        self._observer = Observer(model, cfg.observation, {n: self._ids[n] for n in instances}, scene.cell)
        self._attach_observers(executor)
        self._scene, self._model, self._data, self._executor = scene, model, data, executor

    def _arm_ik(self, arm: ArmConfig) -> ArmIK:
        """IK for this arm placement, built once (0.6 s) and reused across scenes."""
        if self._ik is None or self._ik[0] != arm:
            self._ik = (arm, ArmIK(arm))
        return self._ik[1]

    def _observe(self) -> Observation:
        assert self._observer is not None and self._data is not None
        return self._observer.observe(self._data, self._obs_rng)

    def _observe_timings(self) -> dict[str, float]:
        assert self._observer is not None
        return {f"observe/{k}": v for k, v in self._observer.last_timings_s.items()}

    def _info(self) -> dict[str, Any]:
        scene = self.scene
        return {
            "scene": scene.to_json(),
            "instances": [o.instance for o in scene.objects],
            "segmentation_ids": {o.instance: self._ids[o.instance] for o in scene.objects},
        }


class IsolatedGraspEnv(GraspEnv):
    """One object in one of its stable poses (drawn by the poses' probabilities); one attempt.

    Register with `import harness.env`; `gym.make("graspbench/IsolatedGrasp-v0", config=...)`.
    The episode terminates after its single attempt, whatever the outcome.
    """

    def __init__(self, config: EnvConfig | None = None, render_mode: str | None = None, **overrides: Any):
        super().__init__(config, render_mode, **overrides)
        if self.config.attempts_per_scene not in (None, 1):
            raise ConfigError("IsolatedGraspEnv makes exactly one attempt per scene; attempts_per_scene 1")
        check_assets(self.assets, 1, "an isolated scene")

    def _draw_scene(self, rng: np.random.Generator, seed: int | None) -> SceneSpec:
        """An object, and one of its stable poses by the poses' probabilities, then the placement
        through harness.env.scenes (a protocol's exact scene: `reset(options={"task": task})`)."""
        asset = self.assets[int(rng.integers(len(self.assets)))]
        weights = np.array([max(p.probability, 0.0) for p in asset.stable_poses])
        weights = weights / weights.sum() if weights.sum() > 0 else None
        pose = int(rng.choice(len(asset.stable_poses), p=weights))
        scene_seed = int(rng.integers(_SEED_BOUND)) if seed is None else seed
        return draw_scene("isolated", [asset], pose, scene_seed, self.config)

    def _after_attempt(self, outcome: GraspOutcome) -> tuple[bool, bool, dict[str, Any]]:
        return True, False, {}


class ClutterGraspEnv(GraspEnv):
    """Clutter removal: `objects_per_scene` distinct objects in a pile or packed; 10 attempts.

    Register with `import harness.env`; `gym.make("graspbench/ClutterGrasp-v0", config=...)`.
    After a success the held object is removed; after any executed attempt the remaining objects
    settle from where the attempt left them (the robot back at home), and those that left the
    workspace are dropped (info["fell_off"]). Terminates when the scene is empty, truncates when
    the attempt budget is spent. A `sim_unstable` attempt restores the scene from before it.
    """

    default_attempts: ClassVar[int] = 10

    def __init__(self, config: EnvConfig | None = None, render_mode: str | None = None, **overrides: Any):
        super().__init__(config, render_mode, **overrides)
        check_assets(self.assets, self.config.objects_per_scene, "a clutter scene")

    @property
    def max_instances(self) -> int:
        return self.config.objects_per_scene

    def _draw_scene(self, rng: np.random.Generator, seed: int | None) -> SceneSpec:
        """The protocols' clutter scene for this seed: the same objects (`draw_objects`) placed the
        same way (harness.env.scenes), so `reset(seed=task.seed)` reproduces a protocol's scene."""
        scene_seed = int(rng.integers(_SEED_BOUND)) if seed is None else seed
        names = draw_objects([a.name for a in self.assets], scene_seed, self.config.objects_per_scene)
        chosen = [self.assets_by_name[name] for name in names]
        return draw_scene(self.config.clutter_kind, chosen, 0, scene_seed, self.config)

    def _after_attempt(self, outcome: GraspOutcome) -> tuple[bool, bool, dict[str, Any]]:
        before = self.scene
        report: dict[str, Any] = {"removed": None, "fell_off": [], "at_rest": True, "restored": False}
        if outcome.cause is Cause.SIM_UNSTABLE:
            report["restored"] = True
            self._load(before)
        elif outcome.cause not in UNTOUCHED:  # nothing was executed: the scene is as it was
            model, data = self._model, self._data
            assert model is not None and data is not None
            remove = outcome.held if outcome.success else None
            try:
                result = resettle(
                    before, model, data, self.assets_by_name, remove=remove, options=self.config.sim
                )
                report.update(result.to_json())
                self._load(result.scene)
            except SceneError:  # the aftermath diverged: continue from the scene before the attempt
                report.update(removed=remove, restored=True)
                kept = tuple(o for o in before.objects if o.instance != remove)
                self._load(replace(before, objects=kept))
        terminated = not self.scene.objects
        truncated = not terminated and self._attempts >= self.attempts_per_scene
        return terminated, truncated, report
