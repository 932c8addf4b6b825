"""SceneSpec, PlacedObject and Cell: validation and the JSON round trip."""

from __future__ import annotations

import numpy as np
import pytest

from harness.scene.spec import Cell, PlacedObject, SceneError, SceneSpec


def _placed(name: str, x: float = 0.0) -> PlacedObject:
    tf = np.eye(4)
    tf[0, 3] = x
    return PlacedObject.from_transform(name, "box", tf)


def test_json_round_trip_is_exact() -> None:
    scene = SceneSpec(objects=(_placed("a", 0.1), _placed("b", -0.05)), robot="floating", seed=3)
    assert SceneSpec.from_json(scene.to_json()) == scene
    assert hash(scene) == hash(SceneSpec.from_json(scene.to_json()))


def test_instance_names_must_be_unique_and_robot_known() -> None:
    with pytest.raises(SceneError, match="unique"):
        SceneSpec(objects=(_placed("a"), _placed("a", 0.1)))
    with pytest.raises(SceneError, match="robot"):
        SceneSpec(objects=(), robot="panda")  # type: ignore[arg-type]
    with pytest.raises(SceneError, match="'/'"):
        _placed("a/b")


def test_poses_must_be_rigid() -> None:
    bad = np.eye(4)
    bad[:3, :3] *= 2.0
    with pytest.raises(SceneError, match="rigid"):
        PlacedObject("a", "box", tuple(tuple(r) for r in bad))
    # from_transform absorbs float32 round-off.
    noisy = np.eye(4, dtype=np.float32) + np.float32(1e-7)
    noisy[3] = (0, 0, 0, 1)
    PlacedObject.from_transform("a", "box", noisy)


def test_cell_validation() -> None:
    with pytest.raises(SceneError, match="does not fit"):
        Cell(table_size_m=(0.3, 0.3))
    with pytest.raises(SceneError, match="table top"):
        Cell(table_top_z_m=0.75)
    raised = Cell(table_top_z_m=0.75, workspace_low_m=(-0.2, -0.2, 0.75), workspace_high_m=(0.2, 0.2, 1.05))
    assert raised.contains(np.array([0.0, 0.0, 0.8]))
    assert not raised.contains(np.array([0.0, 0.0, 0.5]))
