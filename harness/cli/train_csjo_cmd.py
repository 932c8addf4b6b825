"""`graspbench train contactnet|scorenet`: C-SJO's two networks, trained on object crops of a split.

torch is imported only when the command runs, so `import harness.cli` stays light.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, Literal

from harness.cli.train_cmd import run_with_report
from harness.datagen.split import default_split_dir


@dataclass(frozen=True)
class _TrainNet:
    net: ClassVar[Literal["contactnet", "scorenet"]]

    data: Path | None = None
    """The training split's folder (default: where `graspbench datagen --split train` writes it)."""
    out: Path | None = None
    """Run folder (default: runs/<net>)."""
    epochs: int = 20
    """Passes over the split's object crops."""
    grasps_per_crop: int = 16
    """Label grasps per crop and step, half good and half bad."""
    seed: int = 0
    """The one seed of initialisation, crop order, sampling, perturbation and augmentation."""
    resume: bool = False
    """Continue the run in --out from its last checkpoint (same options and data required)."""
    max_crops: int | None = None
    """Train on the first N crops only (quick trials)."""
    threads: int = 2
    """torch CPU threads."""
    checkpoint_minutes: float = 5.0
    """Minutes between checkpoints (a kill -9 loses at most this much)."""

    def run(self) -> int:
        from harness.datagen.crops import ObjectCrops  # noqa: PLC0415 (torch stays out of the CLI import)
        from policies.csjo.train import CsjoTrainConfig, CsjoTrainer  # noqa: PLC0415

        config = CsjoTrainConfig(net=self.net, epochs=self.epochs, seed=self.seed, threads=self.threads,
                                 checkpoint_every_s=60.0 * self.checkpoint_minutes,
                                 max_crops=self.max_crops)  # fmt: skip
        points = (
            config.contactnet.object_points if self.net == "contactnet" else config.scorenet.object_points
        )
        crops = ObjectCrops(self.data or default_split_dir("train", 0), points, self.grasps_per_crop)
        out = self.out or Path("runs") / self.net
        trainer = CsjoTrainer(config, crops, out, resume=self.resume)
        print(f"{len(crops)} object crops; {trainer.total_steps} steps", flush=True)
        return run_with_report(trainer, out, every=20)


@dataclass(frozen=True)
class TrainContactNet(_TrainNet):
    """Train ContactNet (the contact maps of good grasps near a pose) on object crops; resumable.

    Writes into --out the run's records and, at the end, contactnet.pt.
    """

    net: ClassVar[Literal["contactnet", "scorenet"]] = "contactnet"


@dataclass(frozen=True)
class TrainScoreNet(_TrainNet):
    """Train ScoreNet (ln(1 / mu) of good and bad label grasps) on object crops; resumable.

    Writes into --out the run's records and, at the end, scorenet.pt.
    """

    net: ClassVar[Literal["contactnet", "scorenet"]] = "scorenet"
