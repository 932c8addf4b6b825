"""Seed targets from labels: nearest label point, best and matched views, per-depth best angle."""

from __future__ import annotations

import math

import numpy as np
import torch

from harness.labels.object_labels import label_scores
from policies.learned.targets import LabelBatch, mu_scores, seed_targets


def test_torch_and_numpy_scores_agree_on_every_label_value() -> None:
    mu = np.arange(11, dtype=np.uint8)  # 0 (no grasp), then mu = 0.1 .. 1.0 in tenths
    expected = label_scores(mu)
    assert expected[0] == 0.0 and math.isclose(expected[1], math.log(10.0)) and expected[10] == 0.0
    np.testing.assert_allclose(mu_scores(torch.from_numpy(mu)).numpy(), expected, rtol=1e-6)


def _batch() -> LabelBatch:
    """One object, two label points, 3 views x 2 angles x 1 depth; point 1's view 2 is the best."""
    mu = torch.zeros(1, 2, 3, 2, 1, dtype=torch.uint8)
    mu[0, 1, 0, 1, 0] = 5  # view 0, angle 1: mu 0.5
    mu[0, 1, 2, 0, 0] = 1  # view 2, angle 0: mu 0.1 (the best score, ln 10)
    mu[0, 1, 2, 1, 0] = 2
    width = torch.full((1, 2, 3, 2, 1), 0.04)
    width[0, 1, 0, 1, 0] = 0.03
    views = torch.tensor([[[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]]])  # (1, 1, 3, 3)
    return LabelBatch(
        label_points=torch.tensor([[[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]]),
        label_valid=torch.tensor([[True, True]]),
        label_object=torch.zeros(1, 2, dtype=torch.long),
        label_mu=mu,
        label_width=width,
        object_views=views,
        object_roll=torch.tensor([[[0.5, 0.0, 0.0]]]),
        angles=torch.tensor([0.0, math.pi / 2]),
    )


def test_a_seed_takes_its_nearest_label_and_the_view_it_predicted() -> None:
    seed = torch.tensor([[[0.09, 0.0, 0.0]]])
    predicted = torch.tensor([[[0.9, 0.1, 0.0]]])  # nearest template view: 0
    t = seed_targets(_batch(), seed, torch.tensor([[True]]), predicted)
    assert t.label_index.item() == 1 and t.object_slot.item() == 0
    torch.testing.assert_close(t.best_view[0, 0], torch.tensor([0.0, 0.0, 1.0]))  # view 2 sums highest
    torch.testing.assert_close(t.matched_view[0, 0], torch.tensor([1.0, 0.0, 0.0]))
    assert math.isclose(t.score.item(), math.log(2.0), rel_tol=1e-6)  # view 0's best angle: mu 0.5
    assert math.isclose(t.width.item(), 0.03, rel_tol=1e-6)
    assert math.isclose(t.angle.item(), math.pi / 2 + 0.5, rel_tol=1e-6)  # the template angle + roll
    assert t.grasp_mask.item() and not t.view_mask.item()  # 2 graspable views: too few to teach views


def test_off_object_seeds_and_weak_labels_teach_nothing() -> None:
    seed = torch.tensor([[[0.0, 0.0, 0.0]]])  # label point 0: no valid grasp at all
    t = seed_targets(_batch(), seed, torch.tensor([[True]]), torch.tensor([[[1.0, 0.0, 0.0]]]))
    assert t.score.item() == 0.0 and not t.grasp_mask.item()
    off = seed_targets(_batch(), seed + 0.1, torch.tensor([[False]]), torch.tensor([[[1.0, 0.0, 0.0]]]))
    assert not off.grasp_mask.item() and not off.view_mask.item()
