"""Shared test fixtures: an asset cache that persists between runs, and small meshes."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest
import trimesh

from harness.errors import MenagerieError
from harness.headless import configure_gl
from harness.sim.robot import ROBOTIQ_ENTRY, ROBOTIQ_ROBOT, UR10E_ENTRY, UR10E_ROBOT, load_menagerie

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


@pytest.fixture(scope="session")
def stroke_memo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One folder of `realworld` stroke-fit verdicts for the whole session (each takes ~0.3 s)."""
    return tmp_path_factory.mktemp("stroke_fit")


@pytest.fixture
def shared_objects() -> Path:
    if not SHARED_OBJECTS.is_dir():
        pytest.skip(f"real meshes not available: {SHARED_OBJECTS} is absent")
    return SHARED_OBJECTS


@pytest.fixture(scope="session")
def small_split(tmp_path_factory: pytest.TempPathFactory) -> tuple[Any, Path]:
    """(config, folder) of a two-scene `seen` split of the first three realworld objects (a pile and a
    packed scene) with light labels and a small cloud, made once for the datagen and AP tests."""
    from harness.datagen.generate import DatagenConfig  # noqa: PLC0415 (mujoco after configure_gl)
    from harness.datagen.plan import SplitPlan  # noqa: PLC0415
    from harness.datagen.split import run_split  # noqa: PLC0415
    from harness.labels.object_labels import LabelConfig  # noqa: PLC0415
    from harness.perception.observation import ObservationConfig  # noqa: PLC0415

    config = DatagenConfig(
        plan=SplitPlan(split="seen", scenes=2, seed=5, isolated_share=0.34, max_objects=3),
        object_set="realworld",
        observation=ObservationConfig(mode="fused", n_views=3, max_points=3000),
        labels=LabelConfig(n_points=12),
        objects_limit=3,
    )
    out = tmp_path_factory.mktemp("split") / "seen"
    result = run_split(config, out, workers=1)
    assert not result.failed and len(result.generated) == 2, result.failed
    return config, out


@pytest.fixture(scope="session")
def menagerie() -> None:
    """Skip, with the reason, where the UR10e and 2F-85 models cannot be loaded."""
    try:
        load_menagerie(UR10E_ROBOT, UR10E_ENTRY)
        load_menagerie(ROBOTIQ_ROBOT, ROBOTIQ_ENTRY)
    except MenagerieError as exc:
        pytest.skip(str(exc))
