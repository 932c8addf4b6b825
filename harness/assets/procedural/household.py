"""Household (YCB-like) families: boxes, cans, bottles, turned ware, mugs, bowls, bananas, balls, tools.

Sizes follow the YCB objects they imitate (largest extent 3 to 25 cm). Densities are effective
(mass / enclosed volume): objects hollow in reality but modelled solid span empty to full (YCB
cracker box ~200, sugar box ~870, soup can ~1000 kg/m^3); objects modelled with their real walls
(mugs, bowls) get the material's density (plastic ~900 to ceramic ~2300 kg/m^3).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import trimesh
from scipy.interpolate import PchipInterpolator

from harness.assets.procedural.family import Family
from harness.assets.procedural.meshing import circle, finish, revolve, sweep_planar, tube, union

#: Largest-extent limits every household object satisfies (m).
HOUSEHOLD_MIN_EXTENT_M = 0.03
HOUSEHOLD_MAX_EXTENT_M = 0.25

#: Points per quarter-circle of a rounded box edge.
_CORNER_POINTS = 6
#: Latitudes (deg) of the rings that round a box's top and bottom edges; stops short of 90 so the
#: cap ring keeps its corner points distinct.
_EDGE_LATITUDES_DEG = (0.0, 20.0, 40.0, 60.0, 80.0)
#: Icosphere subdivisions for balls and fruit (1280 faces).
_SPHERE_SUBDIVISIONS = 3
#: Balls and fruit rest on a flat this fraction of their height up (a real one settles on its contact
#: patch, where a perfect sphere in MuJoCo, with no rolling resistance, rolls forever).
_SPHERE_FLAT_FRACTION = 0.05
#: Below this rim height a can is a plain cylinder with a flat lid (m).
_CAN_MIN_RIM_M = 0.0005


def _rounded_rect(half_x: float, half_y: float, corner_m: float) -> np.ndarray:
    """(4 * _CORNER_POINTS, 2) counter-clockwise ring: a rectangle of half sizes `half_*` grown by
    a corner radius `corner_m` (a Minkowski sum with a disc)."""
    centres = np.array([[half_x, half_y], [-half_x, half_y], [-half_x, -half_y], [half_x, -half_y]])
    arcs = []
    for k, centre in enumerate(centres):
        theta = np.linspace(k * np.pi / 2, (k + 1) * np.pi / 2, _CORNER_POINTS)
        arcs.append(centre + corner_m * np.stack([np.cos(theta), np.sin(theta)], axis=-1))
    return np.concatenate(arcs)


def build_box(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Cereal, sugar or gelatin box: a cuboid whose edges are rounded by `edge_radius_m`."""
    r = p["edge_radius_m"]
    inner = np.array([p["length_m"], p["width_m"], p["depth_m"]]) / 2 - r
    lat = np.radians(_EDGE_LATITUDES_DEG)
    levels = [(-inner[2] - r * np.sin(a), r * np.cos(a)) for a in lat[::-1]]
    levels += [(inner[2] + r * np.sin(a), r * np.cos(a)) for a in lat]
    rings = []
    for z, rho in levels:
        ring = _rounded_rect(inner[0], inner[1], rho)
        rings.append(np.column_stack([ring, np.full(len(ring), z)]))
    return finish(tube(np.stack(rings)), "box")


def build_can(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Food can: chamfered base, straight body, necked-in top and, when `rim_m` > 0, a raised rim
    around a recessed lid."""
    radius, h, rim = p["radius_m"], p["height_m"], p["rim_m"]
    profile = [(radius - 0.004, 0.0), (radius - 0.001, 0.002), (radius, 0.005), (radius, h - 0.008)]
    if rim >= _CAN_MIN_RIM_M:
        profile += [(radius - 0.003, h - 0.003), (radius - 0.0025, h), (radius - 0.0045, h)]
        profile += [(radius - 0.0045, h - rim)]
        top = h - rim
    else:
        profile += [(radius - 0.003, h - 0.003), (radius - 0.004, h)]
        top = h
    return finish(revolve(profile, 0.0, top), "can")


def build_bottle(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Bottle: body, a cosine shoulder down to the neck, the neck, and a slightly wider cap."""
    rb, hb = p["body_radius_m"], p["body_height_m"]
    hs, rn, hn, hc = p["shoulder_height_m"], p["neck_radius_m"], p["neck_height_m"], p["cap_height_m"]
    rc = rn + 0.002
    u = np.linspace(0.0, 1.0, 9)[1:]
    shoulder = [(rn + (rb - rn) * (1 + np.cos(np.pi * t)) / 2, hb + hs * t) for t in u]
    z_neck = hb + hs + hn
    z_top = z_neck + hc
    profile = [(rb - 0.004, 0.0), (rb - 0.001, 0.002), (rb, 0.005), (rb, hb), *shoulder, (rn, z_neck)]
    profile += [(rc, z_neck), (rc, z_top - 0.0015), (rc - 0.0015, z_top)]
    return finish(revolve(profile, 0.0, z_top), "bottle")


def build_lathe(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Turned ware (vase, jar, cup, pepper mill): a monotone spline through base, waist and mouth
    radii, so the radius never overshoots below the smallest of the three."""
    h = p["height_m"]
    knots_z = [0.0, p["mid_height_frac"] * h, h]
    spline = PchipInterpolator(knots_z, [p["base_radius_m"], p["mid_radius_m"], p["top_radius_m"]])
    z = np.linspace(0.003, h - 0.002, 22)
    r = spline(z)
    profile = [(p["base_radius_m"] - 0.003, 0.0), *zip(r, z, strict=True), (p["top_radius_m"] - 0.002, h)]
    return finish(revolve(profile, 0.0, h), "lathe")


def build_mug(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Mug: a revolved cup (outer wall, rounded lip, inner wall, floor) unioned with a C-shaped tube
    handle whose ends are buried in the wall, never reaching into the cavity."""
    radius, h, wall, floor = p["radius_m"], p["height_m"], p["wall_m"], p["floor_m"]
    t = p["handle_thickness_m"]
    inner = radius - wall
    profile = [(radius - 0.003, 0.0), (radius, 0.003), (radius, h - wall / 2)]
    lip = np.linspace(0.0, np.pi, 6)[1:-1]
    profile += [(inner + wall / 2 * (1 + np.cos(a)), h - wall / 2 + wall / 2 * np.sin(a)) for a in lip]
    profile += [(inner, h - wall / 2), (inner, floor + 0.003), (inner - 0.003, floor)]
    body = revolve(profile, 0.0, floor)

    a = p["handle_span_frac"] * (h / 2 - t - 0.004)
    theta = np.linspace(-np.pi / 2, np.pi / 2, 21)
    arc = np.stack([radius + a * np.cos(theta), np.zeros_like(theta), h / 2 + a * np.sin(theta)], -1)
    ends = np.array([[radius - wall / 2, 0.0, h / 2 - a], [radius - wall / 2, 0.0, h / 2 + a]])
    path = np.vstack([ends[:1], arc, ends[1:]])
    handle = sweep_planar(path, np.full(len(path), t))
    return finish(union([body, handle], "mug"), "mug")


def build_bowl(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Bowl: a revolved shell with a flat foot; outer and inner curves r = foot + k * sqrt(z) never
    cross, so the wall keeps a positive thickness everywhere."""
    radius, depth, wall = p["radius_m"], p["depth_m"], p["wall_m"]
    foot = p["foot_frac"] * radius
    u = np.linspace(0.0, 1.0, 13)
    outer = [(foot + (radius - foot) * np.sqrt(s), depth * s) for s in u]
    inner = [(foot + (radius - wall - foot) * np.sqrt(s), wall + (depth - wall) * s) for s in u[::-1]]
    profile = [*outer, (radius - wall / 2, depth + wall / 4), *inner]
    return finish(revolve(profile, 0.0, wall), "bowl")


def build_banana(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Banana: a slightly pentagonal section swept along a circular arc, tapering to rounded tips."""
    length, r_max, bend = p["length_m"], p["radius_m"], np.radians(p["bend_deg"])
    bend_radius = length / bend
    theta = np.linspace(-bend / 2, bend / 2, 41)
    path = np.stack([bend_radius * np.sin(theta), np.zeros_like(theta), bend_radius * np.cos(theta)], -1)
    s = np.linspace(0.0, 1.0, len(theta))
    radii = r_max * (0.3 + 0.7 * np.sin(np.pi * s) ** 0.6)
    phi = np.linspace(0.0, 2.0 * np.pi, 20, endpoint=False)
    section = (1.0 + 0.05 * np.cos(5 * phi))[:, None] * circle(1.0, len(phi))
    return finish(sweep_planar(path, radii, section, tip_m=0.25 * r_max), "banana")


def build_sphere(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Ball or round fruit: an icosphere, optionally squashed into an ellipsoid, with a small flat
    to rest on (vertices below it moved onto it, so the mesh stays closed)."""
    mesh = trimesh.creation.icosphere(subdivisions=_SPHERE_SUBDIVISIONS, radius=p["radius_m"])
    mesh.apply_transform(np.diag([1.0, p["aspect_y_ratio"], p["aspect_z_ratio"], 1.0]))
    low, high = mesh.bounds[:, 2]
    vertices = mesh.vertices.copy()
    vertices[:, 2] = np.maximum(vertices[:, 2], low + _SPHERE_FLAT_FRACTION * (high - low))
    return finish(trimesh.Trimesh(vertices, mesh.faces, process=False), "sphere")


def build_tool(p: Mapping[str, float]) -> trimesh.Trimesh:
    """Hand tool: a turned grip along +z plus a head chosen by `style_code`.

    style_code in [0, 1/3): hammer (a square-section block across the grip end); [1/3, 2/3):
    spatula (a flat blade in line); [2/3, 1]: screwdriver (a thin shaft in line). The head always
    overlaps the grip so the union is one body.
    """
    length, rh = p["handle_length_m"], p["handle_radius_m"]
    hl, hw, ht = p["head_length_m"], p["head_width_m"], p["head_thickness_m"]
    z = np.linspace(0.0, length, 14)[1:-1]
    grip = [(rh * 0.7, 0.0), *((rh * (0.85 + 0.15 * np.sin(np.pi * zi / length)), zi) for zi in z)]
    grip.append((rh * 0.7, length))
    handle = revolve(grip, 0.0, length, sections=32)
    style = min(int(p["style_code"] * 3), 2)
    if style == 0:
        side = max(0.5 * hw + 0.012, 2.0 * rh + 0.004)  # square section, wider than the grip
        head = trimesh.creation.box(extents=(hl + 0.03, side, side))
        head.apply_translation((0.0, 0.0, length - side / 2))
    elif style == 1:
        head = trimesh.creation.box(extents=(hw, ht, hl + 0.01))
        head.apply_translation((0.0, 0.0, length + hl / 2 - 0.005))
    else:
        head = trimesh.creation.cylinder(radius=ht / 2, height=hl + 0.01, sections=24)
        head.apply_translation((0.0, 0.0, length + hl / 2 - 0.005))
    return finish(union([handle, head], "tool"), "tool")


def household_families() -> tuple[Family, ...]:
    """The household families, in a fixed order."""
    return (
        Family(
            "box",
            "household",
            {
                "length_m": (0.08, 0.22),
                "width_m": (0.05, 0.16),
                "depth_m": (0.03, 0.08),
                "edge_radius_m": (0.001, 0.006),
            },
            (150.0, 800.0),  # cracker (~200) to sugar (~870) boxes
            build_box,
        ),
        Family(
            "can",
            "household",
            {"radius_m": (0.025, 0.055), "height_m": (0.04, 0.18), "rim_m": (0.0, 0.004)},
            (200.0, 1000.0),  # empty to full food cans
            build_can,
        ),
        Family(
            "bottle",
            "household",
            {
                "body_radius_m": (0.025, 0.045),
                "body_height_m": (0.07, 0.14),
                "shoulder_height_m": (0.015, 0.04),
                "neck_radius_m": (0.009, 0.016),
                "neck_height_m": (0.01, 0.035),
                "cap_height_m": (0.008, 0.02),
            },
            (150.0, 900.0),  # empty plastic to full bottles
            build_bottle,
        ),
        Family(
            "lathe",
            "household",
            {
                "height_m": (0.06, 0.22),
                "base_radius_m": (0.02, 0.05),
                "mid_radius_m": (0.02, 0.06),
                "top_radius_m": (0.015, 0.05),
                "mid_height_frac": (0.3, 0.7),
            },
            (200.0, 800.0),  # hollow vases and jars modelled solid
            build_lathe,
        ),
        Family(
            "mug",
            "household",
            {
                "radius_m": (0.035, 0.05),
                "height_m": (0.07, 0.11),
                "wall_m": (0.003, 0.006),
                "floor_m": (0.005, 0.01),
                "handle_span_frac": (0.55, 0.9),
                "handle_thickness_m": (0.004, 0.007),
            },
            (900.0, 2300.0),  # walls modelled: plastic to ceramic
            build_mug,
        ),
        Family(
            "bowl",
            "household",
            {
                "radius_m": (0.06, 0.11),
                "depth_m": (0.04, 0.08),
                "wall_m": (0.003, 0.008),
                "foot_frac": (0.3, 0.6),
            },
            (900.0, 2300.0),  # walls modelled: plastic to ceramic
            build_bowl,
        ),
        Family(
            "banana",
            "household",
            {"length_m": (0.14, 0.22), "radius_m": (0.013, 0.02), "bend_deg": (40.0, 100.0)},
            (400.0, 1000.0),  # hollow plastic (YCB) to real fruit
            build_banana,
        ),
        Family(
            "sphere",
            "household",
            {"radius_m": (0.02, 0.06), "aspect_y_ratio": (0.9, 1.0), "aspect_z_ratio": (0.8, 1.15)},
            (150.0, 1150.0),  # tennis ball (~360), fruit (~850), golf ball (~1150)
            build_sphere,
            revision=1,  # 1: the resting flat
        ),
        Family(
            "tool",
            "household",
            {
                "handle_length_m": (0.08, 0.15),
                "handle_radius_m": (0.008, 0.016),
                "head_length_m": (0.04, 0.09),
                "head_width_m": (0.02, 0.05),
                "head_thickness_m": (0.004, 0.012),
                "style_code": (0.0, 1.0),
            },
            (500.0, 1500.0),  # wood/plastic, up to a light metal head
            build_tool,
        ),
    )
