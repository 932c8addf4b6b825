"""The trained detector as a policy: `baseline` (L_grasp) and `pcr` (L_grasp + phi L_PCR).

The detector sees the whole fused cloud, table included (it learned objectness from it), with
`n_points` drawn from the policy's generator; its decoded grasps go through GraspNet NMS and the
best `top_k` are returned, widths clipped to the 2F-85's stroke. Weights are a shipped name
(`policies/learned/weights/<name>.pt`) or a path; the model is loaded once, on first use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import torch

from policies.grasp import Grasp
from policies.gripper import ROBOTIQ_2F85, GripperSpec
from policies.learned.checkpoint import load_detector
from policies.learned.decode import decode, ranked_grasps
from policies.learned.detector import GraspDetector
from policies.observation import Observation, observation_cloud

SHIPPED = ("baseline", "pcr")


def weights_path(weights: str) -> Path:
    """A shipped model's file (`baseline`, `pcr`) or the path given."""
    if weights in SHIPPED:
        return Path(str(resources.files("policies.learned") / "weights" / f"{weights}.pt"))
    return Path(weights)


@dataclass(frozen=True)
class DetectorPolicyConfig:
    """Attributes:
    weights: a shipped model name (baseline, pcr) or a weights file.
    top_k: grasps returned after NMS.
    device: "cpu", "cuda" or "auto" (CUDA when present).
    threads: torch CPU threads (None: torch's default).
    """

    weights: str = "baseline"
    top_k: int = 50
    device: str = "auto"
    threads: int | None = None


class DetectorPolicy:
    """The learned 6-DoF detector (`policies.learned.detector`)."""

    def __init__(
        self, config: DetectorPolicyConfig | None = None, gripper: GripperSpec = ROBOTIQ_2F85
    ) -> None:
        self.config = config or DetectorPolicyConfig()
        self.gripper = gripper
        self._model: GraspDetector | None = None
        self.name = self.config.weights if self.config.weights in SHIPPED else Path(self.config.weights).stem

    def model(self) -> GraspDetector:
        if self._model is None:
            device = self.config.device
            if device == "auto":
                device = "cuda" if torch.cuda.is_available() else "cpu"
            if self.config.threads is not None:
                torch.set_num_threads(self.config.threads)
            self._model = load_detector(weights_path(self.config.weights), device)
        return self._model

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        points, normals = observation_cloud(observation, clearance_m=-math.inf)
        if len(points) == 0:
            return []
        model = self.model()
        n = model.config.n_points
        rows = rng.choice(len(points), n, replace=len(points) < n)
        device = next(model.parameters()).device
        tensor = torch.from_numpy(points[rows].astype(np.float32))[None].to(device)
        normal = torch.from_numpy(normals[rows].astype(np.float32))[None].to(device)
        with torch.inference_mode():
            decoded = decode(model(tensor, normal), model.config)[0]
        return ranked_grasps(decoded, model.config, self.config.top_k)
