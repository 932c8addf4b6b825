"""The gripper as probe balls, and whether they enter an object's signed-distance field or the table.

Each box of the single `GripperSpec` (the two fingers, the palm and, for scene labels, the approach
volume the palm sweeps from the pre-grasp) is probed on its mid-plane with balls of the box's half
thickness: a ball stays inside its box, so "the field at the ball's centre is below its radius
minus the tolerance" is a distance test, not a guess. Balls are spaced at most `PROBE_SPACING_RADII`
radii apart so their union covers the mid-plane.

The test runs on the nearest-node field first: the trilinear value at a point is a blend of its
cell's corners, the nearest node is one of them, and corners of a 1-Lipschitz field differ by at
most a cell diagonal, so only balls within that band of the threshold need the trilinear lookup.
Decisions are those of the trilinear test, at a fraction of its cost. Balls beyond the grid use
`SdfField.beyond_grid`'s lower bound of their distance instead of the clamped border value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.labels.jaws import SdfField
from policies.gripper import GripperSpec

# The palm is probed over its front slab this thick (its half is the probe radius).
PALM_PROBE_SLAB_M = 0.02
# Probe balls are spaced at most this many radii apart on a mid-plane, so their union covers it.
PROBE_SPACING_RADII = 1.4


@dataclass(frozen=True)
class ProbeSet:
    """Balls of one box for N grasps: centres (N, K, 3) world, one radius (m)."""

    centres: np.ndarray
    radius_m: float

    def take(self, rows: np.ndarray) -> ProbeSet:
        return ProbeSet(self.centres[rows], self.radius_m)


def probe_grid(half_a: float, half_b: float, radius: float) -> np.ndarray:
    """(n, 2) points on a rectangle of half sizes (a, b), inset by `radius`, spaced to cover it."""
    axes = []
    for half in (half_a, half_b):
        span = max(half - radius, 0.0)
        n = max(1, math.ceil(2 * span / (PROBE_SPACING_RADII * radius)) + 1)
        axes.append(np.linspace(-span, span, n))
    a, b = np.meshgrid(*axes, indexing="ij")
    return np.stack([a.ravel(), b.ravel()], axis=1)


def gripper_probes(
    spec: GripperSpec,
    translation: np.ndarray,
    rotation: np.ndarray,
    width_m: np.ndarray,
    depth_m: np.ndarray,
    approach_m: float = 0.0,
) -> list[ProbeSet]:
    """Probe sets [left finger, right finger, palm(, approach volume)] of N grasps.

    t (N, 3), R (N, 3, 3), width and depth (N,). `approach_m` > 0 adds the volume the palm sweeps
    over that distance behind its back face (the straight approach from the pre-grasp).
    """
    boxes = spec.grasp_boxes(translation, rotation, width_m, depth_m)
    n = len(translation)
    sets = []
    for centre, half in boxes[:2]:  # fingers: mid-plane across the pad thickness (local y = 0)
        radius = float(half[0, 1])
        grid = probe_grid(float(half[:, 0].max()), float(half[0, 2]), radius)
        plane = np.stack([grid[:, 0], np.zeros(len(grid)), grid[:, 1]], axis=1)
        local = np.repeat(plane[None], n, axis=0)
        # Finger lengths vary with the width: scale the x coordinates per grasp.
        local[..., 0] *= ((half[:, 0] - radius) / max(float(half[:, 0].max()) - radius, 1e-12))[:, None]
        sets.append(ProbeSet(centre[:, None, :] + local @ rotation.transpose(0, 2, 1), radius))
    palm, palm_half = boxes[2]
    radius = PALM_PROBE_SLAB_M / 2.0
    grid = probe_grid(float(palm_half[0, 1]), float(palm_half[0, 2]), radius)
    front = np.stack([np.full(len(grid), float(palm_half[0, 0]) - radius), grid[:, 0], grid[:, 1]], axis=1)
    sets.append(ProbeSet(palm[:, None, :] + front @ rotation.transpose(0, 2, 1), radius))
    if approach_m > 0.0:
        # The swept volume's mid-plane runs along the approach axis: balls of the palm's half height.
        radius = float(palm_half[0, 2])
        back = float(palm_half[0, 0])
        grid = probe_grid(approach_m / 2.0, float(palm_half[0, 1]), radius)
        local = np.stack([grid[:, 0] - back - approach_m / 2.0, grid[:, 1], np.zeros(len(grid))], axis=1)
        sets.append(ProbeSet(palm[:, None, :] + local @ rotation.transpose(0, 2, 1), radius))
    return sets


def enters_field(
    field: SdfField,
    probes: list[ProbeSet],
    tolerance_m: float,
    pose: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """(N,) whether any ball enters the field's object deeper than `tolerance_m`.

    `pose` (R (3, 3), p (3,)) places the field's object in the world; probes are mapped into its
    frame. Grasps already found colliding skip the later probe sets.
    """
    n = len(probes[0].centres)
    hit = np.zeros(n, dtype=bool)
    slack = math.sqrt(3.0) * field.step
    for probe in probes:
        rows = np.nonzero(~hit)[0]
        if len(rows) == 0:
            break
        centres = probe.centres[rows]
        if pose is not None:
            centres = (centres - pose[1]) @ pose[0]
        threshold = probe.radius_m - tolerance_m
        # Beyond the grid a lookup returns a border value: it matters only above the threshold.
        corrected = threshold + slack >= field.border_min
        near = field.nearest(centres)
        if corrected:
            near = field.beyond_grid(centres, near)
        sure = np.any(near < threshold - slack, axis=1)
        unsure = ~sure & np.any(near < threshold + slack, axis=1)
        if np.any(unsure):
            k = np.nonzero(unsure)[0]
            exact = field.trilinear(centres[k])
            if corrected:
                exact = field.beyond_grid(centres[k], exact)
            sure[k] = np.any(exact < threshold, axis=1)
        hit[rows[sure]] = True
    return hit


def enters_table(probes: list[ProbeSet], table_top_z: float, tolerance_m: float) -> np.ndarray:
    """(N,) whether any ball reaches below the table top deeper than `tolerance_m`."""
    hit = np.zeros(len(probes[0].centres), dtype=bool)
    for probe in probes:
        hit |= np.any(probe.centres[..., 2] - table_top_z < probe.radius_m - tolerance_m, axis=1)
    return hit
