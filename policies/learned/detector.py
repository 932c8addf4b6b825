"""The 6-DoF grasp detector (method facts 3.2): graspable points, seeds, approach, cylinder grasps.

Per point: objectness (2 logits) and graspness. Seeds: object points with graspness above the
threshold, spread by farthest-point sampling. Per seed: a regressed view vector v (approach = -v),
four cylinders along the approach (radius r_i, reaching hmax = depth i), a fused feature, and per
depth a score, the in-plane angle as (sin 2a, cos 2a) and a width. The authors' operation head is
applied per (seed, depth) to features repeated over depths; here it reads the fused seed feature
and emits all depths at once (the same information, one pass). The tolerance head is not built:
no loss or decode step of the method uses it. Stages are marked with `record_function`, so the
inference benchmark can say where the time goes.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn
from torch.profiler import record_function

from policies.learned.backbone import PointVoxelBackbone
from policies.learned.config import NETWORK_MAX_WIDTH_M, DetectorConfig
from policies.learned.grouping import (
    ball_neighbours,
    crop_prefixes,
    cylinder_ball_sq,
    cylinder_crop,
    farthest_point_sample,
)
from policies.learned.layers import PointwiseMLP, pointwise_head
from policies.learned.rotation import approach_angle_to_matrix

# Operation-head outputs per depth: score, sin 2a, cos 2a, width.
_OPERATION = 4


@dataclass
class DetectorOutput:
    """What one forward pass predicts, B clouds of N points, M seeds, D depths.

    objectness (B, 2, N) logits; graspness (B, N); seed_index (B, M) into the input points;
    seed_xyz (B, M, 3); seed_graspness (B, M); view (B, M, 3) the regressed view vector;
    crop_rotation (B, M, 3, 3) the frame the cylinders were cut in; score, sin2, cos2, width
    (B, M, D), width in metres (sigmoid x 0.1).
    """

    objectness: torch.Tensor
    graspness: torch.Tensor
    seed_index: torch.Tensor
    seed_xyz: torch.Tensor
    seed_graspness: torch.Tensor
    view: torch.Tensor
    crop_rotation: torch.Tensor
    score: torch.Tensor
    sin2: torch.Tensor
    cos2: torch.Tensor
    width: torch.Tensor

    @property
    def angle(self) -> torch.Tensor:
        """(B, M, D) in-plane angle in [0, pi): atan2(sin 2a, cos 2a) / 2."""
        return torch.remainder(0.5 * torch.atan2(self.sin2, self.cos2), torch.pi)


@dataclass
class SeedStage:
    """The first stage's results: the input points (B, N, 3), objectness (B, 2, N), graspness
    (B, N), seed_index (B, M), seed_xyz (B, M, 3), seed_features (B, M, F) and view (B, M, 3)."""

    points: torch.Tensor
    objectness: torch.Tensor
    graspness: torch.Tensor
    seed_index: torch.Tensor
    seed_xyz: torch.Tensor
    seed_features: torch.Tensor
    view: torch.Tensor


class GraspDetector(nn.Module):
    """points (B, N, 3) and normals (B, N, 3), in random order -> `DetectorOutput`."""

    def __init__(self, config: DetectorConfig | None = None) -> None:
        super().__init__()
        cfg = self.config = config or DetectorConfig()
        f = cfg.feature_dim
        self.backbone = PointVoxelBackbone(cfg)
        self.graspable = pointwise_head(f, (f,), 3)
        self.approach = pointwise_head(f, (f,), 3)
        self.crops = nn.ModuleList(PointwiseMLP((3, *cfg.crop_mlp)) for _ in cfg.crop_radii_m)
        self.crop_fuse = nn.Linear(len(cfg.crop_radii_m) * cfg.crop_mlp[-1], f)
        self.gate = nn.Sequential(nn.Linear(f, f), nn.Sigmoid())
        self.operation = pointwise_head(f, (128, 128), _OPERATION * len(cfg.depths_m))

    def seeds(self, points: torch.Tensor, objectness: torch.Tensor, graspness: torch.Tensor) -> torch.Tensor:
        """(B, M) seed indices: FPS over graspable object points (all object points, or all points,
        where too few pass)."""
        is_object = objectness.argmax(dim=1) == 1
        graspable = is_object & (graspness > self.config.graspness_threshold)
        return farthest_point_sample(points, graspable, self.config.n_seeds, self.config.fps_pool)

    def seed_stage(self, points: torch.Tensor, normals: torch.Tensor) -> SeedStage:
        """Backbone, graspable head, seeds and their regressed views."""
        with record_function("detector.backbone"):
            features = self.backbone(points, normals)  # (B, N, F)
        with record_function("detector.graspable"):
            graspable = self.graspable(features)  # (B, N, 3)
        objectness, graspness = graspable[..., :2].transpose(1, 2), graspable[..., 2]
        with record_function("detector.seeds"):
            seed_index = self.seeds(points.detach(), objectness.detach(), graspness.detach())
        gather = seed_index[..., None].expand(-1, -1, features.shape[2])
        seed_features = torch.gather(features, 1, gather)  # (B, M, F)
        seed_xyz = torch.gather(points, 1, seed_index[..., None].expand(-1, -1, 3))
        with record_function("detector.view"):
            view = self.approach(seed_features)  # (B, M, 3)
        return SeedStage(points, objectness, graspness, seed_index, seed_xyz, seed_features, view)

    def grasp_stage(self, stage: SeedStage, crop_views: torch.Tensor | None = None) -> DetectorOutput:
        """Cylinders along `crop_views` (B, M, 3) (training: the matched template views, as the
        authors do) or along the predicted views, and the per-depth operation head."""
        cfg = self.config
        points, seed_xyz, seed_features = stage.points, stage.seed_xyz, stage.seed_features
        b, m = stage.seed_index.shape
        along = (crop_views if crop_views is not None else stage.view).detach()
        rotation = approach_angle_to_matrix(-along, torch.zeros_like(along[..., 0]))
        pooled = []
        prefixes = crop_prefixes(points.shape[1], cfg.crop_radii_m, cfg.crop_prefix_factor)
        balls = [
            cylinder_ball_sq(r, cfg.crop_hmin_m, d)
            for r, d in zip(cfg.crop_radii_m, cfg.depths_m, strict=True)
        ]
        with record_function("detector.crop_neighbours"):
            pairs = ball_neighbours(seed_xyz.detach(), points.detach(), balls, prefixes)
        for mlp, radius, depth, scale_pairs in zip(
            self.crops, cfg.crop_radii_m, cfg.depths_m, pairs, strict=True
        ):
            with record_function("detector.crop_group"):
                crop = cylinder_crop(points.detach(), seed_xyz.detach(), rotation, scale_pairs, radius,
                                     cfg.crop_hmin_m, depth, cfg.crop_samples)  # fmt: skip
            with record_function("detector.crop_mlp"):
                pooled.append(mlp(crop).amax(dim=2))  # (B, M, C)
        with record_function("detector.operation"):
            fused = self.crop_fuse(torch.cat(pooled, dim=-1)) + self.gate(seed_features) * seed_features
            ops = self.operation(fused).reshape(b, m, len(cfg.depths_m), _OPERATION)
        return DetectorOutput(
            objectness=stage.objectness,
            graspness=stage.graspness,
            seed_index=stage.seed_index,
            seed_xyz=seed_xyz,
            seed_graspness=torch.gather(stage.graspness, 1, stage.seed_index),
            view=stage.view,
            crop_rotation=rotation,
            score=ops[..., 0],
            sin2=torch.tanh(ops[..., 1]),
            cos2=torch.tanh(ops[..., 2]),
            width=torch.sigmoid(ops[..., 3]) * NETWORK_MAX_WIDTH_M,
        )

    def forward(
        self, points: torch.Tensor, normals: torch.Tensor, crop_views: torch.Tensor | None = None
    ) -> DetectorOutput:
        """Both stages; `crop_views` as `grasp_stage` (it must match the seeds this pass picks)."""
        return self.grasp_stage(self.seed_stage(points, normals), crop_views)
