"""Session fixtures for the executor tests: the test objects (built once) and the arm's IK."""

from __future__ import annotations

import pytest
import trimesh
from execution_scenes import (
    BOX_M,
    BOX_MASS_KG,
    CYLINDER_HEIGHT_M,
    CYLINDER_MASS_KG,
    CYLINDER_RADIUS_M,
    CYLINDER_SECTIONS,
    build_asset,
)

from harness.assets.asset import ObjectAsset
from harness.execution.ik import ArmIK
from harness.scene.build import robot_handles
from harness.scene.spec import SceneSpec
from harness.sim.robot import ArmHandles


@pytest.fixture(scope="session")
def box(tmp_path_factory: pytest.TempPathFactory) -> ObjectAsset:
    """A 5 x 5 x 8 cm, 0.2 kg box."""
    return build_asset(tmp_path_factory.mktemp("box"), trimesh.creation.box(BOX_M), "box", BOX_MASS_KG)


@pytest.fixture(scope="session")
def cylinder(tmp_path_factory: pytest.TempPathFactory) -> ObjectAsset:
    """A 0.5 kg cylinder, r 3 cm, h 10 cm (a heavy can)."""
    mesh = trimesh.creation.cylinder(
        radius=CYLINDER_RADIUS_M, height=CYLINDER_HEIGHT_M, sections=CYLINDER_SECTIONS
    )
    return build_asset(tmp_path_factory.mktemp("cylinder"), mesh, "cylinder", CYLINDER_MASS_KG)


@pytest.fixture(scope="session")
def ik() -> ArmIK:
    handles = robot_handles(SceneSpec(objects=()))
    assert isinstance(handles, ArmHandles)
    return ArmIK(handles.config)
