"""The trained detector as a policy: `baseline` (L_grasp) and `pcr` (L_grasp + phi L_PCR).

The detector sees the whole fused cloud, table included (it learned objectness from it), with
`n_points` drawn from the policy's generator; its decoded grasps go through GraspNet NMS and the
best `top_k` are returned, widths clipped to the 2F-85's stroke. Weights are a shipped name
(`policies/learned/weights/<name>.pt`) or a path; they are loaded when the policy is built, so a
missing or broken file stops a run before its first trial.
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
from policies.learned.checkpoint import WeightsError, load_detector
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
        weights = self.config.weights
        self.name = weights if weights in SHIPPED else Path(weights).stem
        path = weights_path(weights)
        if weights in SHIPPED and not path.is_file():
            flag = "--pcr" if weights == "pcr" else "--no-pcr"
            raise WeightsError(
                f"the {weights!r} detector weights are not shipped in this install ({path}); train "
                f"them with `graspbench train detector {flag} --out runs/{weights}` and then "
                f"`graspbench train ship --out runs/{weights} --name {weights}`, or pass weights=PATH"
            )
        device = self.config.device
        if device == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        if self.config.threads is not None:
            torch.set_num_threads(self.config.threads)
        self._model = load_detector(path, device)

    def model(self) -> GraspDetector:
        """The loaded detector, in eval mode."""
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
