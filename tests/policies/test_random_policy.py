"""The random sanity floor: valid grasps from the cloud, from above, deterministic given the rng."""

from __future__ import annotations

import numpy as np

from policies.grasp import Grasp, grasps_to_graspnet_array
from policies.gripper import ROBOTIQ_2F85
from policies.random_policy import RandomPolicy, RandomPolicyConfig


def _observation(n: int = 200) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    cloud = rng.uniform([-0.05, -0.05, 0.01], [0.05, 0.05, 0.08], size=(n, 3))
    normals = np.tile([0.0, 0.0, 1.0], (n, 1))
    return {"cloud": cloud, "normals": normals, "cloud_mask": np.ones(n, dtype=bool)}


def test_random_grasps_are_valid_and_ranked() -> None:
    obs = _observation()
    grasps = RandomPolicy(RandomPolicyConfig(num_grasps=50)).plan(obs, np.random.default_rng(1))
    assert len(grasps) == 50 and all(isinstance(g, Grasp) for g in grasps)
    scores = [g.score for g in grasps]
    assert scores == sorted(scores, reverse=True)
    for g in grasps:
        assert g.approach[2] < 0.0  # from the upper hemisphere, toward the table
        assert 0.0 <= g.width_m <= ROBOTIQ_2F85.max_width_m
        assert 0.01 <= g.depth_m <= 0.04
        assert np.min(np.linalg.norm(obs["cloud"] - g.translation, axis=1)) == 0.0  # at a cloud point


def test_random_policy_is_deterministic_and_handles_an_empty_cloud() -> None:
    obs, policy = _observation(), RandomPolicy()
    first = grasps_to_graspnet_array(policy.plan(obs, np.random.default_rng(5)))
    np.testing.assert_array_equal(first, grasps_to_graspnet_array(policy.plan(obs, np.random.default_rng(5))))
    assert (
        policy.plan({"cloud": np.zeros((0, 3)), "normals": np.zeros((0, 3))}, np.random.default_rng(0)) == []
    )
