"""eval-ap over a small datagen split: a row per scene, policy and protocol; random near zero."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from harness.ap.evaluate import evaluate_split, stored_observation, summarise
from harness.datagen.generate import scene_path
from harness.errors import ConfigError
from policies import observation as keys
from policies.registry import get_policy


def test_policies_get_both_protocols_per_scene_and_random_scores_near_zero(
    small_split: tuple[object, Path], tmp_path: Path
) -> None:
    out = tmp_path / "seen"
    shutil.copytree(small_split[1], out)
    rows = evaluate_split(out, [get_policy("antipodal"), get_policy("random")], seed=0)
    assert len(rows) == 2 * 2 * 2  # scenes x policies x protocols
    summary = summarise(rows)
    assert set(summary) == {"antipodal", "random"}
    assert summary["random"]["standard"]["AP"] < 5.0
    assert all(0.0 <= r.ap <= 1.0 for r in rows)
    with pytest.raises(ConfigError, match=r"no manifest\.json"):
        evaluate_split(tmp_path / "nothing", [get_policy("random")])
    # A split with a scene missing is refused, not averaged over fewer scenes.
    scene_path(out, 1).unlink()
    with pytest.raises(ConfigError, match=r"lacks 1 of its 2 scenes \(\[1\]\)"):
        evaluate_split(out, [get_policy("random")])


def test_a_stored_scene_gives_a_gt_mask_policy_its_points_instances() -> None:
    cloud = np.zeros((4, 3))
    scene = {"cloud_m": cloud, "normals": cloud, "instance": np.array([-1, 0, 0, 2], np.int16)}
    observation = stored_observation(scene, 0.7)
    np.testing.assert_array_equal(observation[keys.CLOUD_INSTANCE], [-1, 0, 0, 2])
    assert observation[keys.CLOUD_INSTANCE].dtype == np.int32
    del scene["instance"]
    assert keys.CLOUD_INSTANCE not in stored_observation(scene, 0.7)
