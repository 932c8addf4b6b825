"""The policy contract (what a policy is) and the grasp-set tools analytic policies share.

A policy maps one observation (`policies.observation`: its keys and the object cloud) to grasps
ranked best first. Shared tools: `count_in_boxes` (gripper collision checks) and `grasp_nms`
(GraspNet's rule). Nothing here imports `harness` (data flows one way, so a policy can be developed
and tested without the simulator) or scipy (the KD-tree is passed in).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np

from policies.grasp import Grasp
from policies.observation import Observation

__all__ = [
    "BallQueryTree",
    "Observation",
    "Policy",
    "PolicyError",
    "count_in_boxes",
    "flatten_ball_query",
    "grasp_nms",
    "reset_policy",
]

# Boxes per ball-query batch in `count_in_boxes`: bounds the gathered (points, 3, 3) rotations.
_BOX_BATCH = 256


class BallQueryTree(Protocol):
    """What the box and neighbour helpers need of a KD-tree (scipy's cKDTree), so this module does
    not import scipy."""

    def query_ball_point(self, x: np.ndarray, r: float | np.ndarray) -> Any:
        """One list of point indices within r of each row of x (an object array of lists)."""
        ...


class PolicyError(ValueError):
    """A policy cannot be found, built or fed (a ValueError, so callers may catch either)."""


@runtime_checkable
class Policy(Protocol):
    """A grasp policy.

    `plan` must draw all randomness from `rng`, so a run is a pure function of the observation and
    the generator state. A policy may define `reset()` to drop per-episode state; call it through
    `reset_policy`, which tolerates policies without one.
    """

    @property
    def name(self) -> str:
        """Short identifier used in records and reports."""
        ...

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        """Grasps in the world frame, ranked best first; may be empty (no grasp found)."""
        ...


def observation_keys(policy: Policy) -> tuple[str, ...]:
    """The observation keys a policy asks for beyond the default ones (its optional
    `observation_keys` attribute; e.g. the GT mask's `cloud_instance`)."""
    return tuple(getattr(policy, "observation_keys", ()))


def reset_policy(policy: Policy) -> None:
    """Call `policy.reset()` if the policy defines one (reset is optional in the contract)."""
    reset = getattr(policy, "reset", None)
    if callable(reset):
        reset()


def grasp_nms(
    centres: np.ndarray,
    rotations: np.ndarray,
    scores: np.ndarray,
    max_distance_m: float,
    max_angle_rad: float,
    top_k: int,
    accept: Callable[[np.ndarray], np.ndarray] | None = None,
    batch: int = 64,
) -> list[int]:
    """Greedy grasp NMS as GraspNet's graspnms, over the candidates `accept` admits; best first.

    A candidate is dropped when it lies within `max_distance_m` AND `max_angle_rad` of a kept one;
    a grasp and its 180-degree roll about the approach (the same jaws, swapped) count as one
    rotation. `accept(indices) -> (n,) bool` is an expensive feasibility test (a collision check
    that does not change scores): it runs lazily, in score order and in batches, only on
    candidates no kept grasp suppresses, which gives the same result as filtering first.

    Args:
        centres (C, 3), rotations (C, 3, 3), scores (C,).

    Returns:
        at most `top_k` indices into the candidates, by descending score (ties by index).
    """
    order = np.argsort(-scores, kind="stable")
    alive = np.ones(len(order), dtype=bool)  # by rank
    verdict = np.zeros(len(order), dtype=np.int8)  # by index: 0 unknown, 1 accepted, -1 rejected
    min_trace = 1.0 + 2.0 * math.cos(max_angle_rad)
    kept: list[int] = []
    rank = 0
    while len(kept) < top_k:
        ahead = np.flatnonzero(alive[rank:])
        if len(ahead) == 0:
            break
        rank += int(ahead[0])
        i = int(order[rank])
        if accept is not None and verdict[i] == 0:
            todo = order[rank:][alive[rank:]][:batch]
            todo = todo[verdict[todo] == 0]
            verdict[todo] = np.where(accept(todo), 1, -1)
        rank += 1
        if accept is not None and verdict[i] < 0:
            continue
        kept.append(i)
        rest = order[rank:]
        near = np.linalg.norm(centres[rest] - centres[i], axis=1) < max_distance_m
        cols = np.einsum("njc,jc->nc", rotations[rest], rotations[i])  # column-wise dot products
        trace = np.maximum(cols.sum(axis=1), cols[:, 0] - cols[:, 1] - cols[:, 2])
        alive[rank:] &= ~(near & (trace > min_trace))
    return kept


def count_in_boxes(
    pts: np.ndarray, tree: BallQueryTree, centres: np.ndarray, rotations: np.ndarray, halves: np.ndarray
) -> np.ndarray:
    """(B,) points of `pts` (N, 3) inside each oriented box, boundary included (`OrientedBox.contains`).

    Boxes: centres (B, 3), rotations (B, 3, 3) box -> world, half sizes (B, 3); a ball query of each
    box's half-diagonal narrows the points before the exact test.
    """
    counts = np.zeros(len(centres), dtype=np.int64)
    for start in range(0, len(centres), _BOX_BATCH):
        sl = slice(start, start + _BOX_BATCH)
        owner, idx = flatten_ball_query(
            tree.query_ball_point(centres[sl], np.linalg.norm(halves[sl], axis=1))
        )
        if len(idx) == 0:
            continue
        local = np.einsum("ni,nik->nk", pts[idx] - centres[sl][owner], rotations[sl][owner])
        inside = np.all(np.abs(local) <= halves[sl][owner], axis=1)
        counts[sl] = np.bincount(owner[inside], minlength=len(centres[sl]))
    return counts


def flatten_ball_query(lists: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ball-query results (one index list per query point) -> flat (owner (T,), index (T,)) arrays."""
    lengths = np.fromiter((len(x) for x in lists), dtype=np.intp, count=len(lists))
    if lengths.sum() == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    return np.repeat(np.arange(len(lists)), lengths), np.concatenate([np.asarray(x, np.intp) for x in lists])
