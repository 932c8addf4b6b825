"""Objects built through MjSpec: explicit mass properties, unique names, settling on a plane."""

from __future__ import annotations

import coacd
import mujoco
import numpy as np
import pytest
import trimesh

from harness.assets.mjcf import COLLISION_GROUP_WITH_VISUAL, VISUAL_GROUP, add_object_body, object_spec
from harness.assets.physics import PhysicalProperties, mass_properties
from harness.errors import AssetError
from harness.sim.stability import check_stable

Hulls = list[tuple[np.ndarray, np.ndarray]]
BOX_SIZE_M = (0.04, 0.06, 0.1)
REL_TOL = 1e-9


def _box() -> tuple[trimesh.Trimesh, Hulls, PhysicalProperties]:
    box = trimesh.creation.box(BOX_SIZE_M)
    return box, [(box.vertices, box.faces)], mass_properties(box, "box", density_kg_m3=500.0)


@pytest.fixture(scope="module")
def bowl() -> tuple[trimesh.Trimesh, Hulls]:
    """A 10 x 10 x 5 cm open box (concave), decomposed by CoACD with fast settings."""
    outer = trimesh.creation.box((0.1, 0.1, 0.05))
    inner = trimesh.creation.box((0.09, 0.09, 0.05))
    inner.apply_translation((0.0, 0.0, 0.005))
    mesh = trimesh.boolean.difference([outer, inner], engine="manifold")
    coacd.set_log_level("error")
    parts = coacd.run_coacd(
        coacd.Mesh(mesh.vertices, mesh.faces),
        threshold=0.1,
        resolution=500,
        mcts_iterations=50,
        preprocess_mode="off",
        seed=0,
    )
    return mesh, [(np.asarray(v, dtype=np.float64), np.asarray(f)) for v, f in parts]


def _assert_mass_properties(model: mujoco.MjModel, body: str, physics: PhysicalProperties) -> None:
    body_id = model.body(body).id
    assert model.body_mass[body_id] == pytest.approx(physics.mass_kg, rel=REL_TOL)
    np.testing.assert_allclose(model.body_ipos[body_id], physics.com_m, rtol=REL_TOL, atol=1e-15)
    principal = np.linalg.eigvalsh(physics.inertia_matrix)
    np.testing.assert_allclose(np.sort(model.body_inertia[body_id]), principal, rtol=REL_TOL)


def test_box_settles_at_half_height() -> None:
    _, hulls, physics = _box()
    model = object_spec(hulls, physics, "box", pos=(0.0, 0.0, 0.051)).compile()
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 500)  # 1 s
    assert check_stable(model, data) is None
    assert data.body("box").xpos[2] == pytest.approx(BOX_SIZE_M[2] / 2, abs=1e-3)
    np.testing.assert_allclose(data.body("box").xpos[:2], 0.0, atol=1e-4)


def test_mass_comes_from_physics_not_geoms() -> None:
    tilted = trimesh.creation.box(BOX_SIZE_M)  # rotated and shifted: a full (off-diagonal) inertia
    tilted.apply_transform(trimesh.transformations.random_rotation_matrix(np.random.default_rng(0).random(3)))
    tilted.apply_translation((0.01, -0.02, 0.03))
    physics = mass_properties(tilted, "box", density_kg_m3=500.0)
    assert abs(physics.inertia_matrix[0, 1]) > 1e-7
    big = trimesh.creation.box((0.2, 0.2, 0.2))  # 8x the volume: geoms must not add or set mass
    model = object_spec([(big.vertices, big.faces)], physics, "box").compile()
    _assert_mass_properties(model, "box", physics)
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, model.body("box").iquat)
    rotation = rotation.reshape(3, 3)
    full = rotation @ np.diag(model.body("box").inertia) @ rotation.T
    np.testing.assert_allclose(full, physics.inertia_matrix, atol=1e-9 * np.abs(physics.inertia_matrix).max())


def test_concave_bowl_gets_exact_mesh_mass(bowl: tuple[trimesh.Trimesh, Hulls]) -> None:
    mesh, hulls = bowl
    assert len(hulls) > 1
    physics = mass_properties(mesh, "bowl", density_kg_m3=1000.0)
    model = object_spec(hulls, physics, "bowl").compile()
    _assert_mass_properties(model, "bowl", physics)
    hull_mass = sum(trimesh.convex.convex_hull(v).volume for v, _ in hulls) * physics.density_kg_m3
    assert abs(hull_mass - physics.mass_kg) > 0.05 * physics.mass_kg  # the hulls overfill the walls
    assert model.ngeom == 1 + len(hulls)


def test_two_instances_compile_in_one_spec() -> None:
    _, hulls, physics = _box()
    spec = mujoco.MjSpec()
    for i in range(2):
        add_object_body(
            spec, spec.worldbody, name=f"box{i}", hulls=hulls, physics=physics, pos=(0.2 * i, 0, 0.1)
        )
    model = spec.compile()
    assert model.nbody == 3 and model.njnt == 2 and model.nmesh == 2
    assert {model.geom(i).name for i in range(model.ngeom)} == {"box0/hull0", "box1/hull0"}


def test_geoms_carry_contact_parameters_and_pose() -> None:
    box, hulls, physics = _box()
    spec = mujoco.MjSpec()
    add_object_body(
        spec,
        spec.worldbody,
        name="b",
        hulls=hulls,
        physics=physics,
        pos=(0.1, 0.2, 0.3),
        quat_wxyz=(0.0, 0.0, 0.0, 1.0),
        free=False,
        visual=(box.vertices, box.faces),
    )
    model = spec.compile()
    hull, vis = model.geom("b/hull0"), model.geom("b/visual")
    assert hull.condim[0] == physics.condim
    np.testing.assert_allclose(hull.friction, physics.friction)
    assert hull.group[0] == COLLISION_GROUP_WITH_VISUAL and vis.group[0] == VISUAL_GROUP
    assert vis.contype[0] == 0 and vis.conaffinity[0] == 0
    assert model.njnt == 0
    np.testing.assert_allclose(model.body("b").pos, (0.1, 0.2, 0.3))
    np.testing.assert_allclose(model.body("b").quat, (0.0, 0.0, 0.0, 1.0))


def test_degenerate_hull_is_skipped() -> None:
    _, hulls, physics = _box()
    flat = np.array([[0, 0, 0], [0.01, 0, 0], [0, 0.01, 0], [0.01, 0.01, 0]], dtype=np.float64)
    model = object_spec([*hulls, (flat, np.zeros((0, 3), dtype=np.int64))], physics, "box").compile()
    assert model.nmesh == 1


def test_no_hulls_raises_naming_object() -> None:
    _, _, physics = _box()
    with pytest.raises(AssetError, match=r"^mug7: no convex hulls"):
        object_spec([], physics, "mug7")


def test_only_flat_hulls_raise() -> None:
    _, _, physics = _box()
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=np.float64)
    with pytest.raises(AssetError, match=r"^plate: every convex hull is flat"):
        object_spec([(flat, np.zeros((0, 3), dtype=np.int64))], physics, "plate")


def test_duplicate_name_raises_naming_object() -> None:
    _, hulls, physics = _box()
    spec = object_spec(hulls, physics, "mug")
    with pytest.raises(AssetError, match=r"^mug: names already used") as error:
        add_object_body(spec, spec.worldbody, name="mug", hulls=hulls, physics=physics)
    assert "unique" in error.value.fix
