"""GraspNet AP on a hand-made scene: the labels themselves score high, random grasps near zero."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from harness.ap.judge import GraspArrays, SceneModel, scene_model
from harness.ap.metrics import FRICTION_LIST, precision_at_k, score_scene
from harness.assets.sdf import compute_sdf_grid, sample_surface
from harness.labels.jaws import SdfField
from harness.labels.object_labels import LabelConfig, build_object_labels
from harness.labels.scene_labels import scene_labels
from harness.scene.spec import PlacedObject, SceneSpec

BOX_M = (0.04, 0.05, 0.08)


@pytest.fixture(scope="module")
def scene() -> tuple[SceneSpec, SceneModel, GraspArrays]:
    mesh = trimesh.creation.box(BOX_M)
    sdf = compute_sdf_grid(mesh, samples_longest_axis=96, padding_m=0.03)
    field = SdfField(sdf)
    surface, _ = sample_surface(mesh, 4096)
    pose = np.eye(4)
    pose[:3, 3] = (0.0, 0.0, BOX_M[2] / 2.0)
    spec = SceneSpec(objects=(PlacedObject.from_transform("box0", "box", pose),))
    labels = build_object_labels(sdf, surface, LabelConfig(n_points=48))
    world = scene_labels(spec, {"box": labels}, {"box": field})
    g, free = world.grasps[0], ~world.blocked[0]
    # The labels as a policy: best mu first.
    as_policy = GraspArrays(
        g.translation[free], g.rotation[free], g.width_m[free], g.depth_m[free], -g.mu[free]
    )
    return spec, scene_model([field], [pose], [surface], 0.0), as_policy


def _top_down(x: float, width: float, depth: float, z: float = 0.08) -> GraspArrays:
    rotation = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]).T  # approach -z, closing +x
    return GraspArrays(
        np.array([[x, 0.0, z]]), rotation[None], np.array([width]), np.array([depth]), np.ones(1)
    )


def test_a_grasp_across_parallel_faces_is_force_closed_at_the_lowest_mu(scene) -> None:
    _, model, _ = scene
    result = score_scene(model, _top_down(0.0, 0.06, 0.02), "standard")
    assert result.labels.tolist() == [0.2]
    assert result.precision[:, 0].tolist() == [1.0] * len(FRICTION_LIST)  # precision@1 at every mu
    assert result.precision[0, 1] == 0.5  # k = 2 with one grasp: the denominator is still k


def test_fingers_in_the_table_or_around_nothing_score_as_collisions(scene) -> None:
    _, model, _ = scene
    deep = score_scene(model, _top_down(0.0, 0.06, 0.04, z=0.03), "standard")  # tips 1 cm below the top
    assert deep.labels.tolist() == [-1.0] and deep.collided == 1
    beside = score_scene(model, _top_down(0.09, 0.06, 0.02), "standard")  # 5 cm beside the box
    assert beside.labels.tolist() == [-1.0] and beside.empty == 1


def test_the_labels_as_a_policy_score_high_and_random_grasps_near_zero(scene) -> None:
    _, model, labels = scene
    good = score_scene(model, labels, "standard")
    # One object: the standard protocol judges its best 10, so precision@k falls as 10 / k past k = 10.
    perfect = precision_at_k(np.full(10, 0.2), 50).mean()
    assert good.ap > 0.8 * perfect and len(good.labels) == 10
    rng = np.random.default_rng(0)
    n = 2000
    q, _ = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    rotation = q * np.sign(np.linalg.det(q))[:, None, None]
    translation = rng.uniform([-0.1, -0.1, 0.0], [0.1, 0.1, 0.15], (n, 3))
    random = GraspArrays(
        translation, rotation, rng.uniform(0, 0.085, n), rng.uniform(0.01, 0.04, n), rng.random(n)
    )
    assert score_scene(model, random, "standard").ap < 0.05
    balanced = score_scene(model, labels, "balanced")
    assert balanced.precision.shape == (len(FRICTION_LIST), 5) and balanced.ap > 0.5


def test_precision_counts_only_labels_within_each_mu() -> None:
    p = precision_at_k(np.array([0.2, -1.0, 0.8]), 4)
    np.testing.assert_allclose(p[FRICTION_LIST.index(0.2)], [1.0, 0.5, 1 / 3, 0.25])
    np.testing.assert_allclose(p[FRICTION_LIST.index(0.8)], [1.0, 0.5, 2 / 3, 0.5])
