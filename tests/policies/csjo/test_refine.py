"""C-SJO refinement: the accept rule, skipped, broken and exploding grasps, batching, the centre term,
and an offset, tilted grasp moved toward an antipodal pair."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from test_nets import TINY_CONTACT, TINY_SCORE

from policies.csjo.contact_map import contact_maps
from policies.csjo.contactnet import ContactNet
from policies.csjo.grasp_tensors import GraspTensors
from policies.csjo.refine import CsjoConfig, Refiner
from policies.csjo.scorenet import ScoreNet
from policies.learned.pcr import contact_points
from policies.learned.rotation import approach_angle_to_matrix


def _box_points(n: int = 200) -> torch.Tensor:
    """Points on the faces of a 6 x 4 x 4 cm box centred at the origin."""
    rng = np.random.default_rng(0)
    half = np.array([0.03, 0.02, 0.02])
    local = rng.uniform(-1, 1, size=(n, 3)) * half
    axis = rng.integers(0, 3, n)
    local[np.arange(n), axis] = np.sign(rng.uniform(-1, 1, n)) * half[axis]
    return torch.from_numpy(local.astype(np.float32))


def _grasps(g: int, offset_m: float = 0.0) -> GraspTensors:
    """Top-down grasps across the box's 4 cm, their centres `offset_m` above its top face."""
    return GraspTensors(
        translation=torch.tensor([[0.01 * i, 0.0, 0.02 + offset_m] for i in range(g)]),
        approach=torch.tensor([[0.0, 0.0, -1.0]] * g),
        angle=torch.full((g,), 0.4),
        width=torch.full((g,), 0.05),
        depth=torch.full((g,), 0.02),
        score=torch.full((g,), 0.5),
    )


def _refiner(config: CsjoConfig) -> Refiner:
    torch.manual_seed(0)
    return Refiner(ContactNet(TINY_CONTACT), ScoreNet(TINY_SCORE), config)


def _streams(g: int) -> list[np.random.Generator]:
    return [np.random.default_rng([7, i]) for i in range(g)]


def _on_box(g: int) -> tuple[torch.Tensor, torch.Tensor]:
    points = _box_points()
    return points.expand(g, -1, -1).contiguous(), torch.ones(g, len(points), dtype=torch.bool)


def test_a_grasp_is_replaced_only_when_both_losses_fell() -> None:
    refiner = _refiner(CsjoConfig(iterations=20, record_path=True))
    points, valid = _on_box(3)
    grasps = _grasps(3)
    out = refiner.refine(grasps, points, valid, _streams(3))
    better = (out.final < out.initial).all(dim=1)
    assert torch.equal(out.accepted, better & out.active)
    kept = ~out.accepted
    torch.testing.assert_close(out.grasps.translation[kept], grasps.translation[kept])
    assert out.path is not None and out.path.shape == (3, 21, 8)
    torch.testing.assert_close(out.path[:, 0, :3], grasps.translation)


def test_high_scoring_and_broken_grasps_are_kept_as_they_were() -> None:
    refiner = _refiner(CsjoConfig(iterations=10))
    points, valid = _on_box(3)
    grasps = _grasps(3)
    grasps.score[0] = 1.5  # above skip_score_above: the authors leave it alone
    grasps.width[2] = float("nan")
    out = refiner.refine(grasps, points, valid, _streams(3))
    assert out.active.tolist() == [False, True, True]
    assert not out.accepted[0] and not out.accepted[2]
    torch.testing.assert_close(out.grasps.translation[0], grasps.translation[0])
    assert torch.isnan(out.grasps.width[2])  # the original, not a refinement of a NaN
    assert torch.isfinite(out.grasps.translation).all()
    assert torch.isnan(out.initial[0]).all()  # a skipped grasp is not in the optimised batch at all


def test_a_batch_refines_each_grasp_as_it_would_alone() -> None:
    refiner = _refiner(CsjoConfig(iterations=15))
    points, valid = _on_box(3)
    batch = refiner.refine(_grasps(3), points, valid, _streams(3))
    for i in range(3):
        single = _grasps(3)
        one = GraspTensors(*(getattr(single, f)[i : i + 1] for f in GraspTensors.__dataclass_fields__))
        alone = refiner.refine(one, points[i : i + 1], valid[i : i + 1], _streams(3)[i : i + 1])
        torch.testing.assert_close(
            alone.grasps.translation[0], batch.grasps.translation[i], atol=1e-6, rtol=0
        )
        torch.testing.assert_close(alone.final[0], batch.final[i], atol=1e-5, rtol=1e-4)


def test_the_centre_term_pulls_a_grasp_floating_above_the_object_onto_it() -> None:
    config = CsjoConfig(iterations=200, contact_term=False, score_term=False, lr_translation=2e-4)
    refiner = _refiner(config)
    points, valid = _on_box(1)
    grasps = _grasps(1, offset_m=0.012)
    out = refiner.refine(grasps, points, valid, _streams(1))
    gap = lambda t: float(torch.cdist(t[None], points[0][None])[0].min())  # noqa: E731
    assert gap(grasps.translation) > 0.01
    assert out.accepted[0] and gap(out.grasps.translation) < 0.004


def test_an_exploding_step_keeps_the_original_grasp() -> None:
    refiner = _refiner(CsjoConfig(iterations=20, lr_translation=1e38, lr_width=1e38))
    points, valid = _on_box(2)
    grasps = _grasps(2)
    with np.errstate(invalid="ignore"):  # the gripper points of an infinite width
        out = refiner.refine(grasps, points, valid, _streams(2))
    assert not out.accepted.any() and not torch.isfinite(out.final).all()
    torch.testing.assert_close(out.grasps.translation, grasps.translation)
    torch.testing.assert_close(out.grasps.width, grasps.width)


def _tilted(tilt_rad: float, angle_rad: float, dx_m: float, dy_m: float) -> GraspTensors:
    """One grasp over the box's top, its approach tilted about y from straight down."""
    approach = torch.tensor([[math.sin(tilt_rad), 0.0, -math.cos(tilt_rad)]])
    return GraspTensors(
        translation=torch.tensor([[dx_m, dy_m, 0.02]]),
        approach=approach,
        angle=torch.tensor([angle_rad]),
        width=torch.tensor([0.05]),
        depth=torch.tensor([0.02]),
        score=torch.tensor([0.5]),
    )


def _contacts(grasps: GraspTensors) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    rotation = approach_angle_to_matrix(grasps.approach, grasps.angle)
    left, right = contact_points(grasps.translation, rotation, grasps.width, grasps.depth)
    return left, right, rotation


@pytest.mark.parametrize("case", [(0.25, 0.4, 0.005, 0.003), (-0.2, -0.35, -0.004, 0.002)])
def test_an_offset_tilted_grasp_moves_toward_the_antipodal_pair(case: tuple[float, ...]) -> None:
    """ContactNet stands in as a perfect one: it predicts the maps of the antipodal top-down grasp
    across the box's 4 cm (closing along y), so the contact loss measures the distance to that
    grasp's contacts, and the refinement must lower it by moving t, the approach and the angle."""
    points, valid = _on_box(1)
    left_star, right_star, _ = _contacts(_tilted(0.0, 0.0, 0.0, 0.0))
    d_star, pd_star = contact_maps(points, left_star, right_star)
    refiner = _refiner(CsjoConfig(score_term=False))
    refiner.contactnet.maps_projected = lambda heads, centre, posed: (d_star, pd_star)  # type: ignore[method-assign]
    grasps = _tilted(*case)
    out = refiner.refine(grasps, points, valid, _streams(1))

    def miss(g: GraspTensors) -> tuple[float, float]:
        """(summed distance of the contacts to the antipodal pair, |closing . y|)."""
        left, right, rotation = _contacts(g)
        pair = float((left - left_star).norm() + (right - right_star).norm())
        swapped = float((left - right_star).norm() + (right - left_star).norm())
        return min(pair, swapped), abs(float(rotation[0, 1, 1]))

    assert out.accepted[0] and out.final[0, 0] < 0.5 * out.initial[0, 0]
    (before_m, before_align), (after_m, after_align) = miss(grasps), miss(out.grasps)
    assert after_m < 0.7 * before_m
    assert before_align < 0.95 and after_align > 0.99


def test_unknown_ablation_lists_the_valid_ones() -> None:
    assert CsjoConfig().ablation("no-score").score_term is False
    assert CsjoConfig().ablation("euclidean").projection_term is False
    with pytest.raises(ValueError, match="valid: full, no-contact, no-score, euclidean"):
        CsjoConfig().ablation("w/o everything")
    with pytest.raises(ValueError, match="one random stream per grasp"):
        _refiner(CsjoConfig(iterations=1)).refine(_grasps(2), *_on_box(2), _streams(1))
