"""Object crops for C-SJO training: the object's own points, label grasps that touch it, honest scores."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from harness.datagen.crops import MIN_CROP_POINTS, ObjectCrops
from harness.scene.spec import SceneSpec
from policies.grasp import Grasp
from policies.gripper import ROBOTIQ_2F85


def test_crops_hold_their_objects_points_and_label_grasps_that_touch_it(
    small_split: tuple[Any, Path],
) -> None:
    _, out = small_split
    crops = ObjectCrops(out, n_points=128, grasps=8)
    assert len(crops) > 0
    for index in range(len(crops)):
        scene_index, k = crops.index[index]
        with np.load(crops.scenes.files[scene_index]) as npz:
            assert (npz["instance"] == k).sum() >= MIN_CROP_POINTS
            scene = SceneSpec.from_json(json.loads(str(npz["scene_json"])))
        sample = crops.sample(index, np.random.default_rng(index), augment=False)
        assert sample.points.shape == (128, 3) and sample.translation.shape == (8, 3)
        assert sample.good[:4].all()
        scores = sample.score[sample.good]
        assert np.all((scores >= 0) & (scores <= math.log(10) + 1e-6)) and np.all(
            sample.score[~sample.good] == 0
        )
        field = crops.scenes.assets[scene.objects[k].asset].sdf
        pose = scene.objects[k].transform()
        local = (sample.points.astype(np.float64) - pose[:3, 3]) @ pose[:3, :3]
        assert np.abs(field.query(local)).max() < 0.01  # the crop is this object's surface
        for j in np.flatnonzero(sample.good):
            grasp = Grasp(sample.translation[j].astype(np.float64), sample.rotation[j].astype(np.float64),
                          float(sample.width[j]), float(sample.depth[j]))  # fmt: skip
            contacts = (ROBOTIQ_2F85.contact_points(grasp) - pose[:3, 3]) @ pose[:3, :3]
            assert np.abs(field.query(contacts)).max() < 0.012, j  # closing jaws meet the object


def test_a_crop_is_a_function_of_its_generator(small_split: tuple[Any, Path]) -> None:
    _, out = small_split
    crops = ObjectCrops(out, n_points=64, grasps=4)
    a, b = crops.sample(0, np.random.default_rng(3)), crops.sample(0, np.random.default_rng(3))
    for name in ("points", "translation", "rotation", "width", "depth", "score", "good"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert not np.array_equal(a.points, crops.sample(0, np.random.default_rng(4)).points)
    with pytest.raises(ValueError, match="must be even"):
        ObjectCrops(out, n_points=64, grasps=3)
