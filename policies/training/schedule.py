"""The schedule fields every learned model's training config shares, written once.

The detector's `TrainConfig` and C-SJO's `CsjoTrainConfig` inherit them (each with its own
defaults for `epochs` and `batch_size`), so the run folder's `train_config.json` keeps them as flat
keys, and `threads` and `checkpoint_every_s` (how fast, not what is learned) stay out of it.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import Any

from policies.training.run import RunSchedule, steps_per_epoch

# How fast a run goes, not what it learns: not part of a run's identity.
SPEED_FIELDS = ("threads", "checkpoint_every_s")


@dataclass(frozen=True)
class TrainingSchedule:
    """Attributes:
    epochs, batch_size, max_lr: Adam with OneCycleLR to `max_lr` over `epochs` passes.
    seed: the one seed every draw comes from (initial weights, order, samples).
    checkpoint_every_s: wall time between checkpoints (at most 10 minutes is lost to a kill -9).
    threads: torch CPU threads.
    augment: random yaw of each sample.
    """

    epochs: int = 12
    batch_size: int = 2
    max_lr: float = 1e-3
    seed: int = 0
    checkpoint_every_s: float = 300.0
    threads: int = 2
    augment: bool = True

    def run_schedule(self, samples: int) -> RunSchedule:
        """The step schedule of a run over `samples` training samples."""
        per_epoch = steps_per_epoch(samples, self.batch_size)
        return RunSchedule(self.epochs, per_epoch, self.max_lr, self.threads, self.checkpoint_every_s)

    def to_json(self) -> dict[str, Any]:
        """Every field but the speed ones, JSON-ready (the run's identity)."""
        out = dataclasses.asdict(self)
        for key in SPEED_FIELDS:
            out.pop(key)
        return json.loads(json.dumps(out))
