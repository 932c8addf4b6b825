"""eval-ap over a small datagen split: a row per scene, policy and protocol; random near zero."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from harness.ap.evaluate import evaluate_split, summarise
from harness.datagen.generate import scene_path
from harness.errors import ConfigError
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
