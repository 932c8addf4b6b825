"""Train ContactNet or ScoreNet on object crops of the training split (`harness.datagen.crops`).

The authors never released how these are trained (method facts 4.3); this is the reconstruction:

- ContactNet learns the contact pattern of good grasps near a pose: its input is the gripper posed
  by a good label grasp perturbed as a detector errs (`perturb_*`: translation, rotation about a
  random axis, width), its target the analytic D and PD of the unperturbed grasp on the crop's
  points, compared by `contact_map_loss` (the code form's target-weighted squared error);
- ScoreNet regresses ln(1 / mu) of good and bad label grasps (0 for a bad one) with Smooth L1, so
  it scores failures low, as the paper asks.

One seed decides the initial weights, the crop order (per epoch), and every crop's and gripper
point's draw (per epoch, step and slot), so the run is a function of its config and resumes exactly
(`policies.training.run`). The same schedule as the detector: Adam, OneCycleLR to `max_lr`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch

from policies.csjo.contact_map import ContactMapForm, contact_map_loss, contact_maps
from policies.csjo.contactnet import ContactNet, ContactNetConfig
from policies.csjo.gripper_points import GRIPPER_POINTS, gripper_points, pose_points
from policies.csjo.sample import CropSample
from policies.csjo.scorenet import ScoreNet, ScoreNetConfig
from policies.csjo.weights import NetName, save_net
from policies.gripper import ROBOTIQ_2F85
from policies.learned.pcr import contact_points
from policies.training.run import StepLog, TrainingRun
from policies.training.schedule import TrainingSchedule


class CropSource(Protocol):
    def __len__(self) -> int: ...

    def digest(self) -> str: ...

    def sample(self, index: int, rng: np.random.Generator, augment: bool = True) -> CropSample: ...


@dataclass(frozen=True)
class CsjoTrainConfig(TrainingSchedule):
    """Attributes (and the schedule's, `policies.training.schedule`; batch_size counts crops):
    net: which network this run trains.
    form: the contact-map form ContactNet learns (`code` or `paper`).
    max_crops: the first N crops only (small runs and tests).
    perturb_translation_m, perturb_rotation_deg, perturb_width_m: standard deviations of the
        perturbation of ContactNet's input grasps.
    """

    net: NetName = "contactnet"
    contactnet: ContactNetConfig = field(default_factory=ContactNetConfig)
    scorenet: ScoreNetConfig = field(default_factory=ScoreNetConfig)
    form: ContactMapForm = "code"
    epochs: int = 20
    batch_size: int = 8
    max_crops: int | None = None
    grasps_per_crop: int = 16
    perturb_translation_m: float = 0.005
    perturb_rotation_deg: float = 10.0
    perturb_width_m: float = 0.005

    @property
    def object_points(self) -> int:
        """Points per crop, as the trained network takes them."""
        return self.contactnet.object_points if self.net == "contactnet" else self.scorenet.object_points

    def to_json(self) -> dict[str, Any]:
        out = super().to_json()
        out.pop("scorenet" if self.net == "contactnet" else "contactnet")
        return out


def weights_name(net: NetName) -> str:
    return f"{net}.pt"


def _stack(samples: list[CropSample], name: str) -> torch.Tensor:
    return torch.from_numpy(np.stack([getattr(s, name) for s in samples]))


def _rotation_noise(rng: np.random.Generator, count: int, sigma_rad: float) -> np.ndarray:
    """(count, 3, 3) rotations about random axes by normal angles (Rodrigues)."""
    axis = rng.normal(size=(count, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = rng.normal(scale=sigma_rad, size=count)[:, None, None]
    k = np.zeros((count, 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axis[:, 2], axis[:, 1], -axis[:, 0]
    k = k - k.transpose(0, 2, 1)
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


class CsjoTrainer:
    """One ContactNet or ScoreNet training run in `out`."""

    def __init__(self, config: CsjoTrainConfig, crops: CropSource, out: Path, resume: bool = False) -> None:
        self.config, self.crops = config, crops
        self.n_crops = min(len(crops), config.max_crops or len(crops))
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(config.seed)
            self.model: ContactNet | ScoreNet = (
                ContactNet(config.contactnet) if config.net == "contactnet" else ScoreNet(config.scorenet)
            )
        record = {"train": config.to_json(), "data_sha256": crops.digest()}
        schedule = config.run_schedule(self.n_crops)

        def save(path: Path) -> None:
            save_net(self.model, path, record)

        self.training = TrainingRun(out, self.model, record, schedule, weights_name(config.net), save, resume)

    @property
    def step(self) -> int:
        return self.training.step

    @property
    def total_steps(self) -> int:
        return self.training.total_steps

    def batch(self, epoch: int, step: int) -> tuple[list[CropSample], np.random.Generator]:
        """The step's crops and the generator of its other draws."""
        c = self.config
        order = np.random.default_rng([c.seed, epoch]).permutation(self.n_crops)
        rows = order[step * c.batch_size : (step + 1) * c.batch_size]
        samples = [
            self.crops.sample(int(i), np.random.default_rng([c.seed, epoch, step, slot]), c.augment)
            for slot, i in enumerate(rows)
        ]
        return samples, np.random.default_rng([c.seed, epoch, step, len(rows)])

    def losses(self, epoch: int, step: int) -> dict[str, torch.Tensor]:
        samples, rng = self.batch(epoch, step)
        if isinstance(self.model, ContactNet):
            return contactnet_losses(self.model, samples, rng, self.config)
        return scorenet_losses(self.model, samples, rng)

    def run(self, on_step: Callable[[StepLog], None] | None = None, stop_after: int | None = None) -> Path:
        """Train to the end (or `stop_after` more steps); returns the weights path (when finished)."""
        return self.training.run(self.losses, on_step, stop_after)


def contactnet_losses(
    model: ContactNet, samples: list[CropSample], rng: np.random.Generator, config: CsjoTrainConfig
) -> dict[str, torch.Tensor]:
    """L_D + L_PD of every good grasp of the batch, its gripper input perturbed."""
    points = _stack(samples, "points")  # (B, N, 3)
    valid = torch.ones(points.shape[:2], dtype=torch.bool)
    good = _stack(samples, "good")
    crop, slot = torch.nonzero(good, as_tuple=True)
    t, rotation = _stack(samples, "translation")[crop, slot], _stack(samples, "rotation")[crop, slot]
    width, depth = _stack(samples, "width")[crop, slot], _stack(samples, "depth")[crop, slot]
    left, right = contact_points(t, rotation, width, depth, ROBOTIQ_2F85.contact_h_m)
    d, pd = contact_maps(points[crop], left, right, config.form)
    g = len(crop)
    noisy_t = t + torch.from_numpy(rng.normal(scale=config.perturb_translation_m, size=(g, 3))).float()
    turn = torch.from_numpy(_rotation_noise(rng, g, np.deg2rad(config.perturb_rotation_deg))).float()
    noisy_w = (width + torch.from_numpy(rng.normal(scale=config.perturb_width_m, size=g)).float()).clamp(
        0.0, ROBOTIQ_2F85.max_width_m
    )
    canonical = gripper_points(noisy_w.numpy(), depth.numpy(), rng.random((g, GRIPPER_POINTS, 4)))
    posed = pose_points(torch.from_numpy(canonical).float(), noisy_t, turn @ rotation)
    features, centre = model.encode_object(points, valid)
    d_hat, pd_hat = model.maps(features[crop], centre[crop], posed)
    terms = {
        "contact_d": contact_map_loss(d_hat, d, form=config.form).mean(),
        "contact_pd": contact_map_loss(pd_hat, pd, form=config.form).mean(),
    }
    return {**terms, "total": terms["contact_d"] + terms["contact_pd"]}


def scorenet_losses(
    model: ScoreNet, samples: list[CropSample], rng: np.random.Generator
) -> dict[str, torch.Tensor]:
    """Smooth L1 between ScoreNet's scores and the label scores of every grasp of the batch."""
    points = _stack(samples, "points")
    b, k = len(samples), samples[0].score.shape[0]
    crop = torch.arange(b).repeat_interleave(k)
    t, rotation = _stack(samples, "translation").reshape(-1, 3), _stack(samples, "rotation").reshape(-1, 3, 3)
    width, depth = _stack(samples, "width").reshape(-1), _stack(samples, "depth").reshape(-1)
    target = _stack(samples, "score").reshape(-1)
    canonical = gripper_points(width.numpy(), depth.numpy(), rng.random((b * k, GRIPPER_POINTS, 4)))
    valid = torch.ones(b * k, points.shape[1], dtype=torch.bool)
    score = model(points[crop], valid, t, rotation, width, depth, torch.from_numpy(canonical).float())
    loss = torch.nn.functional.smooth_l1_loss(score, target)
    good = _stack(samples, "good").reshape(-1)
    with torch.no_grad():
        gap = score[good].mean() - score[~good].mean() if (~good).any() else score[good].mean()
    return {"score": loss, "good_minus_bad": gap, "total": loss}
