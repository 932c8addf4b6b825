"""Mass properties come from the real solid, and wrong units are caught."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from harness.assets.physics import mass_properties
from harness.errors import AssetError


def test_box_mass_and_inertia_exact(box_mesh: trimesh.Trimesh) -> None:
    p = mass_properties(box_mesh, "box", density_kg_m3=1000.0)
    mass = 1000.0 * 0.04 * 0.06 * 0.10
    assert p.mass_kg == pytest.approx(mass, rel=1e-9)
    expected = mass / 12.0 * np.array([0.06**2 + 0.10**2, 0.04**2 + 0.10**2, 0.04**2 + 0.06**2])
    assert np.allclose(np.diag(p.inertia_matrix), expected, rtol=1e-9)
    assert np.allclose(p.com_m, 0.0, atol=1e-12)


def test_cylinder_volume_within_two_percent() -> None:
    cyl = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=128)
    p = mass_properties(cyl, "can", density_kg_m3=1000.0)
    assert p.mass_kg == pytest.approx(1000.0 * np.pi * 0.03**2 * 0.1, rel=0.02)


def test_bowl_mass_is_not_its_hull_mass() -> None:
    outer = trimesh.creation.icosphere(subdivisions=3, radius=0.08)
    inner = trimesh.creation.icosphere(subdivisions=3, radius=0.075)
    cutter = trimesh.creation.box((0.3, 0.3, 0.3))
    cutter.apply_translation((0, 0, 0.15))
    shell = trimesh.boolean.difference([outer, inner], engine="manifold")
    bowl = trimesh.boolean.difference([shell, cutter], engine="manifold")
    p = mass_properties(bowl, "bowl", density_kg_m3=1000.0)
    assert p.mass_kg == pytest.approx(1000.0 * bowl.volume, rel=1e-9)
    assert bowl.convex_hull.volume / bowl.volume > 5  # what the hull default would have done


def test_given_mass_sets_density(box_mesh: trimesh.Trimesh) -> None:
    p = mass_properties(box_mesh, "box", density_kg_m3=None, mass_kg=0.3)
    assert p.mass_kg == pytest.approx(0.3)
    assert p.density_kg_m3 == pytest.approx(0.3 / box_mesh.volume)


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"density_kg_m3": 0.8}, r"g/cm\^3.*800"),
        ({"density_kg_m3": -1.0}, "not a positive"),
        ({"density_kg_m3": 1e6}, "tungsten"),
        ({"density_kg_m3": None, "mass_kg": 350.0}, "grams"),
        ({"density_kg_m3": 500.0, "friction": 0.0}, "friction"),
        ({"density_kg_m3": None}, "neither a density nor a mass"),
    ],
)
def test_wrong_units_refused(box_mesh: trimesh.Trimesh, kwargs: dict, pattern: str) -> None:
    with pytest.raises(AssetError, match=pattern):
        mass_properties(box_mesh, "box.obj", **kwargs)


def test_fullinertia_order(box_mesh: trimesh.Trimesh) -> None:
    p = mass_properties(box_mesh, "box", density_kg_m3=1000.0)
    ixx, iyy, izz, ixy, ixz, iyz = p.fullinertia()
    i = p.inertia_matrix
    assert (ixx, iyy, izz, ixy, ixz, iyz) == (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
