"""Adversarial (Dex-Net adversarial / EGAD-like) families: shapes with few good antipodal grasps.

Their generators share nothing with the household ones, so a policy trained on household objects
meets new geometry. Every object fits the Robotiq 2F-85: largest extent 5 to 15 cm and smallest
extent under 8 cm (the gripper opens 8.5 cm), so it can close on the object somewhere.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import trimesh

from harness.assets.procedural.family import Family
from harness.assets.procedural.meshing import (
    circle,
    finish,
    revolve,
    scale_to_extents,
    sweep_planar,
    tube,
    union,
)

#: Largest-extent limits of adversarial objects (m).
ADVERSARIAL_MIN_EXTENT_M = 0.05
ADVERSARIAL_MAX_EXTENT_M = 0.15
#: The smallest extent stays below this so the 2F-85 (8.5 cm opening) can close across it (m).
ADVERSARIAL_MAX_SMALLEST_EXTENT_M = 0.08

#: Number of plane waves summed into a blob's radial field, and their angular frequency range (rad
#: per unit of d.u): about one to two bumps across the sphere, so the surface stays smooth.
_BLOB_WAVES = 10
_BLOB_FREQUENCY_RAD = (4.0, 6.5)
#: Icosphere subdivisions of blob surfaces (1280 faces) and of knobby cores and knobs (320 each).
_BLOB_SUBDIVISIONS = 3
_KNOB_SUBDIVISIONS = 2


def _target_extents(p: Mapping[str, float]) -> np.ndarray:
    """(3,) bounding-box extents from `size_m` (largest), `mid_ratio` and `flat_ratio` (smallest)."""
    size = p["size_m"]
    return np.array([size, size * max(p["mid_ratio"], p["flat_ratio"]), size * p["flat_ratio"]])


def build_blob(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Smooth non-convex blob: a sphere whose radius is 1 + bump_frac * tanh(field / (1.5 std)),
    where the field sums seeded plane waves cos(w * d.u + phase) over directions d (a cheap stand-in
    for a random spherical-harmonic sum). Radial, so it can never self-intersect; the tanh bounds
    the radius in [1 - bump_frac, 1 + bump_frac] while keeping dents deep for every seed."""
    rng = np.random.default_rng(int(p["noise_seed"]))
    axes = rng.normal(size=(_BLOB_WAVES, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    freq = rng.uniform(*_BLOB_FREQUENCY_RAD, _BLOB_WAVES)
    phase = rng.uniform(0.0, 2.0 * np.pi, _BLOB_WAVES)
    weight = rng.normal(size=_BLOB_WAVES)
    mesh = trimesh.creation.icosphere(subdivisions=_BLOB_SUBDIVISIONS)
    directions = mesh.vertices / np.linalg.norm(mesh.vertices, axis=1, keepdims=True)
    field = np.cos(directions @ axes.T * freq + phase) @ weight
    field -= field.mean()
    mesh.vertices = directions * (1.0 + p["bump_frac"] * np.tanh(field / (1.5 * field.std())))[:, None]
    return finish(scale_to_extents(mesh, _target_extents(p)), "blob")


def build_necked(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Two ellipsoidal lobes meeting at a narrow neck (a revolved smooth-max of two ellipses),
    optionally flattened: the neck invites an unstable grasp, the lobes resist closing."""
    length = p["length_m"]
    ra, rb = p["lobe_a_frac"] * length, p["lobe_b_frac"] * length
    split = p["split_frac"] * length
    neck = p["neck_frac"] * min(ra, rb)
    qa, qb = np.sqrt(1 - (neck / ra) ** 2), np.sqrt(1 - (neck / rb) ** 2)
    ha, hb = split / (1 + qa), (length - split) / (1 + qb)
    z = length / 2 * (1 - np.cos(np.linspace(0.0, np.pi, 34)[1:-1]))
    lobe_a = ra * np.sqrt(np.clip(1 - ((z - ha) / ha) ** 2, 0.0, None))
    lobe_b = rb * np.sqrt(np.clip(1 - ((z - (length - hb)) / hb) ** 2, 0.0, None))
    radius = (lobe_a**4 + lobe_b**4) ** 0.25
    mesh = revolve(np.column_stack([radius, z]), 0.0, length, sections=40)
    mesh.apply_transform(np.diag([1.0, p["flatten_ratio"], 1.0, 1.0]))
    return finish(mesh, "necked")


def build_thin_fin(p: Mapping[str, float]) -> trimesh.Trimesh:
    """A capsule core with `fin_count` thin tilted plates around it: the only antipodal pairs are
    across a fin's thickness or across the narrow core."""
    core, fin_l, fin_t, fin_h = p["core_radius_m"], p["fin_length_m"], p["fin_thickness_m"], p["fin_height_m"]
    count, tilt = int(p["fin_count"]), np.radians(p["fin_tilt_deg"])
    parts = [trimesh.creation.capsule(height=fin_h, radius=core, count=[24, 12])]
    reach = core + fin_l
    for k in range(count):
        fin = trimesh.creation.box(extents=(reach - core / 2, fin_t, fin_h))
        fin.apply_translation(((reach + core / 2) / 2, 0.0, 0.0))
        fin.apply_transform(trimesh.transformations.rotation_matrix(tilt, (1.0, 0.0, 0.0)))
        fin.apply_transform(trimesh.transformations.rotation_matrix(2 * np.pi * k / count, (0.0, 0.0, 1.0)))
        parts.append(fin)
    return finish(union(parts, "thin_fin"), "thin_fin")


def build_twisted(p: Mapping[str, float]) -> trimesh.Trimesh:
    """A rounded n-gon section extruded with twist and taper: curved faces, no parallel pair."""
    h, radius, sides = p["height_m"], p["radius_m"], int(p["sides_count"])
    phi = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    section = (1.0 + p["lobe_frac"] * np.cos(sides * phi))[:, None] * circle(radius, len(phi))
    rings = []
    for s in np.linspace(0.0, 1.0, 21):
        angle = np.radians(p["twist_deg"]) * s
        rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        ring = (1.0 - p["taper_frac"] * s) * section @ rot.T
        rings.append(np.column_stack([ring, np.full(len(ring), h * s)]))
    return finish(tube(np.stack(rings)), "twisted")


def build_star(p: Mapping[str, float]) -> trimesh.Trimesh:
    """A star prism with concave notches between `points_count` tips, lightly chamfered: the flat
    faces only pair across the thickness."""
    n, outer = int(p["points_count"]), p["outer_radius_m"]
    angles = np.pi * np.arange(2 * n) / n
    radii = np.where(np.arange(2 * n) % 2 == 0, outer, outer * p["inner_frac"])
    corners = radii[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    t = np.linspace(0.0, 1.0, 6, endpoint=False)[:, None]
    ring = np.concatenate([(1 - t) * corners[k] + t * corners[(k + 1) % (2 * n)] for k in range(2 * n)])
    half, chamfer = p["thickness_m"] / 2, min(0.002, p["thickness_m"] / 6)
    levels = [(-half, 0.94), (-half + chamfer, 1.0), (half - chamfer, 1.0), (half, 0.94)]
    rings = np.stack([np.column_stack([scale * ring, np.full(len(ring), z)]) for z, scale in levels])
    return finish(tube(rings), "star")


def build_hook(p: Mapping[str, float]) -> trimesh.Trimesh:
    """A thin rod bent into a J: straight shank then an arc of `bend_deg` curling back towards it."""
    shank, bend_r, rod = p["shank_length_m"], p["bend_radius_m"], p["rod_radius_m"]
    z = np.linspace(0.0, shank, 12)[:-1]
    straight = np.stack([np.zeros_like(z), np.zeros_like(z), z], -1)
    theta = np.pi - np.linspace(0.0, np.radians(p["bend_deg"]), 33)
    arc = np.stack([bend_r * (1 + np.cos(theta)), np.zeros_like(theta), shank + bend_r * np.sin(theta)], -1)
    path = np.vstack([straight, arc])
    return finish(sweep_planar(path, np.full(len(path), rod), tip_m=0.5 * rod), "hook")


def build_knobby(p: Mapping[str, float]) -> trimesh.Trimesh:
    """A unit sphere with `knob_count` spherical knobs at seeded directions, then scaled to the
    target extents: knobs break up every smooth antipodal contact. A knob of radius k sits at
    1 + lift * k from the centre, so at least (1 - lift) * k of it is buried in the core."""
    rng = np.random.default_rng(int(p["noise_seed"]))
    parts = [trimesh.creation.icosphere(subdivisions=_KNOB_SUBDIVISIONS)]
    for _ in range(int(p["knob_count"])):
        direction = rng.normal(size=3)
        knob = trimesh.creation.icosphere(subdivisions=_KNOB_SUBDIVISIONS, radius=p["knob_radius_frac"])
        lift = 1.0 + p["knob_lift_frac"] * p["knob_radius_frac"]
        knob.apply_translation(lift * direction / np.linalg.norm(direction))
        parts.append(knob)
    return finish(scale_to_extents(union(parts, "knobby"), _target_extents(p)), "knobby")


_SHAPE_BOX = {"size_m": (0.06, 0.12), "mid_ratio": (0.7, 1.0), "flat_ratio": (0.45, 0.65)}
_DENSITY_KG_M3 = (400.0, 1250.0)  # 3D-printed PLA, sparse infill to solid


def adversarial_families() -> tuple[Family, ...]:
    """The adversarial families, in a fixed order."""
    seed = {"noise_seed": (0.0, 9999.0)}
    return (
        Family(
            "blob",
            "adversarial",
            {**_SHAPE_BOX, **seed, "bump_frac": (0.45, 0.6)},
            _DENSITY_KG_M3,
            build_blob,
            frozenset({"noise_seed"}),
        ),
        Family(
            "necked",
            "adversarial",
            {
                "length_m": (0.07, 0.14),
                "lobe_a_frac": (0.18, 0.28),
                "lobe_b_frac": (0.15, 0.28),
                "neck_frac": (0.25, 0.55),
                "split_frac": (0.4, 0.6),
                "flatten_ratio": (0.6, 1.0),
            },
            _DENSITY_KG_M3,
            build_necked,
        ),
        Family(
            "thin_fin",
            "adversarial",
            {
                "core_radius_m": (0.008, 0.015),
                "fin_length_m": (0.025, 0.05),
                "fin_thickness_m": (0.002, 0.005),
                "fin_height_m": (0.02, 0.045),
                "fin_count": (3.0, 5.0),
                "fin_tilt_deg": (0.0, 30.0),
            },
            _DENSITY_KG_M3,
            build_thin_fin,
            frozenset({"fin_count"}),
        ),
        Family(
            "twisted",
            "adversarial",
            {
                "height_m": (0.06, 0.14),
                "radius_m": (0.015, 0.03),
                "sides_count": (3.0, 5.0),
                "lobe_frac": (0.08, 0.25),
                "twist_deg": (30.0, 180.0),
                "taper_frac": (0.0, 0.5),
            },
            _DENSITY_KG_M3,
            build_twisted,
            frozenset({"sides_count"}),
        ),
        Family(
            "star",
            "adversarial",
            {
                "outer_radius_m": (0.03, 0.065),
                "inner_frac": (0.3, 0.55),
                "points_count": (4.0, 7.0),
                "thickness_m": (0.015, 0.05),
            },
            _DENSITY_KG_M3,
            build_star,
            frozenset({"points_count"}),
        ),
        Family(
            "hook",
            "adversarial",
            {
                "shank_length_m": (0.04, 0.09),
                "bend_radius_m": (0.015, 0.03),
                "bend_deg": (150.0, 240.0),
                "rod_radius_m": (0.004, 0.008),
            },
            _DENSITY_KG_M3,
            build_hook,
        ),
        Family(
            "knobby",
            "adversarial",
            {
                **_SHAPE_BOX,
                **seed,
                "knob_count": (4.0, 8.0),
                "knob_radius_frac": (0.35, 0.6),
                "knob_lift_frac": (0.4, 0.8),
            },
            _DENSITY_KG_M3,
            build_knobby,
            frozenset({"noise_seed", "knob_count"}),
        ),
    )
