"""GraspNet-1Billion AP of one scene's grasps: selection, judging and precision@k (method-facts 5).

Two protocols, both printed by `graspbench eval-ap`:

- standard (graspnetAPI): clip widths, grasp NMS (3 cm and 30 degrees), the top 10 per object,
  then only grasps scoring at least the scene's 50th best: K = 50;
- object-balanced (the authors' `evaluate.py`): NMS, the top 5 per object, no global cut:
  K = 5 x the number of objects.

A judged grasp's label is -1 if it collides (or is empty), else its force-closure mu. For every mu
of the friction list, precision@k = #{0 < label <= mu among the k best} / k, with k as the
denominator even where fewer grasps exist; the scene's AP is the mean over k = 1..K and over mu;
AP0.4 and AP0.8 are the means over k at one mu.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from harness.ap.judge import (
    EVAL_MAX_WIDTH_M,
    FRICTION_LIST,
    GraspArrays,
    SceneModel,
    assign_objects,
    collisions,
    friction_labels,
)
from policies.base import grasp_nms

Protocol = Literal["standard", "balanced"]
PROTOCOLS: tuple[str, ...] = get_args(Protocol)
NMS_DISTANCE_M = 0.03
NMS_ANGLE_RAD = math.radians(30.0)
STANDARD_PER_OBJECT = 10
STANDARD_TOP_K = 50
BALANCED_PER_OBJECT = 5


@dataclass(frozen=True)
class SceneScore:
    """One scene's result under one protocol.

    Attributes:
        precision: (len(FRICTION_LIST), K) precision@k per mu.
        labels: (n,) judged labels of the selected grasps, best score first (-1: collision or no
            force closure; n <= K).
        collided, empty: how many selected grasps collided, and how many of those were empty.
    """

    precision: np.ndarray
    labels: np.ndarray
    collided: int
    empty: int

    @property
    def ap(self) -> float:
        return float(self.precision.mean())

    def ap_at(self, mu: float) -> float:
        return float(self.precision[FRICTION_LIST.index(mu)].mean())


def select(
    grasps: GraspArrays, objects: np.ndarray, n_objects: int, protocol: Protocol
) -> tuple[np.ndarray, int]:
    """(indices best first, K) of the grasps a protocol judges."""
    if protocol not in PROTOCOLS:
        raise ValueError(f"unknown AP protocol {protocol!r}; choose one of {PROTOCOLS}")
    if len(grasps) == 0:
        top_k = STANDARD_TOP_K if protocol == "standard" else BALANCED_PER_OBJECT * n_objects
        return np.zeros(0, dtype=np.int64), top_k
    kept = np.asarray(
        grasp_nms(
            grasps.translation, grasps.rotation, grasps.score, NMS_DISTANCE_M, NMS_ANGLE_RAD, len(grasps)
        ),
        dtype=np.int64,
    )
    per_object = STANDARD_PER_OBJECT if protocol == "standard" else BALANCED_PER_OBJECT
    chosen = []
    for k in range(n_objects):
        chosen.extend(kept[objects[kept] == k][:per_object].tolist())  # kept is best first
    chosen_arr = np.asarray(chosen, dtype=np.int64)
    chosen_arr = chosen_arr[np.argsort(-grasps.score[chosen_arr], kind="stable")]
    if protocol == "standard":
        if len(chosen_arr) > STANDARD_TOP_K:
            threshold = grasps.score[chosen_arr[STANDARD_TOP_K - 1]]
            chosen_arr = chosen_arr[grasps.score[chosen_arr] >= threshold]
        return chosen_arr, STANDARD_TOP_K
    return chosen_arr, BALANCED_PER_OBJECT * n_objects


def precision_at_k(labels: np.ndarray, top_k: int) -> np.ndarray:
    """(len(FRICTION_LIST), top_k) precision@k of labels sorted best score first."""
    friction = np.asarray(FRICTION_LIST)[:, None]
    labels = np.asarray(labels, np.float64)[:top_k]
    good = (labels[None, :] > 0.0) & (labels[None, :] <= friction + 1e-9)
    counts = np.zeros((len(FRICTION_LIST), top_k))
    if len(labels):
        counts[:, : len(labels)] = np.cumsum(good, axis=1)
        counts[:, len(labels) :] = counts[:, len(labels) - 1 : len(labels)]
    return counts / np.arange(1, top_k + 1)


def score_scene(model: SceneModel, grasps: GraspArrays, protocol: Protocol) -> SceneScore:
    """Select, judge and score one scene's grasps (module docstring)."""
    clipped = GraspArrays(
        grasps.translation,
        grasps.rotation,
        np.clip(grasps.width_m, 0.0, EVAL_MAX_WIDTH_M),
        grasps.depth_m,
        grasps.score,
    )
    n_objects = len(model.fields)
    objects = assign_objects(model, clipped) if len(clipped) else np.zeros(0, dtype=np.int64)
    chosen, top_k = select(clipped, objects, n_objects, protocol)
    if len(chosen) == 0:
        return SceneScore(np.zeros((len(FRICTION_LIST), top_k)), np.zeros(0), 0, 0)
    picked, owners = clipped.take(chosen), objects[chosen]
    collided, empty = collisions(model, picked, owners)
    labels = friction_labels(model, picked, owners)
    bad = collided | empty
    labels = np.where(bad, -1.0, labels)
    return SceneScore(precision_at_k(labels, top_k), labels, int(bad.sum()), int(empty.sum()))
