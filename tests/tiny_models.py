"""Learned-model configs small enough for a test to build, train and run in seconds."""

from __future__ import annotations

from policies.learned.config import DetectorConfig

TINY_DETECTOR = DetectorConfig(
    n_points=1024,
    voxel_m=0.03,
    grid_shape=(16, 16, 8),
    unet_channels=(8, 16),
    point_channels=(8, 16),
    feature_dim=16,
    n_seeds=32,
    fps_pool=256,
    crop_samples=8,
    crop_mlp=(8, 16),
)
