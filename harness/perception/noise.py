"""Depth-sensor noise models, chosen by name and driven by a caller-owned numpy Generator.

Every model maps a depth image (H, W) in metres, invalid pixels `INVALID_DEPTH_M`, to a new
float32 image of the same shape. Invalid input stays invalid; valid input stays valid, finite
and >= `MIN_VALID_DEPTH_M` unless the model drops it out (set to `INVALID_DEPTH_M`). The same
generator state gives the same output, so trials are reproducible from their seed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar, Protocol

import numpy as np
import scipy.ndimage
import skimage.transform

from harness.errors import ConfigError
from harness.perception.camera import INVALID_DEPTH_M

# Noise may push a valid pixel toward zero; it is clamped here rather than becoming invalid.
MIN_VALID_DEPTH_M = 1e-3


class DepthNoise(Protocol):
    """A depth noise model: `apply(depth_m (H, W), rng) -> (H, W) float32`."""

    name: ClassVar[str]

    def apply(self, depth_m: np.ndarray, rng: np.random.Generator) -> np.ndarray: ...


def _valid(depth_m: np.ndarray) -> np.ndarray:
    return np.isfinite(depth_m) & (depth_m > INVALID_DEPTH_M)


def _finish(noisy_m: np.ndarray, valid: np.ndarray) -> np.ndarray:
    out = np.where(valid, np.maximum(noisy_m, MIN_VALID_DEPTH_M), INVALID_DEPTH_M)
    return out.astype(np.float32)


@dataclass(frozen=True)
class NoNoise:
    """Ideal depth (VGN's evaluation setting); returns a float32 copy with invalid pixels cleaned."""

    name: ClassVar[str] = "none"

    def apply(self, depth_m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        depth = np.asarray(depth_m)
        return _finish(depth.astype(np.float64), _valid(depth))


@dataclass(frozen=True)
class DexNoise:
    """The Dex-Net / GIGA `dex` model (GIGA `utils/misc.py:apply_dex_noise`, gqcnn's config).

    One multiplicative Gamma(k, theta) factor for the whole image (mean 1, sd ~0.032), then
    with probability `gp_rate` additive Gaussian noise drawn on an (H/scale x W/scale) grid and
    bilinearly upsampled with skimage's `resize(order=1, mode="constant")` exactly as GIGA does.
    Unlike GIGA, invalid (background) pixels are left invalid instead of receiving the noise.
    """

    name: ClassVar[str] = "dex"
    gamma_shape: float = 1000.0
    gamma_scale: float = 0.001
    gp_sigma_m: float = 0.005
    gp_scale: float = 4.0
    gp_rate: float = 0.5

    def apply(self, depth_m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        depth = np.asarray(depth_m)
        valid = _valid(depth)
        noisy = np.where(valid, depth, 0.0).astype(np.float64) * rng.gamma(self.gamma_shape, self.gamma_scale)
        if rng.random() < self.gp_rate:
            h, w = depth.shape
            grid = (max(1, int(h / self.gp_scale)), max(1, int(w / self.gp_scale)))
            gp = rng.standard_normal(grid) * self.gp_sigma_m
            noisy += np.asarray(
                skimage.transform.resize(gp, (h, w), order=1, anti_aliasing=False, mode="constant")
            )
        return _finish(noisy, valid)


def depth_edges(depth_m: np.ndarray, jump_rel: float) -> np.ndarray:
    """Valid pixels next to a depth discontinuity, shape (H, W) bool.

    A pixel is an edge when a 4-neighbour differs by more than `jump_rel` times its depth, or
    is invalid: stereo matching fails at occlusion boundaries and silhouettes.
    """
    depth = np.asarray(depth_m, np.float64)
    valid = _valid(depth)
    z = np.where(valid, depth, np.nan)
    edge = np.zeros(depth.shape, bool)
    for lo, hi in (
        ((slice(None, -1), slice(None)), (slice(1, None), slice(None))),
        ((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
    ):
        za, zb = z[lo], z[hi]
        # Relative to the nearer side; a NaN (invalid) neighbour fails the test, so it counts.
        jump = ~(np.abs(za - zb) <= jump_rel * np.fmin(za, zb))
        edge[lo] |= jump
        edge[hi] |= jump
    return edge & valid


@dataclass(frozen=True)
class RealSenseNoise:
    """RealSense D435-like depth: axial noise growing with z², edge dropouts, 1 mm steps.

    sigma(z) = sigma_floor_m + sigma_quad_per_m * z². The z² term is Intel's stereo RMS model
    (Grunnet-Jepsen et al., "Tuning depth cameras for best performance", Intel RealSense
    white paper, 2019: RMS = z² * subpixel / (focal_px * baseline)) with subpixel 0.08,
    baseline 50 mm and focal 674 px (D435 depth at 1280 x 720, HFOV 87°): 0.08 / (674 *
    0.05 m) = 2.4e-3 per metre. The 0.3 mm floor stands for the residual error at close range.
    That gives sigma = 0.9 mm at 0.5 m and 2.7 mm at 1 m, in line with Ahn et al. (2019,
    "Analysis and noise modeling of the Intel RealSense D435 for mobile robots"). Noise is
    drawn independently per pixel (the real sensor's is spatially correlated by its matching
    window). Pixels at depth discontinuities (`depth_edges` on the clean input, dilated to
    `edge_width_px`) and a random `dropout_rate` fraction become invalid; depth is then
    quantised to `quantum_m` (the D435's default depth unit is 1 mm).
    """

    name: ClassVar[str] = "realsense"
    sigma_floor_m: float = 3e-4
    sigma_quad_per_m: float = 2.4e-3
    edge_jump_rel: float = 0.02
    edge_width_px: int = 1
    dropout_rate: float = 0.002
    quantum_m: float = 1e-3

    def sigma_m(self, depth_m: np.ndarray) -> np.ndarray:
        """Axial noise standard deviation at each depth, same shape as `depth_m`."""
        return self.sigma_floor_m + self.sigma_quad_per_m * np.square(depth_m)

    def apply(self, depth_m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        depth = np.asarray(depth_m, np.float64)
        valid = _valid(depth)
        clean = np.where(valid, depth, 0.0)
        noisy = clean + rng.standard_normal(depth.shape) * self.sigma_m(clean)
        noisy = np.maximum(np.round(noisy / self.quantum_m), 1.0) * self.quantum_m
        dropped = depth_edges(depth, self.edge_jump_rel)
        if self.edge_width_px > 1:
            dropped = np.asarray(
                scipy.ndimage.binary_dilation(dropped, iterations=self.edge_width_px - 1), bool
            )
        dropped |= rng.random(depth.shape) < self.dropout_rate
        return _finish(noisy, valid & ~dropped)


NOISE_MODELS: Mapping[str, Callable[[], DepthNoise]] = MappingProxyType(
    {"none": NoNoise, "dex": DexNoise, "realsense": RealSenseNoise}
)


def get_noise_model(name: str) -> DepthNoise:
    """The noise model registered under `name` with its default parameters."""
    try:
        return NOISE_MODELS[name]()
    except KeyError:
        raise ConfigError(f"noise model {name!r} is not one of: {', '.join(sorted(NOISE_MODELS))}") from None
