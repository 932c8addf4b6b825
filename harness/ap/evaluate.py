"""GraspNet AP of policies over an evaluation split made by `graspbench datagen`.

A policy sees each stored scene as the benchmark showed it (the fused cloud with normals, table top
height; no depth image is stored) and plans from a generator seeded by (seed, scene index). Its
grasps are judged against the scene's true meshes (`harness.ap.metrics`) under both protocols. The
result holds one row per scene, policy and protocol, and the means: AP, AP0.8, AP0.4.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from harness.ap.judge import GraspArrays
from harness.ap.metrics import PROTOCOLS, score_scene
from harness.assets.cache import AssetCache
from harness.datagen.split import split_assets, stored_scenes
from harness.errors import ConfigError
from harness.labels.scene_truth import scene_model_of
from harness.scene.spec import SceneSpec
from policies import observation as keys
from policies.base import Policy, reset_policy
from policies.grasp import Grasp


@dataclass(frozen=True)
class EvalRow:
    scene: int
    policy: str
    protocol: str
    ap: float
    ap_08: float
    ap_04: float
    judged: int
    collided: int
    plan_s: float

    def to_json(self) -> dict[str, Any]:
        return dict(vars(self))


def grasp_arrays(grasps: Sequence[Grasp]) -> GraspArrays:
    """A policy's grasps as `GraspArrays` (empty arrays for no grasp)."""
    if not grasps:
        return GraspArrays(np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros(0), np.zeros(0), np.zeros(0))
    return GraspArrays(
        np.stack([g.translation for g in grasps]),
        np.stack([g.rotation for g in grasps]),
        np.array([g.width_m for g in grasps]),
        np.array([g.depth_m for g in grasps]),
        np.array([g.score for g in grasps]),
    )


def stored_observation(scene: dict[str, np.ndarray], table_top_z: float) -> dict[str, np.ndarray]:
    """The policy's view of a stored scene: cloud, normals, mask and table height (float32), and
    where the scene stores them, the points' instances (the generator's labels from the true
    meshes, -1 for the table; what a GT-mask policy such as `pcr+csjo` reads)."""
    cloud = scene["cloud_m"].astype(np.float32)
    observation = {
        keys.CLOUD: cloud,
        keys.NORMALS: scene["normals"].astype(np.float32),
        keys.CLOUD_MASK: np.ones(len(cloud), np.bool_),
        keys.TABLE_TOP_Z: np.array([table_top_z], np.float32),
    }
    if "instance" in scene:
        observation[keys.CLOUD_INSTANCE] = scene["instance"].astype(np.int32)
    return observation


def evaluate_split(
    data: Path,
    policies: Sequence[Policy],
    seed: int = 0,
    cache: AssetCache | None = None,
    on_row: Callable[[EvalRow], None] | None = None,
) -> list[EvalRow]:
    """Rows of every scene x policy x protocol, in scene order (a split missing scenes is refused)."""
    files = stored_scenes(data)
    assets = split_assets(data, cache or AssetCache())
    rows: list[EvalRow] = []
    for path in files:
        index = int(path.stem.split("_")[1])
        with np.load(path) as npz:
            stored = {k: npz[k] for k in ("cloud_m", "normals", "scene_json")}
            if "instance" in npz:  # every generated scene has it; a GT-mask policy reads it
                stored["instance"] = npz["instance"]
        scene = SceneSpec.from_json(json.loads(str(stored["scene_json"])))
        missing = sorted({o.asset for o in scene.objects} - set(assets))
        if missing:
            raise ConfigError(f"{path.name} holds objects {missing} that are not in the split's set")
        model = scene_model_of(scene, assets)
        observation = stored_observation(stored, scene.cell.table_top_z_m)
        for policy in policies:
            reset_policy(policy)
            start = time.perf_counter()
            grasps = policy.plan(observation, np.random.default_rng([seed, index]))
            plan_s = time.perf_counter() - start
            arrays = grasp_arrays(grasps)
            for protocol in PROTOCOLS:
                result = score_scene(model, arrays, protocol)  # type: ignore[arg-type]
                row = EvalRow(index, policy.name, protocol, result.ap, result.ap_at(0.8), result.ap_at(0.4),
                              len(result.labels), result.collided, plan_s)  # fmt: skip
                rows.append(row)
                if on_row is not None:
                    on_row(row)
    return rows


def summarise(rows: Sequence[EvalRow]) -> dict[str, dict[str, dict[str, float]]]:
    """{policy: {protocol: {AP, AP0.8, AP0.4, scenes}}}, means over scenes, in percent."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for policy in dict.fromkeys(r.policy for r in rows):
        out[policy] = {}
        for protocol in PROTOCOLS:
            mine = [r for r in rows if r.policy == policy and r.protocol == protocol]
            out[policy][protocol] = {
                "AP": 100.0 * float(np.mean([r.ap for r in mine])),
                "AP0.8": 100.0 * float(np.mean([r.ap_08 for r in mine])),
                "AP0.4": 100.0 * float(np.mean([r.ap_04 for r in mine])),
                "scenes": float(len(mine)),
            }
    return out
