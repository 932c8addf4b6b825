"""Train the detector, with or without PCR: one seed, deterministic on CPU, exactly resumable.

Schedule (method facts 3.4): Adam, OneCycleLR to `max_lr` over all steps, batch 2, BatchNorm
momentum 0.5 x 0.5^(epoch // 2) floored at 0.001. An epoch visits every scene once in an order
drawn from (seed, epoch); each sample's draws come from (seed, epoch, step, slot), so a run is a
function of its config. The run folder's checkpoints, loss records and resume rules are
`policies.training.run`'s; the final weights go to `detector.pt`.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from policies.learned.batch import SampleSource, TrainingBatch, collate
from policies.learned.checkpoint import save_weights
from policies.learned.config import DetectorConfig
from policies.learned.detector import GraspDetector
from policies.learned.losses import LossWeights, grasp_losses
from policies.learned.pcr import PcrConfig, pcr_losses
from policies.learned.targets import seed_targets
from policies.training.run import (
    CHECKPOINT,
    LOSSES_CSV,
    SESSIONS,
    StepLog,
    TrainingError,
    TrainingRun,
    cpu_name,
)
from policies.training.schedule import TrainingSchedule

__all__ = ["CHECKPOINT", "LOSSES_CSV", "SESSIONS", "WEIGHTS", "StepLog", "TrainConfig", "Trainer",
           "TrainingError", "cpu_name", "step_losses"]  # fmt: skip

WEIGHTS = "detector.pt"
BN_MOMENTUM_INIT, BN_DECAY, BN_DECAY_EPOCHS, BN_MOMENTUM_MIN = 0.5, 0.5, 2, 0.001


@dataclass(frozen=True)
class TrainConfig(TrainingSchedule):
    """Attributes (and the schedule's, `policies.training.schedule`; the authors: 360 epochs of 30
    scenes, batch 2, 1e-3):
    pcr: add phi x L_PCR (`pcr_config`) to L_grasp.
    max_scenes: train on the split's first N scenes only (small runs and tests).
    """

    pcr: bool = False
    pcr_config: PcrConfig = field(default_factory=PcrConfig)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    losses: LossWeights = field(default_factory=LossWeights)
    max_scenes: int | None = None

    def to_json(self) -> dict[str, Any]:
        out = super().to_json()
        out["detector"] = self.detector.to_json()
        return json.loads(json.dumps(out))


def _bn_momentum(model: torch.nn.Module, epoch: int) -> None:
    momentum = max(BN_MOMENTUM_INIT * BN_DECAY ** (epoch // BN_DECAY_EPOCHS), BN_MOMENTUM_MIN)
    for module in model.modules():
        if isinstance(module, torch.nn.modules.batchnorm._BatchNorm):
            module.momentum = momentum


def step_losses(model: GraspDetector, batch: TrainingBatch, config: TrainConfig) -> dict[str, torch.Tensor]:
    """One forward pass and every loss term; `total` is what is minimised."""
    stage = model.seed_stage(batch.points, batch.normals)
    on_object = torch.gather(batch.objectness, 1, stage.seed_index).bool()
    targets = seed_targets(batch.labels, stage.seed_xyz.detach(), on_object, stage.view.detach())
    out = model.grasp_stage(stage, targets.matched_view)
    terms = grasp_losses(out, targets, batch.objectness, batch.graspness, config.losses)
    if config.pcr:
        pcr = pcr_losses(out, targets, batch.sdfs, config.detector, config.pcr_config)
        terms = {**terms, **pcr, "total": terms["total"] + config.pcr_config.weight * pcr["pcr"]}
    return terms


class Trainer:
    """One detector training run in `out` (its checkpoint, losses, plot and weights)."""

    def __init__(self, config: TrainConfig, scenes: SampleSource, out: Path, resume: bool = False) -> None:
        """`scenes`: the training set (`harness.datagen.samples.TrainingScenes` of a datagen split,
        drawing `config.detector.n_points` points per sample)."""
        self.config, self.out, self.scenes = config, out, scenes
        self.n_scenes = min(len(self.scenes), config.max_scenes or len(self.scenes))
        with torch.random.fork_rng(devices=[]):  # the seed decides the initial weights, not the caller's RNG
            torch.manual_seed(config.seed)
            self.model = GraspDetector(config.detector)
        record = {"train": config.to_json(), "data_sha256": scenes.digest()}
        schedule = config.run_schedule(self.n_scenes)

        def save(path: Path) -> None:
            save_weights(self.model, path, record)

        self.training = TrainingRun(out, self.model, record, schedule, WEIGHTS, save, resume)

    @property
    def step(self) -> int:
        return self.training.step

    @property
    def total_steps(self) -> int:
        return self.training.total_steps

    def batch(self, epoch: int, step: int) -> TrainingBatch:
        order = np.random.default_rng([self.config.seed, epoch]).permutation(self.n_scenes)
        rows = order[step * self.config.batch_size : (step + 1) * self.config.batch_size]
        rngs = [np.random.default_rng([self.config.seed, epoch, step, slot]) for slot in range(len(rows))]
        return collate(
            [self.scenes.sample(int(i), g, self.config.augment) for i, g in zip(rows, rngs, strict=True)]
        )

    def _losses(self, epoch: int, step: int) -> dict[str, torch.Tensor]:
        _bn_momentum(self.model, epoch)
        return step_losses(self.model, self.batch(epoch, step), self.config)

    def run(self, on_step: Callable[[StepLog], None] | None = None, stop_after: int | None = None) -> Path:
        """Train to the end (or `stop_after` more steps); returns the weights path (when finished)."""
        return self.training.run(self._losses, on_step, stop_after)
