"""A complete graspbench policy in one file: grasp the highest object from above, across its narrow side.

Run it beside `antipodal` from the repository root (docs/guide/add-a-policy.md):

    PYTHONPATH=docs/examples graspbench run --policies top_down_policy:TopDownPolicy antipodal --quick

A policy needs a `name` and `plan(observation, rng) -> list[Grasp]`, best first; this one proposes
a single grasp. It imports only `policies` (never `harness`), so it can be developed and unit
tested without the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from policies.grasp import MAX_GRASP_WIDTH_M, Grasp
from policies.observation import Observation, observation_cloud


@dataclass(frozen=True)
class TopDownConfig:
    """Settings, with units in their names; `get_policy(spec, **fields)` sets them by keyword."""

    top_band_m: float = 0.02  # points this far below the highest one are the part the jaws close on
    depth_m: float = 0.02  # how far the fingertips reach below the top
    margin_m: float = 0.01  # opening beyond the measured extent, for noise and approach error


class TopDownPolicy:
    """Top-down grasp at the centre of the highest points, closing along their narrowest direction."""

    name = "top-down"

    def __init__(self, config: TopDownConfig | None = None) -> None:
        self.config = config or TopDownConfig()

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        """One grasp, or none when the cloud is empty or the top is wider than the stroke.

        Deterministic, so `rng` is unused: a policy that samples must draw only from it.
        """
        points, _ = observation_cloud(observation)  # (M, 3) object points, table removed
        if len(points) < 3:
            return []
        top_z = points[:, 2].max()
        band = points[points[:, 2] > top_z - self.config.top_band_m]
        centre = band.mean(axis=0)
        xy = band[:, :2] - centre[:2]
        if len(band) < 3:
            return []
        _, axes = np.linalg.eigh(np.cov(xy.T))  # columns: horizontal directions, narrowest first
        narrow = axes[:, 0]
        width = float(np.ptp(xy @ narrow)) + self.config.margin_m
        if width > MAX_GRASP_WIDTH_M:
            return []
        approach = np.array([0.0, 0.0, -1.0])
        closing = np.array([narrow[0], narrow[1], 0.0])
        rotation = np.column_stack([approach, closing, np.cross(approach, closing)])
        translation = np.array([centre[0], centre[1], top_z])
        return [Grasp(translation, rotation, width, self.config.depth_m, score=1.0)]
