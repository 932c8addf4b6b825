"""Policies for runner tests: a scripted top-down grasp from the cloud, and two broken ones."""

from __future__ import annotations

import os

import numpy as np

from policies.grasp import Grasp
from policies.observation import Observation, observation_cloud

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


#: A grasp point far outside any workspace box: the action space refuses it.
FAR_AWAY_M = np.array([50.0, 50.0, 50.0])


class OffWorkspaceFirst(TopDown):
    """TopDown's grasp, ranked behind one 50 m away that the cell cannot execute."""

    name = "off_workspace_first"

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        good = super().plan(observation, rng)
        return [Grasp(FAR_AWAY_M, TOP_DOWN, 0.08, 0.03, 2.0), *good]


class OnlyOffWorkspace:
    name = "only_off_workspace"

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        return [Grasp(FAR_AWAY_M, TOP_DOWN, 0.08, 0.03, 1.0)]


class Raising:
    name = "raising"

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        raise RuntimeError("planner crashed")


class NotAGrasp:
    name = "not_a_grasp"

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        return [float("nan")]  # type: ignore[list-item]


class DiesOnce(TopDown):
    """TopDown, except that the first plan call of the whole run kills its worker process.

    "First" across processes: the worker claims the marker file named by $DIE_ONCE_MARKER
    (exclusive create) and dies; later calls find it claimed and plan as TopDown.
    """

    name = "dies_once"

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        try:
            fd = os.open(os.environ["DIE_ONCE_MARKER"], os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return super().plan(observation, rng)
        os.close(fd)
        os._exit(3)


class Nothing:
    """Never proposes a grasp: exercises the stop rules."""

    name = "nothing"

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        return []


class NeedsMasks(TopDown):
    """Asks for the GT masks and plans only when they came: a run must add `cloud_instance`."""

    name = "needs_masks"
    observation_keys = ("cloud_instance",)

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        if "cloud_instance" not in observation:
            raise RuntimeError("no cloud_instance in the observation")
        return super().plan(observation, rng)
