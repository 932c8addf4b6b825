"""Physical Constraint Regularization (method facts 2), as the authors' `contact_point_loss.py`.

Each seed's predicted grasp is posed at its ground-truth grasp point t (the nearest label point;
no gradient reaches the centre) with R from the predicted approach (-view) and angle, the predicted
width (no 1.2 factor) and the depth of its best predicted score (no gradient). Its two contacts
c = t + R [d - h/2, -+w/2, 0] (`contact_points`, h from the single `GripperSpec`) are read in its
own object's SDF grid (`ObjectSdf`: trilinear, `grid_sample` with align_corners=True, border
padding) for the distance d(c) and the outward normal n(c), the autograd gradient of the
interpolated field, treated as a constant. Terms per grasp:

- R^A (antipodal) = 0.5 (1 - cos(c_r - c_l, n(c_r))) + 0.5 (1 - cos(c_l - c_r, n(c_l)));
- R^C (collision) = relu(theta - d(c_l)) + relu(theta - d(c_r)), theta = 0.005 m;
- R^S (surface)  = relu(d(c_l) - mu) + relu(d(c_r) - mu), mu = 0.02 m.

The paper's text lists the thresholds the other way round (theta = 0.02, mu = 0.005), which no
contact can satisfy; `PcrConfig.paper_text()` selects it for the record. Each term is averaged
per scene under the mask (graspable seed) x s_norm, the predicted score at the chosen depth
min-max normalised over the whole batch and not detached (so the net can also lower PCR by
lowering bad grasps' scores), then over scenes; L_PCR = R^A + R^C + R^S, with any term switched
off for the ablations, and it enters the loss at phi = 0.1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from policies.gripper import ROBOTIQ_2F85
from policies.learned.config import DetectorConfig
from policies.learned.detector import DetectorOutput
from policies.learned.grid import normalised_coordinates, sample_grid
from policies.learned.rotation import approach_angle_to_matrix
from policies.learned.targets import SeedTargets

_EPS = 1e-5


@dataclass(frozen=True)
class PcrConfig:
    """Thresholds (metres), which terms count, and the weight phi (the authors' code: 0.005, 0.02, 0.1)."""

    collision_m: float = 0.005
    surface_m: float = 0.02
    antipodal: bool = True
    collision: bool = True
    surface: bool = True
    weight: float = 0.1

    @classmethod
    def paper_text(cls) -> PcrConfig:
        """The thresholds as the paper's text lists them (theta = 0.02, mu = 0.005)."""
        return cls(collision_m=0.02, surface_m=0.005)


@dataclass(frozen=True)
class ObjectSdf:
    """One object's SDF in a scene: `values` (X, Y, Z) on nodes origin + (i, j, k) step (object
    frame), and the object's pose: `rotation` (3, 3) and `translation` (3,) object -> world."""

    values: torch.Tensor
    origin: torch.Tensor
    step_m: float
    rotation: torch.Tensor
    translation: torch.Tensor

    @classmethod
    def from_numpy(cls, values: np.ndarray, origin: np.ndarray, step_m: float, pose: np.ndarray) -> ObjectSdf:
        def tensor(value: np.ndarray) -> torch.Tensor:
            return torch.from_numpy(np.asarray(value, np.float32))

        return cls(tensor(values), tensor(origin), float(step_m), tensor(pose[:3, :3]), tensor(pose[:3, 3]))

    def _distance(self, local: torch.Tensor) -> torch.Tensor:
        extent = (torch.tensor(self.values.shape, dtype=local.dtype) - 1.0) * self.step_m
        unit = normalised_coordinates(local, self.origin.to(local), extent.to(local))
        return sample_grid(self.values.to(local)[None, None], unit[None])[0, 0]

    def distance_and_normal(self, world: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(n,) signed distances at world points (n, 3), differentiable in them, and (n, 3) world
        normals (the field's gradient, not normalised, no gradient)."""
        rotation, translation = self.rotation.to(world), self.translation.to(world)
        distance = self._distance((world - translation) @ rotation)
        with torch.enable_grad():
            probe = ((world.detach() - translation) @ rotation).requires_grad_(True)
            (gradient,) = torch.autograd.grad(self._distance(probe).sum(), probe)
        return distance, gradient @ rotation.T


def contact_points(
    translation: torch.Tensor, rotation: torch.Tensor, width: torch.Tensor, depth: torch.Tensor,
    contact_h_m: float = ROBOTIQ_2F85.contact_h_m,
) -> tuple[torch.Tensor, torch.Tensor]:  # fmt: skip
    """(left, right) contacts (..., 3) of grasps t (..., 3), R (..., 3, 3), w and d (...,):
    t + R [d - h/2, -+w/2, 0] (method facts 1.2; `GripperSpec.contact_points` in torch)."""
    x = (depth - contact_h_m / 2.0)[..., None] * rotation[..., 0]
    y = (width / 2.0)[..., None] * rotation[..., 1]
    return translation + x - y, translation + x + y


def predicted_grasps(
    out: DetectorOutput, targets: SeedTargets, config: DetectorConfig
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """(t, R, w, d, s) per seed (B, M, ...): the GT grasp point, the predicted rotation, width and
    score at the best predicted depth, and that depth."""
    best = out.score.argmax(dim=2, keepdim=True).detach()
    angle = torch.gather(out.angle, 2, best)[..., 0]
    width = torch.gather(out.width, 2, best)[..., 0]
    score = torch.gather(out.score, 2, best)[..., 0]
    depths = torch.tensor(config.depths_m, dtype=out.score.dtype, device=out.score.device)
    rotation = approach_angle_to_matrix(-out.view, angle)
    return targets.grasp_point.detach(), rotation, width, depths[best[..., 0]], score


def pcr_losses(
    out: DetectorOutput,
    targets: SeedTargets,
    sdfs: list[list[ObjectSdf]],
    detector: DetectorConfig,
    config: PcrConfig | None = None,
) -> dict[str, torch.Tensor]:
    """R^A, R^C, R^S and `pcr` (their enabled sum) for a batch; `sdfs[b][k]` is scene b's object slot k."""
    cfg = config or PcrConfig()
    t, rotation, width, depth, score = predicted_grasps(out, targets, detector)
    left, right = contact_points(t, rotation, width, depth)
    b, m = score.shape
    d_l, d_r = torch.zeros(b, m).to(score), torch.zeros(b, m).to(score)
    n_l, n_r = torch.zeros(b, m, 3).to(score), torch.zeros(b, m, 3).to(score)
    for i, scene in enumerate(sdfs):
        for k, sdf in enumerate(scene):
            rows = targets.object_slot[i] == k
            if not rows.any():
                continue
            d, n = sdf.distance_and_normal(torch.cat([left[i, rows], right[i, rows]]))
            count = int(rows.sum())
            d_l[i, rows], d_r[i, rows] = d[:count], d[count:]
            n_l[i, rows], n_r[i, rows] = n[:count], n[count:]
    cos = torch.nn.functional.cosine_similarity
    terms = {
        "pcr_antipodal": 0.5 * (1 - cos(right - left, n_r, dim=-1))
        + 0.5 * (1 - cos(left - right, n_l, dim=-1)),
        "pcr_collision": torch.relu(cfg.collision_m - d_l) + torch.relu(cfg.collision_m - d_r),
        "pcr_surface": torch.relu(d_l - cfg.surface_m) + torch.relu(d_r - cfg.surface_m),
    }
    s_norm = (score - score.min()) / (score.max() - score.min() + _EPS)
    mask = targets.grasp_mask.any(dim=2).float() * s_norm
    out_terms = {k: ((v * mask).sum(dim=1) / (mask.sum(dim=1) + _EPS)).mean() for k, v in terms.items()}
    enabled = [
        ("pcr_antipodal", cfg.antipodal),
        ("pcr_collision", cfg.collision),
        ("pcr_surface", cfg.surface),
    ]
    out_terms["pcr"] = sum((out_terms[k] for k, on in enabled if on), torch.zeros((), dtype=score.dtype))
    return out_terms
