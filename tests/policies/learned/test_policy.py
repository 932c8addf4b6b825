"""The detector as a policy: built by name from a weights file, valid grasps, clear weight errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from synthetic import box_surface
from test_detector import TINY

from policies.grasp import MAX_GRASP_WIDTH_M, Grasp, grasps_to_graspnet_array
from policies.learned import policy as detector_policy
from policies.learned.checkpoint import WeightsError, save_weights
from policies.learned.detector import GraspDetector
from policies.learned.policy import DetectorPolicy
from policies.registry import get_policy


@pytest.fixture
def weights(tmp_path: Path) -> Path:
    torch.manual_seed(0)
    path = tmp_path / "tiny.pt"
    save_weights(GraspDetector(TINY), path)
    return path


def _box_observation() -> dict[str, np.ndarray]:
    points, normals = box_surface(np.random.default_rng(3), 3000)
    return {"cloud": points + np.array([0.0, 0.0, 0.04]), "normals": normals}


def test_baseline_and_pcr_are_the_detector_with_a_weights_file(weights: Path) -> None:
    policy = get_policy("pcr", weights=str(weights), top_k=7)
    assert isinstance(policy, DetectorPolicy) and policy.name == "tiny"
    grasps = policy.plan(_box_observation(), np.random.default_rng(5))
    assert 0 < len(grasps) <= 7 and all(isinstance(g, Grasp) for g in grasps)
    assert all(0.0 <= g.width_m <= MAX_GRASP_WIDTH_M for g in grasps)
    again = policy.plan(_box_observation(), np.random.default_rng(5))
    np.testing.assert_array_equal(grasps_to_graspnet_array(grasps), grasps_to_graspnet_array(again))
    assert (
        policy.plan({"cloud": np.zeros((0, 3)), "normals": np.zeros((0, 3))}, np.random.default_rng(0)) == []
    )


def test_unshipped_or_broken_weights_stop_the_build_with_the_fix(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(detector_policy, "weights_path", lambda name: tmp_path / f"{name}.pt")
    with pytest.raises(WeightsError, match=r"train detector --pcr --out runs/pcr.*train ship"):
        get_policy("pcr")
    broken = tmp_path / "broken.pt"
    broken.write_bytes(b"not a zip")
    monkeypatch.undo()
    with pytest.raises(WeightsError, match="cannot be read"):
        get_policy("baseline", weights=str(broken))
