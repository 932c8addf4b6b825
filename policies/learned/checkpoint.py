"""Checkpoints and shipped weights: what is saved, and loading that names the file when it fails.

A checkpoint holds everything a run needs to continue exactly (model, optimiser and schedule
states, the step it reached, the training config); a weights file holds the detector config and
its parameters only. Both are written to a temporary file and renamed, and read with
`torch.load(weights_only=True)`, so a file can carry tensors and plain data, never code.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import torch

from harness.errors import GraspbenchError
from policies.learned.config import DetectorConfig
from policies.learned.detector import GraspDetector

WEIGHTS_FORMAT = 1


class WeightsError(GraspbenchError, ValueError):
    """A checkpoint or weights file is missing, unreadable, or not for this detector."""


def atomic_save(value: Any, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}-", suffix=".tmp")
    os.close(fd)
    try:
        torch.save(value, tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def load_file(path: Path, what: str) -> dict[str, Any]:
    """A dict saved by `atomic_save`, or WeightsError naming `path`."""
    if not path.is_file():
        raise WeightsError(
            f"{what} {path} does not exist; train it (`graspbench train --help`) or fix the path"
        )
    try:
        value = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated zip, wrong format, pickled code: all unreadable here
        raise WeightsError(
            f"{what} {path} cannot be read ({type(exc).__name__}: {exc}); it is truncated "
            "or not a graspbench file: retrain or restore it"
        ) from exc
    if not isinstance(value, dict) or value.get("format") != WEIGHTS_FORMAT:
        raise WeightsError(f"{what} {path} is not a graspbench weights file of format {WEIGHTS_FORMAT}")
    return value


def save_weights(model: GraspDetector, path: Path, extra: dict[str, Any] | None = None) -> None:
    atomic_save(
        {
            "format": WEIGHTS_FORMAT,
            "config": model.config.to_json(),
            "state_dict": model.state_dict(),
            **(extra or {}),
        },
        path,
    )


def load_detector(path: Path, device: str | torch.device = "cpu") -> GraspDetector:
    """The detector stored in a weights file, in eval mode."""
    value = load_file(path, "detector weights")
    try:
        model = GraspDetector(DetectorConfig.from_json(value["config"]))
        model.load_state_dict(value["state_dict"])
    except (KeyError, ValueError, TypeError, RuntimeError) as exc:
        raise WeightsError(
            f"detector weights {path} do not fit the detector ({exc}); they were saved by "
            "another version: retrain or use matching weights"
        ) from exc
    return model.to(device).eval()
