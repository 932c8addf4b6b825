"""Shared test fixtures: an asset cache that persists between runs, and small meshes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import trimesh

from harness.headless import configure_gl

# The harness's own GL choice (the user's MUJOCO_GL, else EGL or OSMesa without a display), as
# `import harness` makes it; explicit here because pytest imports the conftest files of the paths
# it is given before its configure hooks run, and those may import mujoco.
configure_gl()

SHARED_OBJECTS = Path(__file__).resolve().parents[1].parent / "shared" / "objects"


def pytest_configure(config: pytest.Config) -> None:
    # Tests build real assets; reuse them across runs unless the caller chose a cache.
    if "GRASPBENCH_CACHE" not in os.environ and getattr(config, "cache", None) is not None:
        os.environ["GRASPBENCH_CACHE"] = str(config.cache.mkdir("graspbench-assets"))


@pytest.fixture
def box_mesh() -> trimesh.Trimesh:
    """A 4 x 6 x 10 cm box."""
    return trimesh.creation.box((0.04, 0.06, 0.10))


@pytest.fixture
def shared_objects() -> Path:
    if not SHARED_OBJECTS.is_dir():
        pytest.skip(f"real meshes not available: {SHARED_OBJECTS} is absent")
    return SHARED_OBJECTS
