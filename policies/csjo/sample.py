"""One C-SJO training sample in numpy: the contract between the crops (harness.datagen.crops) and
ContactNet and ScoreNet training. Importing it imports neither torch nor the simulator."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CropSample:
    """One object crop: points (N, 3) float32 world; per grasp (K of them) translation (K, 3),
    rotation (K, 3, 3) grasp frame -> world, width and depth (K,) metres, score (K,) ln(u_max / mu)
    or 0, good (K,) bool."""

    points: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    width: np.ndarray
    depth: np.ndarray
    score: np.ndarray
    good: np.ndarray
