"""Policies for runner tests: a scripted top-down grasp from the cloud, and two broken ones."""

from __future__ import annotations

import numpy as np

from policies.base import Observation, observation_cloud
from policies.grasp import Grasp

TOP_DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])


class TopDown:
    """Grasp the highest cloud point's column, top-down, 5 cm wide: works on the runner's boxes."""

    name = "topdown"

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        points, _ = observation_cloud(observation)
        if len(points) == 0:
            return []
        top = points[np.argmax(points[:, 2])]
        near = points[np.linalg.norm(points[:, :2] - top[:2], axis=1) < 0.04]
        centre = near[:, :2].mean(axis=0)
        jitter = rng.normal(0.0, 0.002, 2)
        return [Grasp(np.array([*(centre + jitter), near[:, 2].max()]), TOP_DOWN, 0.08, 0.03, 1.0)]


class Raising:
    name = "raising"

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        raise RuntimeError("planner crashed")


class NotAGrasp:
    name = "not_a_grasp"

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        return [float("nan")]  # type: ignore[list-item]
