"""The harness's cost of a grasp attempt against raw `mj_step` for the same steps on the same model.

For each robot (the UR10e arm, the floating 2F-85) and scene size (1 object isolated, 5 and 10 in a
pile, drawn from `realworld`), `--scenes` scenes are reset and `antipodal` plans a grasp on the
fused cloud (what the default run observes). The attempt runs three times from copies of the same
state: once to record the controls of every physics step, once timed through the harness's executor
(its IK plan, the servoed phases, the per-step stability and contact checks, the success
predicate), and once as a bare loop that sets each step's recorded controls and calls `mj_step`
(the raw baseline: the same motion, the same contacts, nothing else; `replay_matches` says its
final state is the attempt's, bit for bit). The ratio of the two timings is the harness's cost per
step of physics (the target: at most 1.3); the plan (IK) time is also reported apart, since it is
not stepping.

Run:  python -m benchmarks.physics_overhead [--scenes 4] [--conditions TEXT]
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any
from unittest import mock

import mujoco
import numpy as np

from benchmarks.machine import machine_info
from harness.env.config import EnvConfig
from harness.env.grasp_env import ClutterGraspEnv, GraspEnv, IsolatedGraspEnv
from harness.execution.factory import make_executor
from harness.execution.ik import ArmIK
from harness.execution.phases import ExecutionConfig, GraspExecutor
from harness.perception.observation import ObservationConfig
from harness.scene.spec import SceneSpec
from policies.antipodal import AntipodalPolicy
from policies.grasp import Grasp

RESULTS = Path(__file__).parent / "results" / "physics_overhead.json"
ROBOTS = ("arm", "floating")
SIZES = (1, 5, 10)
TARGET_RATIO = 1.3


def _env(robot: str, objects: int) -> GraspEnv:
    observation = ObservationConfig(mode="fused")  # antipodal needs both sides of an object
    config = EnvConfig(robot=robot, objects_per_scene=objects, observation=observation)  # type: ignore[arg-type]
    return IsolatedGraspEnv(config) if objects == 1 else ClutterGraspEnv(config)


def _recorded_controls(
    model: mujoco.MjModel, start: mujoco.MjData, scene: SceneSpec, grasp: Grasp, config: ExecutionConfig,
    ik: Callable[[Any], ArmIK],
) -> list[np.ndarray]:  # fmt: skip
    """The controls (nu,) of every physics step of the attempt from `start` (on a copy of it),
    read by wrapping this one executor's step."""
    controls: list[np.ndarray] = []
    data = copy.copy(start)
    executor = make_executor(model, data, scene, config, ik=ik)
    assert isinstance(executor, GraspExecutor)  # both robots' executors step through it
    step = executor._step

    def recording_step() -> None:
        controls.append(data.ctrl.copy())
        step()

    with mock.patch.object(executor, "_step", recording_step):
        executor.execute(grasp, None)
    return controls


def measure(robot: str, objects: int, scenes: int) -> dict[str, Any]:
    """Per scene: attempt seconds, its plan seconds, physics steps, raw seconds, and the ratio."""
    env = _env(robot, objects)
    policy = AntipodalPolicy()
    iks: dict[Any, ArmIK] = {}

    def ik(arm: Any) -> ArmIK:
        return iks.setdefault(arm, ArmIK(arm))

    rows = []
    seed = 0
    while len(rows) < scenes and seed < 4 * scenes:
        obs, _ = env.reset(seed=seed)
        seed += 1
        grasps = policy.plan(obs, np.random.default_rng(seed))
        if not grasps:
            continue
        model, data, scene = env.sim_state()
        start = copy.copy(data)
        controls = _recorded_controls(model, start, scene, grasps[0], env.config.execution, ik)
        attempt = copy.copy(start)
        executor = make_executor(model, attempt, scene, env.config.execution, ik=ik)
        t0 = time.perf_counter()
        outcome = executor.execute(grasps[0], None)
        attempt_s = time.perf_counter() - t0
        steps = len(controls)
        raw = copy.copy(start)
        t0 = time.perf_counter()
        for ctrl in controls:
            raw.ctrl[:] = ctrl
            mujoco.mj_step(model, raw)
        raw_s = time.perf_counter() - t0
        matches = bool(np.array_equal(raw.qpos, attempt.qpos) and np.array_equal(raw.qvel, attempt.qvel))
        plan_s = outcome.timings_s.get("plan", 0.0)
        rows.append({
            "seed": seed - 1, "cause": outcome.cause.value, "steps": steps, "replay_matches": matches,
            "attempt_s": round(attempt_s, 4),
            "plan_s": round(plan_s, 4), "raw_s": round(raw_s, 4),
            "ratio": round(attempt_s / raw_s, 3) if raw_s > 0 else None,
            "ratio_without_plan": round((attempt_s - plan_s) / raw_s, 3) if raw_s > 0 else None,
        })  # fmt: skip
    env.close()
    stepped = [r for r in rows if r["steps"] > 0]
    total = [sum(r[key] for r in stepped) for key in ("attempt_s", "plan_s", "raw_s")]
    return {
        "scenes": rows,
        "ratio": round(total[0] / total[2], 3) if total[2] else None,
        "ratio_without_plan": round((total[0] - total[1]) / total[2], 3) if total[2] else None,
        "median_ratio": statistics.median(r["ratio"] for r in stepped) if stepped else None,
        "raw_ms_per_step": round(1000 * total[2] / max(1, sum(r["steps"] for r in stepped)), 4),
    }


def main() -> None:
    formatter = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=formatter)
    parser.add_argument("--scenes", type=int, default=4, help="scenes per robot and size")
    parser.add_argument("--conditions", default="not stated", help="what else ran on the machine")
    args = parser.parse_args()
    results: dict[str, Any] = {}
    for robot in ROBOTS:
        for objects in SIZES:
            row = measure(robot, objects, args.scenes)
            results[f"{robot}/{objects}"] = row
            print(
                robot, objects, "ratio", row["ratio"], "without plan", row["ratio_without_plan"], flush=True
            )
    out = {"machine": machine_info(("mujoco", "numpy")), "conditions": args.conditions,
           "target_ratio": TARGET_RATIO, "results": results}  # fmt: skip
    RESULTS.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
