"""The target finder: a grasp is aimed at the object nearest its contact midpoint."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tiny_assets import TinyAsset

from harness.env.action import TargetFinder
from harness.env.config import EnvConfig
from harness.env.grasp_env import ClutterGraspEnv
from harness.perception.observation import ObservationConfig
from policies.grasp import Grasp
from policies.gripper import ROBOTIQ_2F85

TOP_DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # approach -z, closing +y


def _aimed_at(centre: np.ndarray) -> Grasp:
    """A top-down grasp whose contact midpoint is `centre` (3,)."""
    probe = Grasp(np.zeros(3), TOP_DOWN, 0.06, 0.02, 1.0)
    offset = ROBOTIQ_2F85.contact_points(probe).mean(axis=0)
    return Grasp(centre - offset, TOP_DOWN, 0.06, 0.02, 1.0)


@pytest.mark.usefixtures("sim_ready")
def test_each_object_is_found_from_its_own_centre(
    cubes: tuple[TinyAsset, ...], small_obs: ObservationConfig
) -> None:
    cfg = EnvConfig(assets=cubes, observation=small_obs, objects_per_scene=3)
    with ClutterGraspEnv(cfg) as env:
        env.reset(seed=5)
        model, data, scene = env.sim_state()
        finder = TargetFinder(env.assets_by_name, ROBOTIQ_2F85)
        for placed in scene.objects:
            centre = data.xpos[model.body(placed.instance).id].copy()
            assert finder.nearest(model, data, scene, _aimed_at(centre)) == placed.instance
            off_centre = centre + np.array([0.01, 0.0, 0.01])  # 1 cm off, still inside the 5 cm cube
            assert finder.nearest(model, data, scene, _aimed_at(off_centre)) == placed.instance
        empty = replace(scene, objects=())
        assert finder.nearest(model, data, empty, _aimed_at(np.zeros(3))) is None
