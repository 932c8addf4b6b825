"""pcr+csjo as a policy: grasps per object from the GT or predicted mask, clear errors, determinism."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from test_nets import TINY_CONTACT, TINY_SCORE
from tiny_models import TINY_DETECTOR  # pyright: ignore[reportMissingImports]

from policies.base import PolicyError, observation_keys
from policies.csjo import weights as csjo_weights
from policies.csjo.contactnet import ContactNet
from policies.csjo.policy import CsjoPolicy, in_plane_angles
from policies.csjo.scorenet import ScoreNet
from policies.csjo.weights import save_net
from policies.grasp import MAX_GRASP_WIDTH_M, Grasp
from policies.learned.checkpoint import WeightsError, save_weights
from policies.learned.detector import GraspDetector
from policies.learned.rotation import approach_angle_to_matrix
from policies.registry import get_policy
from policies.stages import plan_stages


@pytest.fixture
def files(tmp_path: Path) -> dict[str, str]:
    torch.manual_seed(0)
    save_weights(GraspDetector(TINY_DETECTOR), tmp_path / "detector.pt")
    save_net(ContactNet(TINY_CONTACT), tmp_path / "contactnet.pt")
    save_net(ScoreNet(TINY_SCORE), tmp_path / "scorenet.pt")
    return {k: str(tmp_path / f"{k}.pt") for k in ("detector", "contactnet", "scorenet")}


def _observation() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(3)
    n = 3000
    half = np.array([0.03, 0.02, 0.04])
    local = rng.uniform(-1, 1, (n, 3)) * half
    axis = rng.integers(0, 3, n)
    local[np.arange(n), axis] = np.sign(rng.uniform(-1, 1, n)) * half[axis]
    normals = np.zeros((n, 3))
    normals[np.arange(n), axis] = np.sign(local[np.arange(n), axis])
    box = local + np.array([0.0, 0.0, 0.04])
    table = np.column_stack([rng.uniform(-0.15, 0.15, (1000, 2)), np.zeros(1000)])
    cloud = np.concatenate([box, table]).astype(np.float32)
    return {
        "cloud": cloud,
        "normals": np.concatenate([normals, np.tile([0.0, 0.0, 1.0], (1000, 1))]).astype(np.float32),
        "cloud_mask": np.ones(len(cloud), bool),
        "cloud_instance": np.concatenate([np.zeros(n, np.int32), np.full(1000, -1, np.int32)]),
        "table_top_z": np.zeros(1, np.float32),
    }


def test_in_plane_angles_invert_the_rotation_convention() -> None:
    angle = torch.tensor([0.2, 1.4, 2.9, 0.0])
    approach = torch.tensor([[0.3, -0.2, -0.9], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.1, 0.7, -0.2]])
    rotation = approach_angle_to_matrix(approach, angle)
    torch.testing.assert_close(in_plane_angles(rotation), angle, atol=1e-5, rtol=0)


@pytest.mark.parametrize("mask", ["gt", "predicted"])
def test_refined_grasps_are_valid_few_per_object_and_repeatable(files: dict[str, str], mask: str) -> None:
    policy = get_policy("pcr+csjo", detector=files["detector"], contactnet=files["contactnet"],
                        scorenet=files["scorenet"], iterations=5, mask=mask)  # fmt: skip
    assert isinstance(policy, CsjoPolicy)
    assert observation_keys(policy) == (("cloud_instance",) if mask == "gt" else ())
    grasps = policy.plan(_observation(), np.random.default_rng(0))
    assert 0 < len(grasps) <= 5 and all(isinstance(g, Grasp) for g in grasps)
    assert all(0.0 <= g.width_m <= MAX_GRASP_WIDTH_M and math.isfinite(g.score) for g in grasps)
    assert [g.score for g in grasps] == sorted((g.score for g in grasps), reverse=True)
    again = policy.plan(_observation(), np.random.default_rng(0))
    np.testing.assert_array_equal([g.translation for g in grasps], [g.translation for g in again])
    detector, refined = plan_stages(policy)  # before and after, for recordings
    assert (detector.name, refined.name) == ("detector", "refined")
    assert len(detector.grasps) == len(refined.grasps) == len(grasps) and refined.accepted is not None
    assert refined.paths_m is not None and refined.paths_m.shape == (len(grasps), 1, 3)  # 5 steps, stride 10
    np.testing.assert_allclose(refined.paths_m[:, 0], [g.translation for g in detector.grasps], atol=1e-6)


def test_missing_masks_and_weights_are_clear_errors(
    files: dict[str, str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    policy = get_policy("pcr+csjo", detector=files["detector"], contactnet=files["contactnet"],
                        scorenet=files["scorenet"], iterations=2)  # fmt: skip
    observation = _observation()
    del observation["cloud_instance"]
    with pytest.raises(PolicyError, match="cloud_instance"):
        policy.plan(observation, np.random.default_rng(0))
    with pytest.raises(PolicyError, match="valid: full, no-contact"):
        get_policy("pcr+csjo", detector=files["detector"], contactnet=files["contactnet"],
                   scorenet=files["scorenet"], ablation="nothing")  # fmt: skip
    monkeypatch.setattr(csjo_weights, "shipped_path", lambda net: tmp_path / "none" / f"{net}.pt")
    with pytest.raises(WeightsError, match=r"train contactnet --out runs/contactnet.*train ship"):
        get_policy("pcr+csjo", detector=files["detector"])


def test_the_unrefined_control_returns_the_chosen_grasps_as_the_detector_made_them(
    files: dict[str, str],
) -> None:
    policy = get_policy("pcr+csjo-unrefined", detector=files["detector"], contactnet=files["contactnet"],
                        scorenet=files["scorenet"])  # fmt: skip
    assert policy.name.endswith("+csjo-unrefined")  # its results are stored apart from the refined
    grasps = policy.plan(_observation(), np.random.default_rng(0))
    detector, refined = plan_stages(policy)
    assert grasps and refined.accepted is not None and not any(refined.accepted)
    for before, after in zip(detector.grasps, refined.grasps, strict=True):
        np.testing.assert_allclose(after.translation, before.translation, atol=1e-6)
        np.testing.assert_allclose(after.rotation, before.rotation, atol=1e-5)
        assert abs(after.width_m - before.width_m) < 1e-6
