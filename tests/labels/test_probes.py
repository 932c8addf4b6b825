"""Gripper probe balls against a box's SDF and the table; the fast test decides as the exact one."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from harness.assets.sdf import compute_sdf_grid
from harness.labels.jaws import SdfField
from harness.labels.probes import enters_field, enters_table, gripper_probes
from policies.gripper import ROBOTIQ_2F85

# Columns (approach, closing, height): approach -z, closing +x, height = approach x closing.
DOWN = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]).T


@pytest.fixture(scope="module")
def block() -> SdfField:
    mesh = trimesh.creation.box((0.04, 0.04, 0.04))
    return SdfField(compute_sdf_grid(mesh, samples_longest_axis=96, padding_m=0.03))


def _probes(t: np.ndarray, width: float, depth: float, approach_m: float = 0.0):
    rotation = np.repeat(DOWN[None], len(t), axis=0)
    n = len(t)
    return gripper_probes(ROBOTIQ_2F85, t, rotation, np.full(n, width), np.full(n, depth), approach_m)


def test_fingers_clear_of_a_block_they_straddle_and_in_it_when_too_narrow(block: SdfField) -> None:
    t = np.array([[0.0, 0.0, 0.02], [0.0, 0.0, 0.02]])
    rotation = np.repeat(DOWN[None], 2, axis=0)
    probes = gripper_probes(ROBOTIQ_2F85, t, rotation, np.array([0.06, 0.03]), np.full(2, 0.02))
    hit = enters_field(block, probes, 0.001)
    assert hit.tolist() == [False, True]


def test_the_palm_and_the_approach_volume_reach_what_lies_behind_the_fingers(block: SdfField) -> None:
    """Fingertips 2 cm past a point 9 cm above the block: the fingers and palm are clear, but the
    straight approach from the pre-grasp sweeps nothing more; below the block the palm enters it."""
    above = np.array([[0.0, 0.0, 0.09]])
    assert not enters_field(block, _probes(above, 0.06, 0.02, approach_m=0.10), 0.001)[0]
    under = np.array([[0.0, 0.0, -0.05]])  # gripper coming from below: its palm is in the block
    assert enters_field(block, _probes(under, 0.06, 0.02), 0.001)[0]


def test_the_nearest_node_shortcut_decides_as_the_trilinear_test(block: SdfField) -> None:
    rng = np.random.default_rng(3)
    n = 400
    t = rng.uniform(-0.06, 0.06, (n, 3))
    q, _ = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    rotation = q * np.sign(np.linalg.det(q))[:, None, None]
    probes = gripper_probes(
        ROBOTIQ_2F85, t, rotation, rng.uniform(0, 0.085, n), rng.uniform(0.01, 0.04, n), 0.1
    )
    fast = enters_field(block, probes, 0.001)
    exact = np.zeros(n, dtype=bool)
    for probe in probes:
        value = block.beyond_grid(probe.centres, block.trilinear(probe.centres))
        exact |= np.any(value < probe.radius_m - 0.001, axis=1)
    np.testing.assert_array_equal(fast, exact)
    assert 0 < fast.sum() < n


def test_a_fingertip_below_the_table_top_collides() -> None:
    t = np.array([[0.0, 0.0, 0.015], [0.0, 0.0, 0.04]])
    hit = enters_table(_probes(t, 0.05, 0.02), table_top_z=0.0, tolerance_m=0.001)
    assert hit.tolist() == [True, False]
