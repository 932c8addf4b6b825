"""eval-ap over a small datagen split: a row per scene, policy and protocol; random near zero."""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.ap.evaluate import evaluate_split, summarise
from harness.datagen.generate import DatagenConfig, scene_path
from harness.datagen.plan import SplitPlan
from harness.datagen.split import run_split
from harness.errors import ConfigError
from harness.labels.object_labels import LabelConfig
from harness.perception.observation import ObservationConfig
from policies.registry import get_policy

CONFIG = DatagenConfig(
    plan=SplitPlan(split="seen", scenes=2, seed=11, isolated_share=0.0, max_objects=3),
    object_set="realworld",
    observation=ObservationConfig(mode="fused", n_views=3, max_points=4000),
    labels=LabelConfig(n_points=8),
    objects_limit=3,
)


def test_policies_get_both_protocols_per_scene_and_random_scores_near_zero(tmp_path: Path) -> None:
    out = tmp_path / "seen"
    assert not run_split(CONFIG, out, workers=1).failed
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
