"""One job of a run: one policy on one scene task, every attempt, as TrialRecords.

Jobs run in worker processes. Everything random in a job flows from the task's seed (the scene's
placement, the observation noise, the policy's draws), so a job gives the same records in any
worker, in any order, before or after a crash.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from harness.env.config import EnvConfig
from harness.env.grasp_env import ClutterGraspEnv, GraspEnv, IsolatedGraspEnv
from harness.env.scenes import build_scene
from harness.execution.outcome import Cause, GraspOutcome
from harness.protocols.stop_rules import stop_rule
from harness.protocols.task import SceneTask
from harness.scene.spec import SceneAsset, SceneSpec
from harness.store import EXECUTED_RANK, TARGET_HULL_INFLATION, TrialRecord
from policies.base import Policy, reset_policy
from policies.grasp import Grasp
from policies.gripper import ROBOTIQ_2F85
from policies.stages import plan_stages

if TYPE_CHECKING:
    import mujoco

    from harness.viz.recording import SceneRecorder
    from harness.viz.robot_meshes import BodyMesh


@dataclass(frozen=True)
class JobSettings:
    """What every job of a run shares (picklable: it travels to the workers)."""

    run_id: str
    policy: str
    object_set: str
    env: EnvConfig = field(default_factory=EnvConfig)
    record_dir: Path | None = None
    """Write one rerun recording per scene under this folder (None: no recordings)."""


RETRY_ON_RESUME = "retry_on_resume"
"""Record `extra` key: the scene ended in a fault of this machine, not of the scene (a worker
that died), so `--resume` runs it again."""


def trial_record(
    settings: JobSettings,
    task: SceneTask,
    attempt: int,
    grasp: Grasp | None,
    outcome: GraspOutcome,
    started: float,
    wall: dict[str, float],
    *,
    scene_done: bool,
    extra: Mapping[str, object] | None = None,
) -> TrialRecord:
    """The record of one attempt of `task` (the one place a TrialRecord is assembled)."""
    return TrialRecord(
        run_id=settings.run_id, protocol=task.protocol, policy=settings.policy,
        object_set=settings.object_set, scene_id=task.scene_id, scene_index=task.index,
        attempt=attempt, seed=task.seed, target=outcome.target, grasp=TrialRecord.grasp_array(grasp),
        outcome=outcome, objects_presented=len(task.objects), started_at_s=started, wall_times_s=wall,
        extra={"scene_done": scene_done, "stop_rule": task.stop_rule, **(extra or {})},
    )  # fmt: skip


def worker_died_record(
    settings: JobSettings, task: SceneTask, exitcode: int | None, detail: str | None = None
) -> TrialRecord:
    """The scene's one record when the worker running it died: a harness error, retried on resume."""
    why = detail if detail is not None else f"worker died (exit code {exitcode})"
    outcome = GraspOutcome(Cause.HARNESS_ERROR, detail=why)
    return trial_record(
        settings, task, 0, None, outcome, time.time(), {}, scene_done=True, extra={RETRY_ON_RESUME: True}
    )


def inflated_hulls(assets: Sequence[SceneAsset]) -> dict[str, float]:
    """Asset name -> hull inflation, for the assets whose build flagged unfaithful hulls."""
    flags: dict[str, float] = {}
    for asset in assets:
        report = getattr(asset, "report", None)
        if report is not None and not getattr(report, "hulls_faithful", True):
            flags[asset.name] = round(float(report.hull_inflation), 3)
    return flags


class JobRunner:
    """Holds a worker's envs and policy across jobs (building them costs seconds)."""

    def __init__(self, settings: JobSettings, policy: Policy, assets: Sequence[SceneAsset]) -> None:
        self.settings = settings
        self.policy = policy
        self.assets = {a.name: a for a in assets}
        self._inflated = inflated_hulls(assets)
        self._envs: dict[str, GraspEnv] = {}
        self._meshes: dict[tuple[str, ...], tuple[BodyMesh, ...]] = {}

    def _robot_meshes(self, model: mujoco.MjModel) -> tuple[BodyMesh, ...]:
        """The robot's decimated visual meshes for recordings, made once per robot in this worker."""
        from harness.viz.robot_meshes import body_meshes, robot_bodies  # noqa: PLC0415

        key = tuple(model.body(b).name for b in robot_bodies(model))
        if key not in self._meshes:
            self._meshes[key] = tuple(body_meshes(model))
        return self._meshes[key]

    def _env(self, task: SceneTask) -> GraspEnv:
        key = "isolated" if task.kind == "isolated" else f"clutter/{task.max_attempts}"
        if key not in self._envs:
            cfg = replace(self.settings.env, assets=tuple(self.assets.values()))
            if task.kind == "isolated":
                self._envs[key] = IsolatedGraspEnv(cfg)
            else:
                self._envs[key] = ClutterGraspEnv(replace(cfg, attempts_per_scene=task.max_attempts))
        return self._envs[key]

    def run(self, task: SceneTask) -> list[TrialRecord]:
        """Every attempt of `task`, in order; the last record carries extra["scene_done"] = True.

        A failure of the harness itself (the scene cannot be built, the simulation code raises)
        becomes one `harness_error` record with the message, so the run goes on.
        """
        try:
            return self._run(task)
        except Exception as exc:  # one broken scene must not end a run of hundreds
            outcome = GraspOutcome(Cause.HARNESS_ERROR, detail=f"{type(exc).__name__}: {exc}")
            return [trial_record(self.settings, task, 0, None, outcome, time.time(), {}, scene_done=True)]

    def _run(self, task: SceneTask) -> list[TrialRecord]:
        env = self._env(task)
        scene = build_scene(task, self.assets, self.settings.env)
        recorder = None
        if self.settings.record_dir is not None:
            path = (
                self.settings.record_dir
                / self.settings.run_id.replace(":", "_")
                / f"{task.scene_id.replace('/', '_')}.rrd"
            )
            from harness.viz.recording import SceneRecorder  # noqa: PLC0415  (rerun only when recording)

            recorder = SceneRecorder(
                path,
                f"{self.settings.run_id}/{task.scene_id}",
                ROBOTIQ_2F85,
                self._robot_meshes,
                self.settings.env.execution.pregrasp_distance_m,
            )
        env.set_step_observer(recorder.on_step if recorder else None, recorder.on_phase if recorder else None)
        try:
            return self._attempts(task, env, scene, recorder)
        finally:
            env.set_step_observer(None)
            if recorder is not None:
                recorder.close()

    def _attempts(
        self, task: SceneTask, env: GraspEnv, scene: SceneSpec, recorder: SceneRecorder | None
    ) -> list[TrialRecord]:
        obs, _ = env.reset(seed=task.seed, options={"scene": scene})
        setup = {f"reset/{k}": v for k, v in env.last_timings_s.items()}  # told with attempt 0
        if recorder is not None:
            recorder.log_scene(*env.sim_state(), self.assets)
        rng = np.random.default_rng([task.seed, 1])
        rule = stop_rule(task.stop_rule)
        reset_policy(self.policy)
        records: list[TrialRecord] = []
        failures = 0
        for attempt in range(task.max_attempts):
            started = time.time()
            t0 = time.perf_counter()
            grasp, problem, candidates = self._plan(obs, rng)
            planned = time.perf_counter()
            grasp, rank = executable(grasp, candidates, env)
            if recorder is not None:
                recorder.start_attempt(attempt, obs, candidates, env.camera_rgb())
                if problem is None:
                    recorder.log_stages(plan_stages(self.policy))
                if grasp is not None:
                    recorder.log_executed(grasp)
            if grasp is None:
                outcome = GraspOutcome(
                    Cause.POLICY_ERROR if problem else Cause.NO_GRASP, detail=problem or ""
                )
                if rule.no_grasp_ends_scene or attempt + 1 == task.max_attempts:
                    terminated, truncated, stages = True, False, {}  # the scene ends here
                else:  # a failed operation: the budget goes on
                    _, terminated, truncated, _ = env.skip_attempt(outcome)
                    stages = env.last_timings_s
            else:
                _, terminated, truncated, info = env.execute(grasp.as_vector())
                outcome = GraspOutcome.from_json(info["outcome"])
                stages = env.last_timings_s
            failures = 0 if outcome.success else failures + 1
            stop = terminated or truncated or rule.scene_over(outcome.cause, failures)
            if not stop:  # the next attempt plans on a new observation; after the last, none is read
                obs = env.observe()  # adds its timings to `stages`
            if recorder is not None:
                recorder.log_outcome(attempt, outcome)
                if grasp is not None and not (terminated or truncated):
                    recorder.log_scene(*env.sim_state(), self.assets)
            wall = {"policy": planned - t0, **setup, **stages, "total": time.perf_counter() - t0}
            setup = {}
            flag = self._inflated.get(outcome.target or "")
            extra: dict[str, object] = {} if flag is None else {TARGET_HULL_INFLATION: flag}
            if rank:
                extra[EXECUTED_RANK] = rank
            records.append(
                trial_record(
                    self.settings, task, attempt, grasp, outcome, started, wall, scene_done=stop, extra=extra
                )
            )
            if stop:
                break
        return records

    def _plan(
        self, obs: Mapping[str, np.ndarray], rng: np.random.Generator
    ) -> tuple[Grasp | None, str | None, list[Grasp]]:
        """(best grasp, None, candidates), or (None, why, []) if it raised or returned garbage."""
        try:
            grasps = list(self.policy.plan(obs, rng))
        except Exception as exc:  # a policy bug is a recorded trial outcome, not a crashed run
            return None, f"policy raised {type(exc).__name__}: {exc}", []
        if not grasps:
            return None, None, []
        best = grasps[0]
        if not isinstance(best, Grasp):
            return None, f"policy returned {type(best).__name__}, not a Grasp", []
        values = [*best.translation, *best.rotation.ravel(), best.width_m, best.depth_m, best.score]
        if not all(math.isfinite(float(v)) for v in values):
            return None, "policy returned a grasp with NaN or infinite values", []
        return best, None, [g for g in grasps if isinstance(g, Grasp)]

    def close(self) -> None:
        for env in self._envs.values():
            env.close()


def executable(best: Grasp | None, candidates: Sequence[Grasp], env: GraspEnv) -> tuple[Grasp | None, int]:
    """(grasp, its rank) of the first of the policy's ranked grasps the cell can execute: inside
    the action space (the workspace box, the stroke, the depth range). A policy that knows nothing
    of the workspace, as a learned detector, would otherwise propose the same unreachable grasp
    attempt after attempt; a real cell filters its candidates the same way. With none inside, the
    best is sent as it is (rank 0) and ends as `invalid_action`."""
    if best is None or env.encodes_grasp(best.as_vector()):
        return best, 0
    rank = next((i for i, g in enumerate(candidates) if env.encodes_grasp(g.as_vector())), None)
    return (best, 0) if rank is None else (candidates[rank], rank)
