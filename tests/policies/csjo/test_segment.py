"""The predicted mask: separate objects are separate components, touching ones merge, the table is none."""

from __future__ import annotations

import numpy as np

from policies.csjo.segment import segment_objects


def _box_cloud(centre: tuple[float, float], rng: np.random.Generator, n: int = 400) -> np.ndarray:
    half = np.array([0.02, 0.02, 0.03])
    local = rng.uniform(-1, 1, (n, 3)) * half
    axis = rng.integers(0, 3, n)
    local[np.arange(n), axis] = np.sign(rng.uniform(-1, 1, n)) * half[axis]
    return local + np.array([centre[0], centre[1], 0.03])


def test_separate_boxes_are_separate_objects_and_the_table_is_none() -> None:
    rng = np.random.default_rng(0)
    table = np.column_stack([rng.uniform(-0.2, 0.2, (500, 2)), np.zeros(500)])
    a, b = _box_cloud((-0.08, 0.0), rng), _box_cloud((0.08, 0.0), rng)
    labels = segment_objects(np.concatenate([table, a, b]), table_top_z=0.0)
    assert np.all(labels[:500] == -1)
    la, lb = labels[500:900], labels[900:]
    assert len(np.unique(la[la >= 0])) == 1 and len(np.unique(lb[lb >= 0])) == 1
    assert la[la >= 0][0] != lb[lb >= 0][0]
    # Every point clear of the table belongs to its box (the bottom face lies on the table).
    assert np.all(la[a[:, 2] > 0.01] >= 0) and np.all(lb[b[:, 2] > 0.01] >= 0)


def test_touching_boxes_merge_and_specks_are_dropped() -> None:
    rng = np.random.default_rng(1)
    a, b = _box_cloud((0.0, 0.0), rng), _box_cloud((0.04, 0.0), rng)
    speck = np.array([[0.3, 0.3, 0.05], [0.3, 0.301, 0.05]])
    labels = segment_objects(np.concatenate([a, b, speck]), table_top_z=0.0)
    assert len(np.unique(labels[:800][labels[:800] >= 0])) == 1
    assert np.all(labels[800:] == -1)
