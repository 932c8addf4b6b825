"""Noise models: GIGA's `dex` statistics, the D435-like band, dropouts, quantisation, seeding."""

from __future__ import annotations

import numpy as np
import pytest

from harness.errors import ConfigError
from harness.perception.camera import INVALID_DEPTH_M
from harness.perception.noise import (
    MIN_VALID_DEPTH_M,
    NOISE_MODELS,
    DexNoise,
    RealSenseNoise,
    depth_edges,
    get_noise_model,
)

GAMMA_SD = np.sqrt(1000) * 0.001  # Gamma(k=1000, theta=0.001): sd 0.0316
N_IMAGES = 2000
# Bilinear upsampling of i.i.d. 5 mm samples on a 4x coarser grid leaves ~0.66 of the sd.
GP_PIXEL_SD_BAND_M = (2.5e-3, 4.5e-3)


def test_registry_lists_valid_names() -> None:
    assert set(NOISE_MODELS) == {"none", "dex", "realsense"}
    for name in NOISE_MODELS:
        assert get_noise_model(name).name == name
    with pytest.raises(ConfigError, match="dex, none, realsense"):
        get_noise_model("kinect")


def test_dex_matches_giga_statistics() -> None:
    rng = np.random.default_rng(12345)
    clean = np.full((32, 32), 1.0, np.float32)
    noise = DexNoise()
    images = np.stack([noise.apply(clean, rng) for _ in range(N_IMAGES)])
    ratio = images.mean(axis=(1, 2)) / clean.mean()
    assert ratio.mean() == pytest.approx(1.0, abs=0.003)
    assert ratio.std() == pytest.approx(GAMMA_SD, rel=0.06)
    within = images.std(axis=(1, 2))
    with_gp = within > 1e-5  # without the GP term an image is one scaled constant
    assert with_gp.mean() == pytest.approx(0.5, abs=0.04)
    lo, hi = GP_PIXEL_SD_BAND_M
    assert lo < within[with_gp].mean() < hi


def test_realsense_std_in_documented_band() -> None:
    noise = RealSenseNoise()
    assert float(noise.sigma_m(np.array(0.5))) == pytest.approx(0.9e-3, abs=0.15e-3)
    rng = np.random.default_rng(7)
    for depth_m, (lo, hi) in ((1.0, (2.5e-3, 3.0e-3)), (0.5, (0.75e-3, 1.1e-3))):
        out = noise.apply(np.full((200, 200), depth_m, np.float32), rng)
        valid = out != INVALID_DEPTH_M
        assert valid.mean() == pytest.approx(1.0 - noise.dropout_rate, abs=0.002)
        assert abs(out[valid].mean() - depth_m) < 2e-4
        assert lo < out[valid].std() < hi


def test_realsense_quantises_to_millimetres() -> None:
    out = RealSenseNoise().apply(np.full((64, 64), 0.7234, np.float32), np.random.default_rng(1))
    mm = out[out != INVALID_DEPTH_M].astype(np.float64) * 1000.0
    np.testing.assert_allclose(mm, np.round(mm), atol=1e-3)


def test_realsense_drops_depth_edges() -> None:
    depth = np.full((40, 60), 1.0, np.float32)
    depth[:, :30] = 0.6  # a step: foreground on the left
    depth[:5, 40:45] = INVALID_DEPTH_M  # a hole: its rim is an edge too
    edges = depth_edges(depth, jump_rel=0.02)
    assert edges[:, 29].all() and edges[:, 30].all()
    assert edges[5, 40:45].all() and edges[:5, 39].all() and edges[:5, 45].all()
    assert edges.sum() == 40 * 2 + 5 + 5 + 5
    out = RealSenseNoise(dropout_rate=0.0).apply(depth, np.random.default_rng(3))
    np.testing.assert_array_equal(out == INVALID_DEPTH_M, edges | (depth == INVALID_DEPTH_M))


def test_tilted_plane_is_not_an_edge() -> None:
    # A 60° slope at 1 m steps ~3 mm per pixel, far below the 2 % jump threshold.
    depth = (1.0 + 0.003 * np.arange(50))[None, :].repeat(20, axis=0)
    assert not depth_edges(depth, jump_rel=0.02).any()


@pytest.mark.parametrize("name", sorted(NOISE_MODELS))
def test_same_seed_same_depth(name: str) -> None:
    depth = np.linspace(0.3, 1.2, 48 * 64, dtype=np.float32).reshape(48, 64)
    model = get_noise_model(name)
    a = model.apply(depth, np.random.default_rng(42))
    b = model.apply(depth, np.random.default_rng(42))
    np.testing.assert_array_equal(a, b)
    if name != "none":
        assert not np.array_equal(a, model.apply(depth, np.random.default_rng(43)))


@pytest.mark.parametrize("name", sorted(NOISE_MODELS))
def test_valid_stays_positive_invalid_stays_invalid(name: str) -> None:
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.0005, 0.01, (48, 64)).astype(np.float32)  # near zero: noise could go negative
    depth[::7, ::5] = INVALID_DEPTH_M
    depth[3, 4] = np.nan
    model = get_noise_model(name)
    for _ in range(20):
        out = model.apply(depth, rng)
        assert out.dtype == np.float32 and np.isfinite(out).all()
        invalid_in = ~(depth > 0)
        assert (out[invalid_in] == INVALID_DEPTH_M).all()
        kept = out[~invalid_in]
        assert ((kept == INVALID_DEPTH_M) | (kept >= MIN_VALID_DEPTH_M)).all()
        if name != "realsense":  # only realsense drops pixels out
            assert (kept >= MIN_VALID_DEPTH_M).all()
