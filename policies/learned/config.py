"""The detector's architecture and decoding settings (method facts 3.2), one frozen dataclass.

Where a number differs from the authors' it is for this CPU, and the field says so; the weights'
model card records the config they were trained with, and loading checks it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

# GraspNet's label depths (method facts 1.1): one operation-head output per depth.
GRASPNET_DEPTHS_M = (0.01, 0.02, 0.03, 0.04)
# The network's width output is sigmoid x this (GraspNet's GRASP_MAX_WIDTH).
NETWORK_MAX_WIDTH_M = 0.1


@dataclass(frozen=True)
class DetectorConfig:
    """Attributes:
    n_points: points fed to the network, sampled at random from the fused cloud (the authors: 20,000).
    voxel_m, grid_shape: the voxel branch's dense grid, centred on the cloud's bounding box (7.5 mm
        over 0.48 x 0.48 x 0.30 m; the authors' MinkUNet18 uses sparse 5 mm voxels).
    unet_channels: channels per U-Net level (3 stride-2 levels below the first).
    point_channels: the point branch's shared MLP.
    feature_dim: per-point feature size (the authors: 256).
    graspness_threshold: seeds are object points whose predicted graspness exceeds this (0.1).
    n_seeds: seeds kept by farthest-point sampling (1024).
    fps_pool: FPS runs over the first this many graspable points of the randomly ordered cloud.
    crop_radii_m, crop_hmin_m, depths_m: the multi-scale cylinders (radius i with hmax = depth i).
    crop_samples: points per cylinder, padded by repeating the first (the authors: 64; GSNet: 16).
    crop_prefix_factor: scale i groups from the first N * min(1, factor * (r0 / r_i)^2) points of
        the randomly ordered cloud, so wide cylinders do not examine every point (see grouping).
    crop_mlp: the cylinders' shared MLP (the authors: 3-64-128-256).
    decode_width_factor: width = clamp(factor x prediction, 0, 0.1) at decode (the authors: 1.2).
    nms_distance_m, nms_angle_deg: GraspNet NMS at decode.
    """

    n_points: int = 20_000
    voxel_m: float = 0.0075
    grid_shape: tuple[int, int, int] = (64, 64, 40)
    unet_channels: tuple[int, ...] = (8, 16, 32, 64)
    point_channels: tuple[int, ...] = (32, 64)
    feature_dim: int = 128
    graspness_threshold: float = 0.1
    n_seeds: int = 1024
    fps_pool: int = 4096
    crop_radii_m: tuple[float, ...] = (0.02, 0.04, 0.06, 0.08)
    crop_hmin_m: float = -0.02
    depths_m: tuple[float, ...] = GRASPNET_DEPTHS_M
    crop_samples: int = 32
    crop_prefix_factor: float = 0.5
    crop_mlp: tuple[int, ...] = (32, 64, 128)
    decode_width_factor: float = 1.2
    nms_distance_m: float = 0.03
    nms_angle_deg: float = 30.0

    def __post_init__(self) -> None:
        levels = len(self.unet_channels) - 1
        if any(s % (2**levels) for s in self.grid_shape):
            raise ValueError(
                f"grid_shape {self.grid_shape} must be divisible by 2^{levels} (the U-Net's levels)"
            )
        if len(self.crop_radii_m) != len(self.depths_m):
            raise ValueError("crop_radii_m and depths_m pair up one to one (a cylinder per depth)")
        if self.n_seeds < 1 or self.n_points < self.n_seeds or self.crop_samples < 1:
            raise ValueError("need 1 <= n_seeds <= n_points and crop_samples >= 1")

    def to_json(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_json(cls, value: dict[str, Any]) -> DetectorConfig:
        fields = cls.__dataclass_fields__
        unknown = sorted(set(value) - set(fields))
        if unknown:
            raise ValueError(f"unknown detector config fields {unknown}; valid: {sorted(fields)}")
        kwargs: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}
        return cls(**kwargs)
