"""Detector output to ranked grasps, as the authors' `pred_decode` and GraspNet NMS do.

Per seed: the depth with the best score; score = that score x the seed's graspness; the angle of
that depth; width = clamp(factor x predicted width, 0, 0.1) (factor 1.2, which the authors set
against real-robot calibration error) and then to the 2F-85's stroke; approach = -view; the grasp
point is the seed. NMS (3 cm, 30 degrees) keeps the best of near-duplicates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from policies.base import grasp_nms
from policies.grasp import MAX_GRASP_WIDTH_M, Grasp
from policies.learned.config import NETWORK_MAX_WIDTH_M, DetectorConfig
from policies.learned.detector import DetectorOutput
from policies.learned.rotation import approach_angle_to_matrix


@dataclass(frozen=True)
class DecodedGrasps:
    """One cloud's M decoded grasps (numpy, float64): translation (M, 3), rotation (M, 3, 3),
    width_m, depth_m and score (M,)."""

    translation: np.ndarray
    rotation: np.ndarray
    width_m: np.ndarray
    depth_m: np.ndarray
    score: np.ndarray

    def grasps(self, order: list[int] | np.ndarray) -> list[Grasp]:
        """`Grasp`s of the rows in `order`, widths clipped to the 2F-85's stroke."""
        return [
            Grasp(
                self.translation[i],
                self.rotation[i],
                float(min(self.width_m[i], MAX_GRASP_WIDTH_M)),
                float(self.depth_m[i]),
                float(self.score[i]),
            )
            for i in order
        ]


def decode(output: DetectorOutput, config: DetectorConfig) -> list[DecodedGrasps]:
    """One `DecodedGrasps` per cloud of the batch."""
    best = output.score.argmax(dim=-1, keepdim=True)  # (B, M, 1)
    score = torch.gather(output.score, 2, best)[..., 0] * output.seed_graspness
    angle = torch.gather(output.angle, 2, best)[..., 0]
    width = torch.gather(output.width, 2, best)[..., 0] * config.decode_width_factor
    depths = np.asarray(config.depths_m, dtype=np.float64)
    rotation = approach_angle_to_matrix(-output.view, angle)
    out = []
    for b in range(output.score.shape[0]):
        out.append(
            DecodedGrasps(
                translation=output.seed_xyz[b].detach().double().cpu().numpy(),
                rotation=rotation[b].detach().double().cpu().numpy(),
                width_m=width[b].clamp(0.0, NETWORK_MAX_WIDTH_M).detach().double().cpu().numpy(),
                depth_m=depths[best[b, :, 0].cpu().numpy()],
                score=score[b].detach().double().cpu().numpy(),
            )
        )
    return out


def ranked_grasps(decoded: DecodedGrasps, config: DetectorConfig, top_k: int) -> list[Grasp]:
    """The best `top_k` grasps after GraspNet NMS, best first (non-finite rows dropped)."""
    finite = np.isfinite(decoded.score) & np.isfinite(decoded.translation).all(1)
    finite &= np.isfinite(decoded.rotation).all((1, 2)) & np.isfinite(decoded.width_m)
    rows = np.flatnonzero(finite)
    if len(rows) == 0:
        return []
    kept = grasp_nms(
        decoded.translation[rows],
        decoded.rotation[rows],
        decoded.score[rows],
        config.nms_distance_m,
        math.radians(config.nms_angle_deg),
        top_k,
    )
    return decoded.grasps(rows[kept])
