"""Physical properties of an object: mass, centre of mass, exact inertia, contact parameters.

MuJoCo's default mesh inertia integrates the convex hull, which makes concave objects far too
heavy (a bowl comes out about 22x its real mass). We integrate the watertight mesh itself
instead and hand MuJoCo an explicit inertial, so hulls only ever serve as collision shapes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from harness.errors import AssetError

# Plausible bulk densities, kg/m^3: expanded foam to solid tungsten. Outside this a unit is wrong.
MIN_DENSITY_KG_M3 = 10.0
MAX_DENSITY_KG_M3 = 20000.0
# Masses a 2F-85 could conceivably lift (its payload is 5 kg); beyond that a unit is wrong.
MIN_MASS_KG = 1e-4
MAX_MASS_KG = 10.0
# Coulomb friction between plastic/rubber finger pads and household objects.
DEFAULT_SLIDING_FRICTION = 1.0
# Torsional and rolling friction, metres: torsional resists rotation about the pad normal,
# which is what keeps off-centre grasps from pivoting (condim 4).
DEFAULT_TORSIONAL_FRICTION_M = 0.005
DEFAULT_ROLLING_FRICTION_M = 0.0001
# condim 4: tangential + torsional friction; what a two-finger pinch needs (no rolling term).
GRASP_CONDIM = 4
MAX_SLIDING_FRICTION = 3.0


@dataclass(frozen=True)
class PhysicalProperties:
    """Mass properties in the object (mesh) frame and contact parameters.

    Attributes:
        mass_kg: total mass.
        com_m: centre of mass, shape (3,), object frame.
        inertia_kg_m2: inertia tensor about the centre of mass, shape (3, 3), object-frame axes.
        friction: MuJoCo geom friction (sliding, torsional_m, rolling_m).
        condim: MuJoCo contact dimensionality for the object's collision geoms.
        density_kg_m3: the bulk density the mass came from (mass / volume when mass was given).
    """

    mass_kg: float
    com_m: tuple[float, float, float]
    inertia_kg_m2: tuple[tuple[float, ...], ...]
    friction: tuple[float, float, float]
    condim: int
    density_kg_m3: float

    @property
    def inertia_matrix(self) -> np.ndarray:
        """Inertia about the COM as a (3, 3) float64 array."""
        return np.asarray(self.inertia_kg_m2, dtype=np.float64)

    def fullinertia(self) -> list[float]:
        """MuJoCo `fullinertia` order: ixx, iyy, izz, ixy, ixz, iyz."""
        i = self.inertia_matrix
        return [
            float(i[0, 0]),
            float(i[1, 1]),
            float(i[2, 2]),
            float(i[0, 1]),
            float(i[0, 2]),
            float(i[1, 2]),
        ]


def check_density(density_kg_m3: float, source: str) -> None:
    """Refuse densities that are not physical, with a unit hint (g/cm^3 is the usual slip)."""
    if not np.isfinite(density_kg_m3) or density_kg_m3 <= 0:
        raise AssetError(
            source, f"density {density_kg_m3} is not a positive number", "pass --density in kg/m^3"
        )
    if density_kg_m3 < MIN_DENSITY_KG_M3:
        raise AssetError(
            source,
            f"density {density_kg_m3:g} kg/m^3 is below any solid (looks like g/cm^3)",
            f"pass --density in kg/m^3, e.g. {density_kg_m3 * 1000:g}",
        )
    if density_kg_m3 > MAX_DENSITY_KG_M3:
        raise AssetError(
            source, f"density {density_kg_m3:g} kg/m^3 is denser than tungsten", "pass --density in kg/m^3"
        )


def check_mass(mass_kg: float, source: str) -> None:
    """Refuse masses outside what a parallel gripper benchmark can mean (grams are the usual slip)."""
    if not np.isfinite(mass_kg) or mass_kg <= 0:
        raise AssetError(source, f"mass {mass_kg} is not a positive number", "pass --mass in kg")
    if mass_kg < MIN_MASS_KG or mass_kg > MAX_MASS_KG:
        hint = f", e.g. {mass_kg / 1000:g} if you meant grams" if mass_kg > MAX_MASS_KG else ""
        raise AssetError(
            source,
            f"mass {mass_kg:g} kg is outside [{MIN_MASS_KG:g}, {MAX_MASS_KG:g}] kg",
            f"pass --mass in kg{hint}",
        )


def check_friction(friction: float, source: str) -> None:
    """Sliding friction must be a positive Coulomb coefficient."""
    if not np.isfinite(friction) or friction <= 0 or friction > MAX_SLIDING_FRICTION:
        raise AssetError(
            source,
            f"friction {friction} is outside (0, {MAX_SLIDING_FRICTION:g}]",
            "pass --friction as a Coulomb coefficient, e.g. 0.8",
        )


def mass_properties(
    mesh: trimesh.Trimesh,
    source: str,
    *,
    density_kg_m3: float | None,
    mass_kg: float | None = None,
    friction: float = DEFAULT_SLIDING_FRICTION,
) -> PhysicalProperties:
    """Exact mass properties of a watertight mesh, from a density or a total mass.

    Given a mass, the density is derived from it, so the inertia still follows the real shape.
    """
    if mass_kg is None and density_kg_m3 is None:
        raise AssetError(source, "neither a density nor a mass was given", "pass --density or --mass")
    volume = float(mesh.volume)
    if not np.isfinite(volume) or volume <= 0:
        raise AssetError(
            source, f"mesh volume {volume} is not positive", "give a closed, outward-facing mesh"
        )
    if mass_kg is not None:
        check_mass(mass_kg, source)
        density = mass_kg / volume
    else:
        assert density_kg_m3 is not None
        check_density(density_kg_m3, source)
        density = density_kg_m3
    check_friction(friction, source)
    props = trimesh.triangles.mass_properties(mesh.triangles, density=density)
    mass = float(props.mass)
    check_mass(mass, source)
    com = np.asarray(props.center_mass, dtype=np.float64)
    inertia = np.asarray(props.inertia, dtype=np.float64)
    inertia = 0.5 * (inertia + inertia.T)
    eig = np.linalg.eigvalsh(inertia)
    if eig.min() <= 0:
        raise AssetError(source, "mesh has a non-positive principal inertia", "give a closed, 3-D mesh")
    return PhysicalProperties(
        mass_kg=mass,
        com_m=(float(com[0]), float(com[1]), float(com[2])),
        inertia_kg_m2=tuple(tuple(float(x) for x in row) for row in inertia),
        friction=(float(friction), DEFAULT_TORSIONAL_FRICTION_M, DEFAULT_ROLLING_FRICTION_M),
        condim=GRASP_CONDIM,
        density_kg_m3=float(density),
    )
