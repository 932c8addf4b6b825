"""Stable poses: analytic candidates that MuJoCo confirms, stored as settled."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import coacd
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from harness.assets.physics import mass_properties
from harness.assets.stable_poses import (
    DOWN_TOLERANCE_DEG,
    MAX_SETTLE_TIME_S,
    StablePose,
    find_stable_poses,
    settle_on_table,
)
from harness.errors import AssetError
from harness.sim.options import SimOptions

BOX_SIZE_M = (0.04, 0.06, 0.1)
MIN_SEPARATION_DEG = 15.0


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


def _box_poses() -> tuple[StablePose, ...]:
    box = trimesh.creation.box(BOX_SIZE_M)
    physics = mass_properties(box, "box", density_kg_m3=500.0)
    return find_stable_poses(box, [(box.vertices, box.faces)], physics, source="box")


def test_box_poses_rest_on_faces() -> None:
    poses = _box_poses()
    assert len(poses) >= 3
    for a, b in itertools.combinations(poses, 2):
        assert _angle_deg(a.down_object, b.down_object) >= MIN_SEPARATION_DEG
    heights = sorted({round(p.z_m, 3) for p in poses})
    assert len(heights) == 3
    np.testing.assert_allclose(heights, [0.02, 0.03, 0.05], atol=1e-3)
    for pose in poses:
        assert pose.drift_deg < DOWN_TOLERANCE_DEG
        assert 0.0 < pose.settle_time_s < MAX_SETTLE_TIME_S
        assert pose.probability > 0.0
    assert [p.probability for p in poses] == sorted((p.probability for p in poses), reverse=True)


def test_transform_puts_box_on_table_with_com_over_origin() -> None:
    box = trimesh.creation.box(BOX_SIZE_M)
    for pose in _box_poses():
        placed = box.copy()
        placed.apply_transform(pose.transform())
        assert placed.bounds[0][2] == pytest.approx(0.0, abs=1e-3)
        np.testing.assert_allclose(placed.center_mass[:2], 0.0, atol=1e-9)


def test_json_round_trip() -> None:
    pose = _box_poses()[0]
    assert StablePose.from_json(json.loads(json.dumps(pose.to_json()))) == pose
    broken = pose.to_json() | {"rotation": [[1, 0, 0], [0, 1, 0]]}
    with pytest.raises(AssetError, match=r"^box\.json: stored rotation"):
        StablePose.from_json(broken, source="box.json")


def test_cylinder_rests_on_caps_and_side() -> None:
    cylinder = trimesh.creation.cylinder(radius=0.03, height=0.08, sections=32)
    physics = mass_properties(cylinder, "cylinder", density_kg_m3=500.0)
    poses = find_stable_poses(cylinder, [(cylinder.vertices, cylinder.faces)], physics, source="cylinder")
    axis_angles = [_angle_deg(p.down_object, np.array([0.0, 0.0, 1.0])) for p in poses]
    assert any(a < 1.0 for a in axis_angles) and any(a > 179.0 for a in axis_angles)  # both caps
    side = [p for p, a in zip(poses, axis_angles, strict=True) if abs(a - 90.0) < 1.0]
    assert side
    for pose in side:
        assert pose.z_m == pytest.approx(0.03, abs=1e-3)


@pytest.mark.parametrize(("tilt_deg", "down"), [(20.0, (0, 0, -1)), (40.0, (0, -1, 0))])
def test_tilted_box_tips_the_right_way(tilt_deg: float, down: tuple[float, float, float]) -> None:
    # Standing on its 4x6 cm face the box tips over past atan(3/5) = 31 degrees.
    box = trimesh.creation.box(BOX_SIZE_M)
    physics = mass_properties(box, "box", density_kg_m3=500.0)
    rotation = Rotation.from_euler("x", tilt_deg, degrees=True).as_matrix()
    result = settle_on_table([(box.vertices, box.faces)], physics, rotation)
    assert result.ok and result.unstable is None
    assert result.rest_time_s is not None and result.sim_time_s <= MAX_SETTLE_TIME_S + 0.01
    assert _angle_deg(result.rotation.T @ np.array([0.0, 0.0, -1.0]), np.array(down, dtype=float)) < 1.0
    # MuJoCo's default soft contact (solref timeconst 0.02 s) lets a box slamming onto its side
    # sink ~7 mm for a moment; it recovers to ~0.1 mm at rest.
    assert result.max_penetration_m < 1e-2
    assert result.position_m[2] == pytest.approx(BOX_SIZE_M[1 if tilt_deg > 31 else 2] / 2, abs=1e-3)


def test_coacd_l_shape_settles() -> None:
    l_shape = trimesh.boolean.union(
        [
            trimesh.creation.box((0.08, 0.02, 0.02)),
            trimesh.creation.box(
                (0.02, 0.02, 0.06), transform=trimesh.transformations.translation_matrix((0.03, 0, 0.04))
            ),
        ],
        engine="manifold",
    )
    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(l_shape.vertices, l_shape.faces), threshold=0.05, seed=0)
    hulls = [(np.asarray(v, dtype=np.float64), np.asarray(f)) for v, f in parts]
    physics = mass_properties(l_shape, "L", density_kg_m3=700.0)
    poses = find_stable_poses(l_shape, hulls, physics, source="L")
    assert len(poses) >= 3
    for pose in poses:
        result = settle_on_table(hulls, physics, pose.rotation_matrix)
        assert result.ok
        assert _angle_deg(result.rotation.T @ np.array([0.0, 0.0, -1.0]), pose.down_object) < 1.0


def test_nothing_confirms_raises(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # an exploding simulation makes MuJoCo write MUJOCO_LOG.TXT
    box = trimesh.creation.box(BOX_SIZE_M)
    physics = mass_properties(box, "box", density_kg_m3=500.0)
    with pytest.raises(AssetError, match=r"^crate: no stable resting pose found in MuJoCo"):
        find_stable_poses(
            box,
            [(box.vertices, box.faces)],
            physics,
            source="crate",
            options=SimOptions(timestep_s=0.2, integrator="euler"),
        )


def test_com_outside_hull_raises() -> None:
    box = trimesh.creation.box(BOX_SIZE_M)
    physics = mass_properties(box, "box", density_kg_m3=500.0)
    moved = type(physics)(**{**physics.__dict__, "com_m": (0.5, 0.0, 0.0)})
    with pytest.raises(AssetError, match=r"^box: the centre of mass is not inside"):
        find_stable_poses(box, [(box.vertices, box.faces)], moved, source="box")


def test_candidate_that_rolls_yields_the_pose_it_rolls_into() -> None:
    # trimesh sees a plain box; the collision hulls add a 15 mm bump on the -x face, so the box
    # dropped on that face rocks onto the bump and a long edge: a tilted pose trimesh never proposed.
    box = trimesh.creation.box(BOX_SIZE_M)
    shift = trimesh.transformations.translation_matrix((-0.027, 0.01, 0.0))
    bump = trimesh.creation.box((0.016, 0.01, 0.01), transform=shift)
    hulls = [(box.vertices, box.faces), (bump.vertices, bump.faces)]
    physics = mass_properties(box, "bumpy box", density_kg_m3=500.0)
    poses = find_stable_poses(box, hulls, physics, source="bumpy box", max_poses=6)
    axes = [s * np.eye(3)[i] for i in range(3) for s in (1.0, -1.0)]
    tilted = [p for p in poses if min(_angle_deg(p.down_object, a) for a in axes) > MIN_SEPARATION_DEG]
    assert len(tilted) == 1
    assert tilted[0].probability == 0.0 and tilted[0].drift_deg < DOWN_TOLERANCE_DEG
    assert all(_angle_deg(p.down_object, np.array([-1.0, 0.0, 0.0])) > MIN_SEPARATION_DEG for p in poses)
