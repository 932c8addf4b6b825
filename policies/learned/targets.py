"""Per-seed training targets from a scene's grasp labels, as the authors' label processing does.

A batch's labels (`LabelBatch`, built from datagen scenes by `policies.learned.data`) hold every
label point of every object in the world frame, with its (V, A, D) friction labels after the
scene's own blocking. Each seed takes the labels of its nearest label point (method facts 3.1).
The score of a label is ln(u_max / mu) (u_max = 1, so mu = 0.1 scores ln 10 and mu = 1.0 scores
0, as invalid ones do). The view target is the template view with the largest summed score; the
grasp targets are read at the template view nearest the predicted view (the view the training
crop is cut along): per depth, the best of the 12 angles, its score, angle and width. Angles are
moved into the world by the roll between the object's template frame and the frame the world
approach re-derives (GraspNet's convention recomputes y0 from the approach).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from harness.labels.object_labels import MU_SCALE, U_MAX

# The authors' THRESH_BAD: a label scoring below this is not a grasp worth learning.
THRESH_BAD = 0.1
# A seed teaches the view head only when more than this many of its template views are graspable.
MIN_GRASPABLE_VIEWS = 10


@dataclass
class LabelBatch:
    """B scenes' labels, padded to L label points and K objects.

    label_points (B, L, 3) world; label_valid (B, L) bool; label_object (B, L) object slot;
    label_mu (B, L, V, A, D) uint8 tenths of mu after blocking (0: none); label_width (B, L, V, A, D)
    metres; object_views (B, K, V, 3) template view vectors in the world; object_roll (B, K, V)
    radians added to a template angle in the world; angles (A,) radians.
    """

    label_points: torch.Tensor
    label_valid: torch.Tensor
    label_object: torch.Tensor
    label_mu: torch.Tensor
    label_width: torch.Tensor
    object_views: torch.Tensor
    object_roll: torch.Tensor
    angles: torch.Tensor


@dataclass
class SeedTargets:
    """Per seed (B, M): nearest label `label_index`, `object_slot`, `grasp_point` (B, M, 3); the
    view target `best_view` (B, M, 3), `template_views` (B, M, V, 3), normalised summed
    `view_scores` (B, M, V) and `view_mask`; the matched view `matched_view` (B, M, 3); per depth
    `score`, `angle`, `width` and `grasp_mask` (B, M, D)."""

    label_index: torch.Tensor
    object_slot: torch.Tensor
    grasp_point: torch.Tensor
    best_view: torch.Tensor
    template_views: torch.Tensor
    view_scores: torch.Tensor
    view_mask: torch.Tensor
    matched_view: torch.Tensor
    score: torch.Tensor
    angle: torch.Tensor
    width: torch.Tensor
    grasp_mask: torch.Tensor


def mu_scores(mu: torch.Tensor) -> torch.Tensor:
    """ln(u_max / mu) of tenths-of-mu labels (the torch twin of `label_scores`), 0 where no grasp."""
    mu_f = mu.float()
    return torch.where(mu > 0, torch.log(U_MAX * MU_SCALE / mu_f.clamp(min=1.0)), torch.zeros_like(mu_f))


def _rows(tensor: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """tensor (B, L, ...) rows at index (B, M) -> (B, M, ...)."""
    b = torch.arange(tensor.shape[0], device=tensor.device)[:, None]
    return tensor[b, index]


def seed_targets(
    labels: LabelBatch, seed_xyz: torch.Tensor, on_object: torch.Tensor, view: torch.Tensor
) -> SeedTargets:
    """Targets of seeds at `seed_xyz` (B, M, 3) on objects where `on_object` (B, M), whose predicted
    views are `view` (B, M, 3). Nothing here carries gradient."""
    with torch.no_grad():
        distance = torch.cdist(seed_xyz, labels.label_points)
        distance = torch.where(labels.label_valid[:, None, :], distance, math.inf)
        label_index = distance.argmin(dim=2)  # (B, M)
        slot = _rows(labels.label_object, label_index)
        b = torch.arange(seed_xyz.shape[0], device=seed_xyz.device)[:, None]
        scores = mu_scores(_rows(labels.label_mu, label_index))  # (B, M, V, A, D)
        views = labels.object_views[b, slot]  # (B, M, V, 3)
        roll = labels.object_roll[b, slot]  # (B, M, V)
        summed = scores.flatten(3).sum(dim=3)  # (B, M, V)
        best_view = torch.gather(views, 2, summed.argmax(dim=2)[..., None, None].expand(-1, -1, 1, 3))[
            :, :, 0
        ]
        low, high = summed.amin(dim=2, keepdim=True), summed.amax(dim=2, keepdim=True)
        normalised = (summed - low) / (high - low + 1e-5)
        graspable_views = (summed > THRESH_BAD).sum(dim=2)
        view_mask = on_object & (graspable_views > MIN_GRASPABLE_VIEWS)
        cosine = torch.nn.functional.cosine_similarity(view[:, :, None, :], views, dim=-1)
        matched = cosine.argmax(dim=2)  # (B, M)
        matched_view = torch.gather(views, 2, matched[..., None, None].expand(-1, -1, 1, 3))[:, :, 0]
        pick = matched[..., None, None, None].expand(-1, -1, 1, *scores.shape[3:])
        at_view = torch.gather(scores, 2, pick)[:, :, 0]  # (B, M, A, D)
        # Widths only at the matched view: gathering all (V, A, D) of them per seed is 100 MB a step.
        width_at_view = labels.label_width[b, label_index, matched].float()  # (B, M, A, D)
        best_angle = at_view.argmax(dim=2, keepdim=True)  # (B, M, 1, D)
        score = torch.gather(at_view, 2, best_angle)[:, :, 0]
        width = torch.gather(width_at_view, 2, best_angle)[:, :, 0]
        roll_at_view = torch.gather(roll, 2, matched[..., None])  # (B, M, 1)
        angle = torch.remainder(labels.angles[best_angle[:, :, 0]] + roll_at_view, math.pi)
        grasp_mask = on_object[..., None] & (score > THRESH_BAD)
        return SeedTargets(
            label_index=label_index,
            object_slot=slot,
            grasp_point=_rows(labels.label_points, label_index),
            best_view=best_view,
            template_views=views,
            view_scores=normalised,
            view_mask=view_mask,
            matched_view=matched_view,
            score=score,
            angle=angle,
            width=width,
            grasp_mask=grasp_mask,
        )
