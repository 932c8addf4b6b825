"""The detector refined by C-SJO as a policy: `pcr+csjo`, `baseline+csjo` and the Table 2 ablations.

As the authors' `optimization.py` (method facts 4.4): the detector's grasps after NMS are assigned
to the object whose points lie nearest their centre, the best `per_object` of each object are
refined together on that object's points (`Refiner`), and only those are returned, best first.
Object points come from a mask: `gt`, the simulator's instance of each cloud point (the
observation's `cloud_instance`, which a run adds when this policy asks for it through
`observation_keys`), or `predicted`, connected components of the cloud alone (`segment`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

import numpy as np
import torch
from scipy.spatial import KDTree

from policies.base import PolicyError
from policies.csjo.contactnet import ContactNet
from policies.csjo.grasp_tensors import GraspTensors
from policies.csjo.refine import CsjoConfig, Refiner
from policies.csjo.scorenet import ScoreNet
from policies.csjo.segment import segment_objects
from policies.csjo.weights import load_net
from policies.grasp import MAX_GRASP_WIDTH_M, Grasp
from policies.gripper import ROBOTIQ_2F85, GripperSpec
from policies.learned.policy import DetectorPolicy, DetectorPolicyConfig
from policies.learned.rotation import approach_angle_to_matrix
from policies.observation import CLOUD, CLOUD_INSTANCE, CLOUD_MASK, Observation, table_top_z
from policies.stages import PlanStage

# A grasp whose centre is farther than this from every masked object point belongs to no object.
ASSIGN_MAX_M = 0.02
# Every this many optimisation steps a point of each grasp's path is kept for recordings.
PATH_STRIDE = 10
MaskKind = Literal["gt", "predicted"]


@dataclass(frozen=True)
class CsjoPolicyConfig:
    """Attributes:
    detector: the detector's weights (shipped `pcr` or `baseline`, or a file).
    contactnet, scorenet: their weights files (None: the shipped ones).
    mask: object points from the simulator's `gt` instances or the `predicted` segmentation.
    ablation: `full` or one of `CsjoConfig.ablation`'s (no-contact, no-score, euclidean).
    paper_text: the objective as the paper's text gives it (beta 0.01, clamped score term).
    per_object: grasps refined per object (the authors: 5); candidates: the detector's top_k.
    iterations: Adam steps per refinement (the authors: 300).
    threads: torch CPU threads (None: torch's default).
    """

    detector: str = "pcr"
    contactnet: str | None = None
    scorenet: str | None = None
    mask: MaskKind = "gt"
    ablation: str = "full"
    paper_text: bool = False
    per_object: int = 5
    candidates: int = 50
    iterations: int = 300
    threads: int | None = None


def in_plane_angles(rotation: torch.Tensor) -> torch.Tensor:
    """(G,) GraspNet in-plane angles of rotations (G, 3, 3): `approach_angle_to_matrix`'s inverse."""
    base = approach_angle_to_matrix(rotation[:, :, 0], torch.zeros_like(rotation[:, 0, 0]))
    closing = rotation[:, :, 1]
    return torch.atan2((closing * base[:, :, 2]).sum(-1), (closing * base[:, :, 1]).sum(-1))


class CsjoPolicy:
    """The detector's grasps, refined by C-SJO on their objects' points."""

    def __init__(self, config: CsjoPolicyConfig | None = None, gripper: GripperSpec = ROBOTIQ_2F85) -> None:
        self.config = c = config or CsjoPolicyConfig()
        if c.mask not in ("gt", "predicted"):
            raise PolicyError(f"unknown C-SJO mask {c.mask!r}; valid: gt, predicted")
        if c.iterations < 0:
            raise PolicyError(f"C-SJO iterations must be >= 0 (0: no refinement), got {c.iterations}")
        base = CsjoConfig.paper_text() if c.paper_text else CsjoConfig()
        try:
            csjo = replace(base.ablation(c.ablation), iterations=c.iterations, record_path=True)
        except ValueError as exc:
            raise PolicyError(str(exc)) from exc
        self.detector = DetectorPolicy(
            DetectorPolicyConfig(weights=c.detector, top_k=c.candidates, device="cpu", threads=c.threads),
            gripper,
        )
        contactnet = load_net("contactnet", Path(c.contactnet) if c.contactnet else None)
        scorenet = load_net("scorenet", Path(c.scorenet) if c.scorenet else None)
        assert isinstance(contactnet, ContactNet) and isinstance(scorenet, ScoreNet)
        self.refiner = Refiner(contactnet, scorenet, csjo, gripper)
        self.object_points = contactnet.config.object_points
        suffix = "" if c.ablation == "full" else f"-{c.ablation}"
        suffix += "-predicted-mask" if c.mask == "predicted" else ""
        if c.iterations != CsjoPolicyConfig.iterations:  # results are stored by name: keep them apart
            suffix += "-unrefined" if c.iterations == 0 else f"-{c.iterations}-steps"
        self.name = f"{self.detector.name}+csjo{suffix}"
        self.last_stages: tuple[PlanStage, ...] = ()

    @property
    def observation_keys(self) -> tuple[str, ...]:
        """What this policy needs beyond the cloud: the GT mask's per-point instances."""
        return (CLOUD_INSTANCE,) if self.config.mask == "gt" else ()

    def _objects(self, observation: Observation) -> tuple[np.ndarray, np.ndarray]:
        """(points (M, 3), object index (M,)) of the observation's valid cloud rows."""
        if CLOUD not in observation:
            raise PolicyError("C-SJO needs the observation's cloud (an observation with cloud=True)")
        points = np.asarray(observation[CLOUD], np.float64).reshape(-1, 3)
        valid = np.ones(len(points), bool)
        if CLOUD_MASK in observation:
            valid = np.asarray(observation[CLOUD_MASK]).reshape(-1).astype(bool)
        if self.config.mask == "gt":
            if CLOUD_INSTANCE not in observation:
                raise PolicyError(
                    "C-SJO with the GT mask needs the observation's cloud_instance (ObservationConfig("
                    "cloud_instances=True); `graspbench run` adds it), or use mask='predicted'"
                )
            instance = np.asarray(observation[CLOUD_INSTANCE]).reshape(-1)[valid]
        else:
            instance = segment_objects(points[valid], table_top_z(observation))
        return points[valid], instance

    def _chosen(self, grasps: list[Grasp], points: np.ndarray, instance: np.ndarray) -> list[tuple[int, int]]:
        """(grasp index, object) of the best `per_object` grasps of each object, in grasp order."""
        tree = KDTree(points)
        distance, nearest = tree.query(np.stack([g.translation for g in grasps]))
        owner = np.where(np.asarray(distance) <= ASSIGN_MAX_M, instance[np.asarray(nearest)], -1)
        chosen: list[tuple[int, int]] = []
        for obj in np.unique(owner[owner >= 0]):
            rows = np.flatnonzero(owner == obj)
            best = rows[np.argsort([-grasps[r].score for r in rows], kind="stable")][: self.config.per_object]
            chosen += [(int(r), int(obj)) for r in best]
        return sorted(chosen)

    def plan(self, observation: Observation, rng: np.random.Generator) -> list[Grasp]:
        """The refined grasps, best first; `last_stages` keeps them before and after (recordings)."""
        self.last_stages = ()
        grasps = self.detector.plan(observation, rng)
        points, instance = self._objects(observation)
        points, instance = points[instance >= 0], instance[instance >= 0]
        if not grasps or len(points) == 0:
            return []
        chosen = self._chosen(grasps, points, instance)
        if not chosen:
            return []
        picked = [grasps[i] for i, _ in chosen]
        crops = []
        for _, obj in chosen:
            own = points[instance == obj]
            crops.append(own[rng.choice(len(own), self.object_points, replace=len(own) < self.object_points)])
        object_points = torch.from_numpy(np.stack(crops).astype(np.float32))
        valid = torch.ones(object_points.shape[:2], dtype=torch.bool)
        refinement = self.refiner.refine(_tensors(picked), object_points, valid, rng.spawn(len(picked)))
        refined = refinement.grasps
        out = []
        for i, original in enumerate(picked):
            width = float(np.clip(float(refined.width[i]), 0.0, MAX_GRASP_WIDTH_M))
            approach, t = refined.approach[i].double().numpy(), refined.translation[i].double().numpy()
            angle, depth = float(refined.angle[i]), float(refined.depth[i])
            out.append(Grasp.from_approach(approach, angle, t, width, depth, original.score))
        assert refinement.path is not None  # the refiner records it (record_path)
        self.last_stages = (
            PlanStage("detector", tuple(picked)),
            PlanStage(
                "refined",
                tuple(out),
                tuple(bool(a) for a in refinement.accepted),
                refinement.path[:, ::PATH_STRIDE, :3].double().numpy(),
            ),
        )
        return sorted(out, key=lambda g: -g.score)


def _tensors(grasps: list[Grasp]) -> GraspTensors:
    rotation = torch.from_numpy(np.stack([g.rotation for g in grasps]).astype(np.float32))
    return GraspTensors(
        translation=torch.from_numpy(np.stack([g.translation for g in grasps]).astype(np.float32)),
        approach=rotation[:, :, 0].clone(),
        angle=torch.remainder(in_plane_angles(rotation), math.pi),
        width=torch.tensor([g.width_m for g in grasps], dtype=torch.float32),
        depth=torch.tensor([g.depth_m for g in grasps], dtype=torch.float32),
        score=torch.tensor([g.score for g in grasps], dtype=torch.float32),
    )
