"""L_grasp exactly as the authors' `models/loss.py` (method facts 3.3), without the tolerance term.

- objectness: cross-entropy over every point;
- graspness: SmoothL1 on object points;
- view: 0.5 (1 - cos(v, v*)) plus 0.1 x the neighbour term 1 - (the normalised summed scores of the
  template views near v, weighted by (cos + 1) / 2 where that is at least cos 30 degrees), on seeds
  with more than 10 graspable views;
- grasp (weight 0.2): Huber(score - s*) on every depth of seeds with any valid depth, Huber on
  sin 2a and cos 2a, and Huber((w - w*) / 0.1) where the target is valid. The tolerance head and
  its loss are not built (nothing downstream uses them).
Total: objectness + graspness + view + 0.2 grasp (+ phi PCR, `policies.learned.pcr`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F

from policies.learned.config import NETWORK_MAX_WIDTH_M
from policies.learned.detector import DetectorOutput
from policies.learned.targets import SeedTargets

# Template views count as the prediction's neighbours where (cos + 1) / 2 >= cos 30 degrees.
NEIGHBOUR_COS = math.cos(math.pi / 6)
_EPS = 1e-6


@dataclass(frozen=True)
class LossWeights:
    """The authors' weights: view neighbour term 0.1, grasp 0.2."""

    view_neighbour: float = 0.1
    grasp: float = 0.2


def _masked_mean(value: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    mask = mask.float()
    return (value * mask).sum() / (mask.sum() + _EPS)


def _huber(error: torch.Tensor) -> torch.Tensor:
    return F.huber_loss(error, torch.zeros_like(error), reduction="none", delta=1.0)


def grasp_losses(
    out: DetectorOutput,
    targets: SeedTargets,
    objectness: torch.Tensor,
    graspness: torch.Tensor,
    weights: LossWeights | None = None,
) -> dict[str, torch.Tensor]:
    """Every term and `total`, given the point labels `objectness` (B, N) long and `graspness` (B, N)."""
    w = weights or LossWeights()
    is_object = objectness.bool()
    losses: dict[str, torch.Tensor] = {
        "objectness": F.cross_entropy(out.objectness, objectness),
        "graspness": _masked_mean(F.smooth_l1_loss(out.graspness, graspness, reduction="none"), is_object),
    }
    cosine = F.cosine_similarity(out.view, targets.best_view, dim=-1)
    losses["view_reg"] = _masked_mean(0.5 * (1.0 - cosine), targets.view_mask)
    near = (F.cosine_similarity(out.view[:, :, None, :], targets.template_views, dim=-1) + 1.0) / 2.0
    near = torch.where(near < NEIGHBOUR_COS, torch.zeros_like(near), near)
    predicted = (near * targets.view_scores).sum(dim=-1) / (near.sum(dim=-1) + _EPS)
    losses["view_neighbour"] = _masked_mean(1.0 - predicted, targets.view_mask)
    any_depth = targets.grasp_mask.any(dim=2, keepdim=True).expand_as(targets.grasp_mask)
    losses["score"] = _masked_mean(_huber(out.score - targets.score), any_depth)
    angle = _huber(out.sin2 - torch.sin(2 * targets.angle)) + _huber(out.cos2 - torch.cos(2 * targets.angle))
    losses["angle"] = _masked_mean(angle, targets.grasp_mask)
    losses["width"] = _masked_mean(
        _huber((out.width - targets.width) / NETWORK_MAX_WIDTH_M), targets.grasp_mask
    )
    view = losses["view_reg"] + w.view_neighbour * losses["view_neighbour"]
    grasp = losses["score"] + losses["angle"] + losses["width"]
    losses["total"] = losses["objectness"] + losses["graspness"] + view + w.grasp * grasp
    return losses
