"""Scene truth from real built assets (two of the first seven `realworld` objects, which CI builds)."""

from __future__ import annotations

import pytest

from harness.ap.judge import GraspArrays
from harness.ap.metrics import score_scene
from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import build_entries, set_entries
from harness.errors import ConfigError
from harness.labels.object_labels import LabelConfig
from harness.labels.scene_truth import scene_truth
from harness.scene.spec import PlacedObject, SceneSpec

# Few points keep the label build of real assets to seconds.
CONFIG = LabelConfig(n_points=24)


def test_truth_of_two_real_objects_scores_its_own_labels() -> None:
    cache = AssetCache()
    entries = [e for e in set_entries("realworld", cache) if e.name in ("novel/blob_002", "novel/necked_003")]
    assets = {r.asset.name: r.asset for r in build_entries(entries, PipelineConfig(), cache) if r.asset}
    assert len(assets) == 2
    objects = []
    for k, (name, x) in enumerate(zip(sorted(assets), (-0.1, 0.1), strict=True)):
        pose = assets[name].stable_poses[0].transform()
        pose[0, 3] += x
        objects.append(PlacedObject.from_transform(f"o{k}", name, pose))
    truth = scene_truth(SceneSpec(objects=tuple(objects)), assets, cache, CONFIG)
    assert len(truth.labels.grasps) == 2 and truth.model.points.shape[1] == 3
    # The necked bottle (novel/necked_003, sorted second) has many valid labels.
    g, free = truth.labels.grasps[1], ~truth.labels.blocked[1]
    assert free.sum() > 50 and truth.labels.blocked[1].any()
    grasps = GraspArrays(g.translation[free], g.rotation[free], g.width_m[free], g.depth_m[free], -g.mu[free])
    result = score_scene(truth.model, grasps, "balanced")
    assert result.ap > 0.3  # the object's own unblocked labels, judged by the other gripper model
    with pytest.raises(ConfigError, match="not given"):
        scene_truth(SceneSpec(objects=tuple(objects)), {}, cache, CONFIG)
