"""The `graspbench` subcommands: parse, run, turn project errors into one line, stop cleanly on signals."""

from __future__ import annotations

import signal
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated

import tyro

from harness.cli.assets_cmd import AssetsImport, AssetsList, AssetsSheet, AssetsShow
from harness.cli.datagen_cmd import Datagen
from harness.cli.eval_ap_cmd import EvalAp
from harness.cli.labels_cmd import LabelsBuild, LabelsShow
from harness.cli.run_cmd import Compare, Report, Run
from harness.cli.train_cmd import TrainDetector, TrainPlot, TrainShip
from harness.cli.train_csjo_cmd import TrainContactNet, TrainScoreNet
from harness.cli.view_cmd import View
from harness.errors import GraspbenchError

AssetsCommand = (
    Annotated[AssetsImport, tyro.conf.subcommand("import")]
    | Annotated[AssetsList, tyro.conf.subcommand("list")]
    | Annotated[AssetsShow, tyro.conf.subcommand("show")]
    | Annotated[AssetsSheet, tyro.conf.subcommand("sheet")]
)


@dataclass(frozen=True)
class Assets:
    """Object sets: import meshes, build and list sets, show one object, draw a contact sheet."""

    command: AssetsCommand

    def run(self) -> int:
        return self.command.run()


LabelsCommand = (
    Annotated[LabelsBuild, tyro.conf.subcommand("build")]
    | Annotated[LabelsShow, tyro.conf.subcommand("show")]
)


@dataclass(frozen=True)
class Labels:
    """Analytic grasp labels (GraspNet-1Billion format): build a set's, show one object's."""

    command: LabelsCommand

    def run(self) -> int:
        return self.command.run()


TrainCommand = (
    Annotated[TrainDetector, tyro.conf.subcommand("detector")]
    | Annotated[TrainContactNet, tyro.conf.subcommand("contactnet")]
    | Annotated[TrainScoreNet, tyro.conf.subcommand("scorenet")]
    | Annotated[TrainPlot, tyro.conf.subcommand("plot")]
    | Annotated[TrainShip, tyro.conf.subcommand("ship")]
)


@dataclass(frozen=True)
class Train:
    """Train the learned models on datagen splits (torch, CPU or CUDA)."""

    command: TrainCommand

    def run(self) -> int:
        return self.command.run()


Command = (
    Annotated[Assets, tyro.conf.subcommand("assets")]
    | Annotated[Labels, tyro.conf.subcommand("labels")]
    | Annotated[Datagen, tyro.conf.subcommand("datagen")]
    | Annotated[EvalAp, tyro.conf.subcommand("eval-ap")]
    | Annotated[Train, tyro.conf.subcommand("train")]
    | Annotated[Run, tyro.conf.subcommand("run")]
    | Annotated[Report, tyro.conf.subcommand("report")]
    | Annotated[Compare, tyro.conf.subcommand("compare")]
    | Annotated[View, tyro.conf.subcommand("view")]
)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that everything unwinds as on Ctrl-C (workers stop)."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise Terminated


def main(argv: Sequence[str] | None = None) -> int:
    """Run `graspbench`; project errors print as one line and exit with code 2.

    Call through `harness.cli.main`, which picks the GL backend first.
    """
    signal.signal(signal.SIGTERM, _on_sigterm)
    command = tyro.cli(
        Command,  # type: ignore[arg-type]
        args=list(argv) if argv is not None else None,
        prog="graspbench",
        description="graspbench: a MuJoCo grasp benchmark (UR10e + Robotiq 2F-85, CoACD object sets).",
        config=(tyro.conf.OmitSubcommandPrefixes,),
    )
    try:
        return command.run()
    except GraspbenchError as exc:
        print(f"graspbench: error: {exc}", file=sys.stderr)
        return 2
    except Terminated:
        print(
            "graspbench: terminated; workers stopped, finished trials are stored (--resume)", file=sys.stderr
        )
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print(
            "graspbench: interrupted; workers stopped, finished trials are stored (--resume)", file=sys.stderr
        )
        return 128 + signal.SIGINT


if __name__ == "__main__":
    sys.exit(main())
