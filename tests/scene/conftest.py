"""Fixtures for scene tests: tiny assets (see tests/tiny_assets.py) and the Menagerie check."""

from __future__ import annotations

import pytest
import trimesh
from tiny_assets import TinyAsset, tiny_asset


@pytest.fixture(scope="session")
def box_asset() -> TinyAsset:
    """A 4 x 6 x 10 cm box."""
    return tiny_asset("box", trimesh.creation.box((0.04, 0.06, 0.10)))


@pytest.fixture(scope="session")
def five_assets() -> list[TinyAsset]:
    """Five distinct small convex objects: three boxes and two cylinders (5-8 cm)."""
    return [
        tiny_asset("box_a", trimesh.creation.box((0.05, 0.05, 0.05))),
        tiny_asset("box_b", trimesh.creation.box((0.04, 0.06, 0.08))),
        tiny_asset("box_c", trimesh.creation.box((0.03, 0.05, 0.07))),
        tiny_asset("cyl_a", trimesh.creation.cylinder(radius=0.025, height=0.07, sections=16)),
        tiny_asset("cyl_b", trimesh.creation.cylinder(radius=0.02, height=0.08, sections=16)),
    ]
