"""`graspbench train detector`: train the 6-DoF detector with or without PCR on a datagen split.

torch is imported only when the command runs, so `import harness.cli` stays light.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Protocol

from harness.datagen.split import default_split_dir

Term = Literal["antipodal", "collision", "surface"]


class _Trainer(Protocol):
    @property
    def step(self) -> int: ...

    @property
    def total_steps(self) -> int: ...

    def run(self, on_step: Callable[[Any], None] | None = None) -> Path: ...


def run_with_report(trainer: _Trainer, out: Path, every: int) -> int:
    """Train to the end, printing a line every `every` steps, then where the weights and losses are."""
    start = time.perf_counter()

    def report(log: Any) -> None:
        if trainer.step % every == 0 or trainer.step == trainer.total_steps:
            print(f"step {trainer.step}/{trainer.total_steps} (epoch {log.epoch}): loss "
                  f"{log.terms['total']:.4f}, {log.seconds:.2f} s/step, "
                  f"{time.perf_counter() - start:.0f} s", flush=True)  # fmt: skip

    weights = trainer.run(on_step=report)
    print(f"weights: {weights}\nlosses: {out / 'losses.csv'} and {out / 'losses.png'}")
    return 0


@dataclass(frozen=True)
class TrainDetector:
    """Train the detector (L_grasp, plus phi x L_PCR with --pcr) on a datagen split; resumable.

    Writes into --out: train_config.json, checkpoint.pt (every --checkpoint-minutes), losses.csv,
    losses.png and, at the end, detector.pt (`graspbench train ship` puts it where policies find it).
    """

    pcr: bool = False
    """Add Physical Constraint Regularization (phi = 0.1)."""
    data: Path | None = None
    """The training split's folder (default: where `graspbench datagen --split train` writes it)."""
    out: Path | None = None
    """Run folder (default: runs/pcr or runs/baseline)."""
    epochs: int = 12
    """Passes over the training scenes (the authors: 360 over 30 scenes)."""
    seed: int = 0
    """The one seed of initialisation, scene order, sampling and augmentation."""
    resume: bool = False
    """Continue the run in --out from its last checkpoint (same options and data required)."""
    thresholds: Literal["code", "paper-text"] = "code"
    """PCR thresholds: the authors' code (collision 0.005 m, surface 0.02 m) or the paper text's swap."""
    ablate: tuple[Term, ...] = ()
    """PCR terms to leave out (the paper's ablations)."""
    max_scenes: int | None = None
    """Train on the first N scenes only (quick trials)."""
    threads: int = 2
    """torch CPU threads."""
    checkpoint_minutes: float = 5.0
    """Minutes between checkpoints (a kill -9 loses at most this much)."""

    def run(self) -> int:
        from harness.datagen.samples import TrainingScenes  # noqa: PLC0415 (torch stays out of the CLI import)
        from policies.learned.pcr import PcrConfig  # noqa: PLC0415
        from policies.learned.train import TrainConfig, Trainer  # noqa: PLC0415

        base = PcrConfig.paper_text() if self.thresholds == "paper-text" else PcrConfig()
        pcr = PcrConfig(base.collision_m, base.surface_m, "antipodal" not in self.ablate,
                        "collision" not in self.ablate, "surface" not in self.ablate)  # fmt: skip
        config = TrainConfig(pcr=self.pcr, pcr_config=pcr, epochs=self.epochs, seed=self.seed,
                             threads=self.threads, checkpoint_every_s=60.0 * self.checkpoint_minutes,
                             max_scenes=self.max_scenes)  # fmt: skip
        data = self.data or default_split_dir("train", 0)
        out = self.out or Path("runs") / ("pcr" if self.pcr else "baseline")
        trainer = Trainer(config, TrainingScenes(data, config.detector.n_points), out, resume=self.resume)
        return run_with_report(trainer, out, every=10)


@dataclass(frozen=True)
class TrainPlot:
    """Redraw a run's loss plot from its losses.csv and print its latest losses (a run in progress too)."""

    out: Path
    """The run folder."""

    def run(self) -> int:
        import csv  # noqa: PLC0415

        from harness.errors import ConfigError  # noqa: PLC0415
        from policies.learned.plot import plot_losses  # noqa: PLC0415

        path = self.out / "losses.csv"
        if not path.is_file():
            raise ConfigError(
                f"{path} does not exist: is {self.out} a `graspbench train detector` run folder?"
            )
        rows = list(csv.DictReader(path.open()))
        plot_losses(path, self.out / "losses.png")
        last = rows[-1] if rows else {}
        print(f"{len(rows)} steps in {path}; plot: {self.out / 'losses.png'}")
        print(", ".join(f"{k} {v}" for k, v in last.items()))
        return 0


@dataclass(frozen=True)
class TrainShip:
    """Ship a finished run: its weights as policies/learned/weights/NAME.pt (a detector run) or
    policies/csjo/weights/NAME.pt (a contactnet or scorenet run), a model card NAME.md written from
    the run's records, and the loss curve NAME_losses.png."""

    out: Path
    """The finished run folder."""
    name: str
    """The model's name: `baseline` and `pcr` for the detectors the policies load; a C-SJO run
    ships as its network (`contactnet`, `scorenet`)."""
    dest: Path | None = None
    """Where to write (default: the installed package's weights folder for the run's model)."""

    def run(self) -> int:
        import json  # noqa: PLC0415
        from importlib import resources  # noqa: PLC0415

        from harness.errors import ConfigError  # noqa: PLC0415

        record = self.out / "train_config.json"
        if not record.is_file():
            raise ConfigError(f"{record} does not exist: is {self.out} a `graspbench train` run folder?")
        if "net" in json.loads(record.read_text())["train"]:
            from policies.csjo.card import ship_net  # noqa: PLC0415 (torch stays out of the CLI import)

            dest = self.dest or Path(str(resources.files("policies.csjo") / "weights"))
            weights, card = ship_net(self.out, self.name, dest)
        else:
            from policies.learned.card import ship  # noqa: PLC0415

            dest = self.dest or Path(str(resources.files("policies.learned") / "weights"))
            weights, card = ship(self.out, self.name, dest)
        print(f"weights: {weights}\nmodel card: {card}")
        return 0
