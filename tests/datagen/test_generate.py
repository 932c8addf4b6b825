"""Datagen on a reduced split (`small_split`): scenes stored whole, labelled, deterministic, resumable."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from harness.assets.sdf import SdfGrid
from harness.datagen.generate import DatagenConfig, scene_path
from harness.datagen.plan import SplitPlan
from harness.datagen.samples import TrainingScenes
from harness.datagen.split import MANIFEST, run_split
from harness.errors import ConfigError


def _load(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as npz:
        return {k: npz[k] for k in npz.files}


def test_a_split_is_stored_labelled_and_resumes_with_identical_scenes(
    small_split: tuple[DatagenConfig, Path], tmp_path: Path
) -> None:
    config, made = small_split
    out = tmp_path / "seen"
    shutil.copytree(made, out)
    scene = _load(scene_path(out, 1))
    spec = json.loads(str(scene["scene_json"]))
    n_objects = len(spec["objects"])
    assert scene["cloud_m"].dtype == np.float16 and scene["cloud_m"].shape[1] == 3
    instance = scene["instance"]
    assert set(np.unique(instance)) <= set(range(-1, n_objects)) and np.any(instance >= 0)
    graspness = scene["graspness"].astype(np.float64)
    assert np.all((graspness >= 0) & (graspness <= 1)) and np.all(graspness[instance < 0] == 0)
    for k in range(n_objects):
        assert len(np.unpackbits(scene[f"blocked_{k}"])) >= int(scene[f"valid_count_{k}"])
    # An interrupted run: one scene lost, a temporary file left behind; the rerun remakes only it.
    scene_path(out, 1).unlink()
    (out / ".scene-dead.npz").write_bytes(b"partial")
    second = run_split(config, out, workers=1)
    assert second.skipped == 1 and [s["index"] for s in second.generated] == [1]
    again = _load(scene_path(out, 1))
    assert again.keys() == scene.keys()
    for key, value in scene.items():
        np.testing.assert_array_equal(again[key], value, err_msg=key)
    # As learning samples: label points on their objects' surfaces, blocking only removes labels.
    scenes = TrainingScenes(out, n_points=512)
    sample = scenes.sample(1, np.random.default_rng(0))
    assert sample.points.shape == (512, 3) and set(np.unique(sample.objectness)) <= {0, 1}
    for k, pose in enumerate(sample.object_pose):
        grid = SdfGrid(sample.sdf_values[k], sample.sdf_origin[k], sample.sdf_step[k])
        local = (sample.label_points[sample.label_object == k] - pose[:3, 3]) @ pose[:3, :3]
        assert np.abs(grid.query(local)).max() < 2e-3
        assert int((sample.label_mu[sample.label_object == k] > 0).sum()) <= int(scene[f"valid_count_{k}"])
    with pytest.raises(ConfigError, match="another split"):
        run_split(DatagenConfig(plan=SplitPlan(split="novel", scenes=2)), out, workers=1)
    assert (out / MANIFEST).is_file()
