"""Env test fixtures: tiny assets (see tests/tiny_assets.py), a small observation, and skips naming the
reason where GL or the Menagerie models are missing."""

from __future__ import annotations

import pytest
import trimesh
from tiny_assets import CUBE_M, TinyAsset, tiny_asset

from harness.errors import MenagerieError
from harness.perception.camera import CameraIntrinsics
from harness.perception.observation import ObservationConfig
from harness.perception.render import probe_gl
from harness.sim.robot import ROBOTIQ_ENTRY, ROBOTIQ_ROBOT, UR10E_ENTRY, UR10E_ROBOT, load_menagerie


@pytest.fixture(scope="session")
def cubes() -> tuple[TinyAsset, ...]:
    """Three 5 cm cubes under different names (clutter needs distinct assets)."""
    return tuple(tiny_asset(f"cube_{c}", trimesh.creation.box((CUBE_M,) * 3)) for c in "abc")


@pytest.fixture(scope="session")
def small_obs() -> ObservationConfig:
    """160 x 120 single view, 512-point cloud: enough to check everything, fast to render."""
    return ObservationConfig(intrinsics=CameraIntrinsics().scaled(160, 120), max_points=512)


@pytest.fixture(scope="session")
def sim_ready() -> None:
    """Skip, with the reason, without an offscreen GL context or the UR10e and 2F-85 models."""
    reason = probe_gl()
    if reason is not None:
        pytest.skip(reason)
    try:
        load_menagerie(UR10E_ROBOT, UR10E_ENTRY)
        load_menagerie(ROBOTIQ_ROBOT, ROBOTIQ_ENTRY)
    except MenagerieError as exc:
        pytest.skip(str(exc))
