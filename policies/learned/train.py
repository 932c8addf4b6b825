"""Train the detector, with or without PCR: one seed, deterministic on CPU, exactly resumable.

Schedule (method facts 3.4): Adam, OneCycleLR to `max_lr` over all steps, batch 2, BatchNorm
momentum 0.5 x 0.5^(epoch // 2) floored at 0.001. An epoch visits every scene once in an order
drawn from (seed, epoch); each sample's draws come from (seed, epoch, step, slot), so a run is a
function of its config, and resuming from a checkpoint replays nothing and skips nothing.
Checkpoints (`checkpoint.pt`) are written every `checkpoint_every_s`, on Ctrl-C and at the end; the
losses of every step go to `losses.csv` (rows past the checkpoint are dropped on resume) and a
plot to `losses.png`; the final weights to `detector.pt`.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import torch

from harness.errors import GraspbenchError
from policies.learned.batch import SampleSource, TrainingBatch, collate
from policies.learned.checkpoint import atomic_save, load_file, save_weights
from policies.learned.config import DetectorConfig
from policies.learned.detector import GraspDetector
from policies.learned.losses import LossWeights, grasp_losses
from policies.learned.pcr import PcrConfig, pcr_losses
from policies.learned.plot import plot_losses
from policies.learned.targets import seed_targets

CHECKPOINT = "checkpoint.pt"
LOSSES_CSV = "losses.csv"
WEIGHTS = "detector.pt"
CONFIG_JSON = "train_config.json"
SESSIONS = "sessions.jsonl"
BN_MOMENTUM_INIT, BN_DECAY, BN_DECAY_EPOCHS, BN_MOMENTUM_MIN = 0.5, 0.5, 2, 0.001


class TrainingError(GraspbenchError):
    """Training cannot start or continue (a config that differs from the run's, a loss gone NaN)."""


def cpu_name() -> str:
    """The CPU model, for the records a run and its card keep."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


@dataclass(frozen=True)
class TrainConfig:
    """Attributes:
    pcr: add phi x L_PCR (`pcr_config`) to L_grasp.
    epochs, batch_size, max_lr: the schedule (the authors: 360 epochs of 30 scenes, batch 2, 1e-3).
    seed: the one seed every draw comes from.
    checkpoint_every_s: wall time between checkpoints (at most 10 minutes is lost to a kill -9).
    threads: torch CPU threads.
    augment: random yaw of each sample.
    max_scenes: train on the split's first N scenes only (small runs and tests).
    """

    pcr: bool = False
    pcr_config: PcrConfig = field(default_factory=PcrConfig)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    losses: LossWeights = field(default_factory=LossWeights)
    epochs: int = 12
    batch_size: int = 2
    max_lr: float = 1e-3
    seed: int = 0
    checkpoint_every_s: float = 300.0
    threads: int = 2
    augment: bool = True
    max_scenes: int | None = None

    def to_json(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["detector"] = self.detector.to_json()
        out.pop("threads")  # how fast, not what is learned
        out.pop("checkpoint_every_s")
        return json.loads(json.dumps(out))


@dataclass
class StepLog:
    epoch: int
    step: int
    lr: float
    seconds: float
    terms: dict[str, float]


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
    """One training run in `out` (its checkpoint, losses, plot and weights)."""

    def __init__(self, config: TrainConfig, scenes: SampleSource, out: Path, resume: bool = False) -> None:
        """`scenes`: the training set (`harness.datagen.samples.TrainingScenes` of a datagen split,
        drawing `config.detector.n_points` points per sample)."""
        self.config, self.out = config, out
        self.scenes = scenes
        self.n_scenes = min(len(self.scenes), config.max_scenes or len(self.scenes))
        self.steps_per_epoch = math.ceil(self.n_scenes / config.batch_size)
        self.total_steps = config.epochs * self.steps_per_epoch
        with torch.random.fork_rng(devices=[]):  # the seed decides the initial weights, not the caller's RNG
            torch.manual_seed(config.seed)
            self.model = GraspDetector(config.detector)
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=config.max_lr)
        self.schedule = torch.optim.lr_scheduler.OneCycleLR(
            self.optimizer, config.max_lr, total_steps=self.total_steps
        )
        self.step = 0
        self._setup(resume)
        self._record_session()

    def _record_session(self) -> None:
        """Append this (re)start's machine to sessions.jsonl, for the model card."""
        record = {"started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                  "from_step": self.step, "cpu": cpu_name(), "threads": self.config.threads,
                  "torch": torch.__version__}  # fmt: skip
        with (self.out / SESSIONS).open("a") as fh:
            fh.write(json.dumps(record) + "\n")

    def _setup(self, resume: bool) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        recorded = self.out / CONFIG_JSON
        mine = {
            "train": self.config.to_json(),
            "data_sha256": self.scenes.digest(),
        }
        checkpoint = self.out / CHECKPOINT
        if not resume:
            if checkpoint.is_file():
                raise TrainingError(
                    f"{self.out} already holds a run ({checkpoint}); pass --resume or another --out"
                )
            recorded.write_text(json.dumps(mine, indent=1))
            (self.out / LOSSES_CSV).unlink(missing_ok=True)
            (self.out / SESSIONS).unlink(missing_ok=True)
            return
        if not recorded.is_file() or json.loads(recorded.read_text()) != mine:
            raise TrainingError(
                f"{self.out} holds a run of another config or data ({recorded}); "
                "resume with the same options and data, or choose another --out"
            )
        if checkpoint.is_file():
            state = load_file(checkpoint, "training checkpoint")
            self.model.load_state_dict(state["model"])
            self.optimizer.load_state_dict(state["optimizer"])
            self.schedule.load_state_dict(state["schedule"])
            self.step = int(state["step"])
        self._trim_csv()

    def _trim_csv(self) -> None:
        path = self.out / LOSSES_CSV
        if path.is_file():
            rows = list(csv.DictReader(path.open()))
            kept = [r for r in rows if int(r["global_step"]) < self.step]
            if kept:
                with path.open("w", newline="") as fh:
                    writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
                    writer.writeheader()
                    writer.writerows(kept)
            else:
                path.unlink()

    def checkpoint(self) -> None:
        atomic_save(
            {
                "format": 1,
                "model": self.model.state_dict(),
                "optimizer": self.optimizer.state_dict(),
                "schedule": self.schedule.state_dict(),
                "step": self.step,
            },
            self.out / CHECKPOINT,
        )
        plot_losses(self.out / LOSSES_CSV, self.out / "losses.png")

    def batch(self, epoch: int, step: int) -> TrainingBatch:
        order = np.random.default_rng([self.config.seed, epoch]).permutation(self.n_scenes)
        rows = order[step * self.config.batch_size : (step + 1) * self.config.batch_size]
        rngs = [np.random.default_rng([self.config.seed, epoch, step, slot]) for slot in range(len(rows))]
        return collate(
            [self.scenes.sample(int(i), g, self.config.augment) for i, g in zip(rows, rngs, strict=True)]
        )

    def _log(self, log: StepLog) -> None:
        path = self.out / LOSSES_CSV
        row = {
            "global_step": self.step,
            "epoch": log.epoch,
            "step": log.step,
            "lr": log.lr,
            "seconds": round(log.seconds, 3),
            **{k: round(v, 6) for k, v in log.terms.items()},
        }
        new = not path.is_file()
        with path.open("a", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(row))
            if new:
                writer.writeheader()
            writer.writerow(row)

    def run(self, on_step: Callable[[StepLog], None] | None = None, stop_after: int | None = None) -> Path:
        """Train to the end (or `stop_after` more steps); returns the weights path (when finished).

        Threads and deterministic algorithms are set for the run and restored after it.
        """
        threads, deterministic = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
        torch.set_num_threads(self.config.threads)
        torch.use_deterministic_algorithms(True)
        try:
            return self._run(on_step, stop_after)
        finally:
            torch.set_num_threads(threads)
            torch.use_deterministic_algorithms(deterministic)

    def _run(self, on_step: Callable[[StepLog], None] | None, stop_after: int | None) -> Path:
        self.model.train()
        last_save = time.monotonic()
        done = 0
        try:
            while self.step < self.total_steps and (stop_after is None or done < stop_after):
                epoch, step = divmod(self.step, self.steps_per_epoch)
                _bn_momentum(self.model, epoch)
                start = time.perf_counter()
                terms = step_losses(self.model, self.batch(epoch, step), self.config)
                if not torch.isfinite(terms["total"]):
                    values = {k: float(v.detach()) for k, v in terms.items()}
                    raise TrainingError(
                        f"loss is not finite at step {self.step} (epoch {epoch}): {values}; the "
                        f"last checkpoint in {self.out} is intact"
                    )
                self.optimizer.zero_grad(set_to_none=True)
                terms["total"].backward()
                self.optimizer.step()
                lr = float(self.schedule.get_last_lr()[0])
                self.schedule.step()
                log = StepLog(
                    epoch,
                    step,
                    lr,
                    time.perf_counter() - start,
                    {k: float(v.detach()) for k, v in terms.items()},
                )
                self._log(log)
                self.step += 1
                done += 1
                if on_step is not None:
                    on_step(log)
                if time.monotonic() - last_save > self.config.checkpoint_every_s:
                    self.checkpoint()
                    last_save = time.monotonic()
        except KeyboardInterrupt:
            self.checkpoint()
            raise
        self.checkpoint()
        weights = self.out / WEIGHTS
        if self.step >= self.total_steps:
            save_weights(
                self.model, weights, {"train": self.config.to_json(), "data_sha256": self.scenes.digest()}
            )
        return weights
