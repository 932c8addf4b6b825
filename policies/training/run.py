"""One training run in a folder, for every learned model: checkpoints, exact resume, loss records.

A run is a model, Adam with OneCycleLR to `max_lr` over all its steps, and a function that gives
the loss terms of step (epoch, step) (the model's own trainer draws its batch from its seed and
those two numbers, so resuming replays nothing and skips nothing). The folder holds:

- `train_config.json`: what the run learns from (config and data digest); a resume must match it;
- `checkpoint.pt`: model, optimiser, schedule and step, every `checkpoint_every_s`, on Ctrl-C and
  at the end (a kill -9 loses at most that much);
- `losses.csv` (every step's terms; rows past the checkpoint are dropped on resume) and
  `losses.png`;
- `sessions.jsonl`: the machine of each (re)start, for the model card;
- the final weights, written by the model's own `save_weights` when the last step is done.
"""

from __future__ import annotations

import csv
import json
import math
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import torch
from torch import nn

from harness.errors import GraspbenchError
from policies.learned.checkpoint import atomic_save, load_file
from policies.learned.plot import plot_losses

CHECKPOINT = "checkpoint.pt"
LOSSES_CSV = "losses.csv"
CONFIG_JSON = "train_config.json"
SESSIONS = "sessions.jsonl"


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


@dataclass
class StepLog:
    epoch: int
    step: int
    lr: float
    seconds: float
    terms: dict[str, float]


@dataclass(frozen=True)
class RunSchedule:
    """epochs x steps_per_epoch steps at up to `max_lr`, on `threads` CPU threads."""

    epochs: int
    steps_per_epoch: int
    max_lr: float
    threads: int
    checkpoint_every_s: float

    @property
    def total_steps(self) -> int:
        return self.epochs * self.steps_per_epoch


StepLosses = Callable[[int, int], dict[str, torch.Tensor]]


class TrainingRun:
    """The run in `out` of `model` (its initial weights already drawn from the run's seed)."""

    def __init__(
        self,
        out: Path,
        model: nn.Module,
        record: dict[str, Any],
        schedule: RunSchedule,
        weights: str,
        save_weights: Callable[[Path], None],
        resume: bool = False,
    ) -> None:
        """`record`: what the run learns from (JSON); `weights`: the final weights' file name."""
        self.out, self.model, self.record, self.schedule = out, model, record, schedule
        self.weights, self.save_weights = out / weights, save_weights
        self.optimizer = torch.optim.Adam(model.parameters(), lr=schedule.max_lr)
        self.lr_schedule = torch.optim.lr_scheduler.OneCycleLR(
            self.optimizer, schedule.max_lr, total_steps=schedule.total_steps
        )
        self.step = 0
        self._setup(resume)
        self._record_session()

    @property
    def total_steps(self) -> int:
        return self.schedule.total_steps

    def _record_session(self) -> None:
        record = {"started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                  "from_step": self.step, "cpu": cpu_name(), "threads": self.schedule.threads,
                  "torch": torch.__version__}  # fmt: skip
        with (self.out / SESSIONS).open("a") as fh:
            fh.write(json.dumps(record) + "\n")

    def _setup(self, resume: bool) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        recorded, checkpoint = self.out / CONFIG_JSON, self.out / CHECKPOINT
        if not resume:
            if checkpoint.is_file():
                raise TrainingError(
                    f"{self.out} already holds a run ({checkpoint}); pass --resume or another --out"
                )
            recorded.write_text(json.dumps(self.record, indent=1))
            (self.out / LOSSES_CSV).unlink(missing_ok=True)
            (self.out / SESSIONS).unlink(missing_ok=True)
            return
        if not recorded.is_file() or json.loads(recorded.read_text()) != self.record:
            raise TrainingError(
                f"{self.out} holds a run of another config or data ({recorded}); "
                "resume with the same options and data, or choose another --out"
            )
        if checkpoint.is_file():
            state = load_file(checkpoint, "training checkpoint")
            self.model.load_state_dict(state["model"])
            self.optimizer.load_state_dict(state["optimizer"])
            self.lr_schedule.load_state_dict(state["schedule"])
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
                "schedule": self.lr_schedule.state_dict(),
                "step": self.step,
            },
            self.out / CHECKPOINT,
        )
        plot_losses(self.out / LOSSES_CSV, self.out / "losses.png")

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

    def run(
        self,
        losses: StepLosses,
        on_step: Callable[[StepLog], None] | None = None,
        stop_after: int | None = None,
    ) -> Path:
        """Train to the end (or `stop_after` more steps), minimising `losses(epoch, step)["total"]`;
        returns the weights path (written when the run is finished). Threads and deterministic
        algorithms are set for the run and restored after it."""
        threads, deterministic = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
        torch.set_num_threads(self.schedule.threads)
        torch.use_deterministic_algorithms(True)
        try:
            return self._run(losses, on_step, stop_after)
        finally:
            torch.set_num_threads(threads)
            torch.use_deterministic_algorithms(deterministic)

    def _run(
        self, losses: StepLosses, on_step: Callable[[StepLog], None] | None, stop_after: int | None
    ) -> Path:
        self.model.train()
        last_save = time.monotonic()
        done = 0
        try:
            while self.step < self.total_steps and (stop_after is None or done < stop_after):
                epoch, step = divmod(self.step, self.schedule.steps_per_epoch)
                start = time.perf_counter()
                terms = losses(epoch, step)
                if not torch.isfinite(terms["total"]):
                    values = {k: float(v.detach()) for k, v in terms.items()}
                    raise TrainingError(
                        f"loss is not finite at step {self.step} (epoch {epoch}): {values}; the "
                        f"last checkpoint in {self.out} is intact"
                    )
                self.optimizer.zero_grad(set_to_none=True)
                terms["total"].backward()
                self.optimizer.step()
                lr = float(self.lr_schedule.get_last_lr()[0])
                self.lr_schedule.step()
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
                if time.monotonic() - last_save > self.schedule.checkpoint_every_s:
                    self.checkpoint()
                    last_save = time.monotonic()
        except KeyboardInterrupt:
            self.checkpoint()
            raise
        self.checkpoint()
        if self.step >= self.total_steps:
            self.save_weights(self.weights)
        return self.weights


def steps_per_epoch(samples: int, batch_size: int) -> int:
    """Batches per pass over `samples`."""
    return math.ceil(samples / batch_size)
