"""Grasp: validation, GraspNet's viewpoint construction, the 17-number array and the action vector."""

from __future__ import annotations

import math

import numpy as np
import pytest

from policies.grasp import (
    GRASPNET_HEIGHT_M,
    MAX_GRASP_WIDTH_M,
    VECTOR_SIZE,
    Grasp,
    grasps_from_graspnet_array,
    grasps_to_graspnet_array,
    vector_bounds,
)

TOL = 1e-12


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    return q if np.linalg.det(q) > 0 else -q


def _grasp(rng: np.random.Generator) -> Grasp:
    return Grasp(
        translation=rng.uniform(-0.5, 0.5, 3),
        rotation=_random_rotation(rng),
        width_m=float(rng.uniform(0, MAX_GRASP_WIDTH_M)),
        depth_m=float(rng.uniform(0, 0.04)),
        score=float(rng.uniform()),
    )


def _reference_viewpoint_to_matrix(towards: np.ndarray, angle: float) -> np.ndarray:
    """The authors' batch_viewpoint_params_to_matrix, transcribed line by line for one grasp."""
    axis_x = towards
    axis_y = np.array([-axis_x[1], axis_x[0], 0.0])
    if np.linalg.norm(axis_y) == 0:
        axis_y[1] = 1
    axis_x = axis_x / np.linalg.norm(axis_x)
    axis_y = axis_y / np.linalg.norm(axis_y)
    axis_z = np.cross(axis_x, axis_y)
    sin, cos = math.sin(angle), math.cos(angle)
    r1 = np.array([[1, 0, 0], [0, cos, -sin], [0, sin, cos]])
    r2 = np.stack([axis_x, axis_y, axis_z], axis=-1)
    return r2 @ r1


def test_from_approach_matches_the_authors_construction() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        towards = rng.standard_normal(3) * 3.0
        angle = float(rng.uniform(-math.pi, math.pi))
        g = Grasp.from_approach(towards, angle, np.zeros(3), 0.05, 0.02)
        np.testing.assert_allclose(g.rotation, _reference_viewpoint_to_matrix(towards, angle), atol=TOL)
        np.testing.assert_allclose(g.approach, towards / np.linalg.norm(towards), atol=TOL)


def test_vertical_approach_uses_the_y_axis_fallback() -> None:
    g = Grasp.from_approach([0.0, 0.0, -2.0], 0.0, np.zeros(3), 0.05, 0.02)
    np.testing.assert_allclose(g.rotation[:, 1], [0.0, 1.0, 0.0], atol=TOL)
    np.testing.assert_allclose(g.rotation[:, 2], [1.0, 0.0, 0.0], atol=TOL)  # (0,0,-1) x (0,1,0)


def test_fingertips_and_frame() -> None:
    g = Grasp.from_approach([1.0, 0.0, 0.0], 0.0, [0.1, 0.2, 0.3], 0.04, 0.02)
    np.testing.assert_allclose(g.fingertip_centre, [0.12, 0.2, 0.3], atol=TOL)
    np.testing.assert_allclose(g.pose()[:3, 3], [0.1, 0.2, 0.3])


def test_graspnet_array_round_trip_and_layout() -> None:
    g = _grasp(np.random.default_rng(1))
    a = g.to_graspnet_array()
    assert a.shape == (17,)
    assert a[0] == g.score and a[1] == g.width_m and a[2] == GRASPNET_HEIGHT_M and a[3] == g.depth_m
    np.testing.assert_array_equal(a[4:13], g.rotation.reshape(-1))  # row-major
    np.testing.assert_array_equal(a[13:16], g.translation)
    assert a[16] == -1
    back = Grasp.from_graspnet_array(a)
    np.testing.assert_array_equal(back.as_vector(), g.as_vector())
    assert back.score == g.score


def test_graspnet_batch_and_float32_and_clipping() -> None:
    rng = np.random.default_rng(2)
    grasps = [_grasp(rng) for _ in range(4)]
    batch = grasps_to_graspnet_array(grasps).astype(np.float32)
    back = grasps_from_graspnet_array(batch)
    assert len(back) == 4
    np.testing.assert_allclose(back[2].translation, grasps[2].translation, atol=1e-6)
    wide = grasps[0].to_graspnet_array()
    wide[1] = 0.1  # GraspNet decoders emit up to 0.1 m
    with pytest.raises(ValueError, match="width_m"):
        Grasp.from_graspnet_array(wide)
    assert Grasp.from_graspnet_array(wide, clip_width=True).width_m == MAX_GRASP_WIDTH_M
    assert grasps_to_graspnet_array([]).shape == (0, 17)


def test_vector_round_trip_and_orthonormalisation() -> None:
    g = _grasp(np.random.default_rng(3))
    v = g.as_vector()
    assert v.shape == (VECTOR_SIZE,)
    np.testing.assert_allclose(Grasp.from_vector(v).rotation, g.rotation, atol=1e-12)
    noisy = v.copy()
    noisy[3:9] *= 2.5
    noisy[6:9] += 0.3 * v[3:6]  # closing no longer orthogonal to approach
    r = Grasp.from_vector(noisy).rotation
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(r[:, 0], g.rotation[:, 0], atol=1e-12)
    low, high = vector_bounds([-1, -1, 0], [1, 1, 1])
    assert low.shape == high.shape == (VECTOR_SIZE,) and np.all(low < high)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"rotation": np.diag([1.0, 1.0, -1.0])}, "right-handed"),
        ({"rotation": np.eye(3) * 1.1}, "orthonormal"),
        ({"rotation": np.eye(2)}, "shape"),
        ({"translation": [0.0, np.nan, 0.0]}, "finite"),
        ({"width_m": -0.001}, "width_m"),
        ({"width_m": 0.09}, "width_m"),
        ({"depth_m": -0.01}, "depth_m"),
        ({"score": math.inf}, "score"),
    ],
)
def test_invalid_grasps_raise_value_error(change: dict[str, object], message: str) -> None:
    fields: dict[str, object] = {
        "translation": np.zeros(3),
        "rotation": np.eye(3),
        "width_m": 0.05,
        "depth_m": 0.02,
        "score": 0.5,
    }
    fields.update(change)
    with pytest.raises(ValueError, match=message):
        Grasp(**fields)  # type: ignore[arg-type]


def test_degenerate_vectors_raise() -> None:
    v = np.zeros(VECTOR_SIZE)
    with pytest.raises(ValueError, match="approach"):
        Grasp.from_vector(v)
    v[3] = 1.0
    v[6] = 2.0  # parallel to approach
    with pytest.raises(ValueError, match="parallel"):
        Grasp.from_vector(v)


def test_grasp_is_immutable() -> None:
    g = _grasp(np.random.default_rng(4))
    with pytest.raises(ValueError):
        g.translation[0] = 1.0
    with pytest.raises(AttributeError):
        g.width_m = 0.01  # type: ignore[misc]
