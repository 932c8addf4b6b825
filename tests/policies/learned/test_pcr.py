"""PCR on analytic cases: a sphere's field and normal, and grasps across a box's parallel faces."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from policies.grasp import Grasp
from policies.gripper import ROBOTIQ_2F85
from policies.learned.config import DetectorConfig
from policies.learned.detector import DetectorOutput
from policies.learned.pcr import ObjectSdf, PcrConfig, contact_points, pcr_losses
from policies.learned.rotation import approach_angle_to_matrix
from policies.learned.targets import SeedTargets

STEP_M = 0.002
# A 2 x 6 x 10 cm box: its x faces are 2 cm apart.
BOX_HALF_M = np.array([0.01, 0.03, 0.05])
TOP = np.array([0.0, 0.0, 0.05])


def _grid(sdf, half_extent_m: float) -> tuple[np.ndarray, np.ndarray]:
    axis = np.arange(-half_extent_m, half_extent_m + STEP_M / 2, STEP_M)
    points = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1)
    return sdf(points).astype(np.float32), np.full(3, axis[0])


def _box_sdf(p: np.ndarray) -> np.ndarray:
    q = np.abs(p) - BOX_HALF_M
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


@pytest.fixture(scope="module")
def box() -> ObjectSdf:
    values, origin = _grid(_box_sdf, 0.09)
    return ObjectSdf.from_numpy(values, origin, STEP_M, np.eye(4))


def test_sphere_distance_and_gradient_match_the_exact_field() -> None:
    radius = 0.04
    values, origin = _grid(lambda p: np.linalg.norm(p, axis=-1) - radius, 0.07)
    pose = np.eye(4)
    pose[:3, :3] = Grasp.from_approach([0.3, -0.5, 0.8], 0.7, np.zeros(3), 0.0, 0.0).rotation
    pose[:3, 3] = [0.1, -0.2, 0.3]
    sphere = ObjectSdf.from_numpy(values, origin, STEP_M, pose)
    rng = np.random.default_rng(0)
    local = rng.normal(size=(100, 3))
    local *= rng.uniform(0.02, 0.06, size=(100, 1)) / np.linalg.norm(local, axis=1, keepdims=True)
    world = torch.from_numpy(local @ pose[:3, :3].T + pose[:3, 3]).float()
    distance, normal = sphere.distance_and_normal(world)
    exact = np.linalg.norm(local, axis=1) - radius
    assert np.abs(distance.numpy() - exact).max() < 2e-4
    unit = normal.numpy() / np.linalg.norm(normal.numpy(), axis=1, keepdims=True)
    expected = (local / np.linalg.norm(local, axis=1, keepdims=True)) @ pose[:3, :3].T
    assert np.degrees(np.arccos(np.clip((unit * expected).sum(1), -1, 1))).max() < 3.0


def test_torch_contacts_are_the_gripper_spec_contacts() -> None:
    g = Grasp.from_approach([0.2, 0.1, -1.0], 0.4, [0.1, 0.0, 0.2], 0.05, 0.03)
    left, right = contact_points(
        torch.tensor(g.translation), torch.tensor(g.rotation), torch.tensor(g.width_m),
        torch.tensor(g.depth_m),
    )  # fmt: skip
    np.testing.assert_allclose(
        np.stack([left.numpy(), right.numpy()]), ROBOTIQ_2F85.contact_points(g), atol=1e-12
    )


def _case(
    widths: list[float], angles: list[float], scores: list[float]
) -> tuple[DetectorOutput, SeedTargets]:
    """Top-down grasps at the box's top face centre, depth 0.02 (the second depth)."""
    m, d = len(widths), 4
    view = torch.tensor([[0.0, 0.0, 1.0]]).repeat(1, m, 1).requires_grad_(True)
    angle = torch.tensor(angles)[None, :, None].expand(1, m, d)
    sin2 = torch.sin(2 * angle).clone().requires_grad_(True)
    cos2 = torch.cos(2 * angle).clone().requires_grad_(True)
    score = torch.zeros(1, m, d)
    score[0, :, 1] = torch.tensor(scores)
    score.requires_grad_(True)
    width = torch.tensor(widths)[None, :, None].expand(1, m, d).clone().requires_grad_(True)
    point = torch.from_numpy(TOP).float().repeat(1, m, 1).requires_grad_(True)
    zeros = torch.zeros(1, m)
    out = DetectorOutput(objectness=torch.zeros(1, 2, 1), graspness=torch.zeros(1, 1),
                         seed_index=zeros.long(), seed_xyz=point, seed_graspness=zeros, view=view,
                         crop_rotation=approach_angle_to_matrix(-view.detach(), zeros), score=score,
                         sin2=sin2, cos2=cos2, width=width)  # fmt: skip
    mask = torch.ones(1, m, d, dtype=torch.bool)
    fixed = view.detach()
    targets = SeedTargets(label_index=zeros.long(), object_slot=zeros.long(), grasp_point=point,
                          best_view=fixed, template_views=fixed[:, :, None], view_scores=zeros[..., None],
                          view_mask=mask[..., 0], matched_view=fixed, score=score.detach(), angle=angle,
                          width=width.detach(), grasp_mask=mask)  # fmt: skip
    return out, targets


def _terms(box: ObjectSdf, width_m: float, angle: float, config: PcrConfig | None = None) -> dict[str, float]:
    # A second, worse grasp (normalised score 0) leaves the first grasp's terms alone.
    out, targets = _case([width_m, width_m], [angle, angle], [1.0, 0.0])
    return {
        k: float(v.detach()) for k, v in pcr_losses(out, targets, [[box]], DetectorConfig(), config).items()
    }


def test_an_ideal_antipodal_grasp_across_parallel_faces_costs_nothing(box: ObjectSdf) -> None:
    terms = _terms(box, 0.04, math.pi / 2)  # closing along x; contacts 1 cm outside the x faces
    assert terms["pcr_antipodal"] < 1e-4 and terms["pcr_collision"] == 0.0 and terms["pcr_surface"] == 0.0
    assert terms["pcr"] < 1e-4


def test_a_rotated_grasp_pays_antipodal_contacts_inside_pay_collision_far_ones_pay_surface(
    box: ObjectSdf,
) -> None:
    tilted = _terms(box, 0.04, math.pi / 2 + 0.3)
    assert tilted["pcr_antipodal"] == pytest.approx(1 - math.cos(0.3), rel=0.05)
    inside = _terms(box, 0.01, math.pi / 2)  # contacts 5 mm inside each face
    assert inside["pcr_collision"] == pytest.approx(2 * (0.005 + 0.005), rel=0.05)
    far = _terms(box, 0.085, math.pi / 2)  # contacts 3.25 cm out
    assert far["pcr_surface"] == pytest.approx(2 * (0.0325 - 0.02), rel=0.05) and far["pcr_collision"] == 0.0
    # The paper text's swapped thresholds: 1 cm out is now both a collision and too far.
    swapped = _terms(box, 0.04, math.pi / 2, PcrConfig.paper_text())
    assert swapped["pcr_collision"] > 0.0 and swapped["pcr_surface"] > 0.0
    no_antipodal = _terms(box, 0.04, math.pi / 2 + 0.3, PcrConfig(antipodal=False))
    assert no_antipodal["pcr"] == pytest.approx(no_antipodal["pcr_collision"] + no_antipodal["pcr_surface"])


def test_gradients_reach_view_angle_width_and_score_but_not_the_centre(box: ObjectSdf) -> None:
    out, targets = _case(
        [0.015, 0.01, 0.04], [math.pi / 2 + 0.3, math.pi / 2 + 0.2, math.pi / 2], [1.0, 0.6, 0.0]
    )
    pcr_losses(out, targets, [[box]], DetectorConfig())["pcr"].backward()
    for name in ("view", "sin2", "cos2", "width", "score"):
        grad = getattr(out, name).grad
        assert grad is not None and float(grad.abs().sum()) > 0.0, name
    assert targets.grasp_point.grad is None or float(targets.grasp_point.grad.abs().sum()) == 0.0
