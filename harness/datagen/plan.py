"""Which scenes a data split holds: kinds, objects and seeds, as a pure function of the config.

Splits (method-facts 3.1, GraspNet-1Billion's): `train` scenes of `train` objects; evaluation
scenes of `train` objects in new arrangements (`seen`), of `similar` and of `novel` objects. Each
split draws from its own seed stream, so `seen` never repeats a `train` arrangement. A scene is
isolated (one object in a stable pose) with probability `isolated_share`, else a pile or a packed
scene (alternately) of 2 to `max_objects` distinct objects.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from harness.errors import ConfigError
from harness.protocols.task import SceneKind

Split = Literal["train", "seen", "similar", "novel"]
SPLITS: tuple[str, ...] = get_args(Split)
# The object set each split draws from.
SPLIT_SETS: dict[str, str] = {"train": "train", "seen": "train", "similar": "similar", "novel": "novel"}
DEFAULT_SCENES: dict[str, int] = {"train": 256, "seen": 30, "similar": 30, "novel": 30}
_SEED_BOUND = 2**31


@dataclass(frozen=True)
class SceneRecipe:
    """One scene of a split: its index, kind, objects (asset names), pose index and seed."""

    index: int
    kind: SceneKind
    objects: tuple[str, ...]
    pose_index: int
    seed: int

    def to_json(self) -> dict:
        return {"index": self.index, "kind": self.kind, "objects": list(self.objects),
                "pose_index": self.pose_index, "seed": self.seed}  # fmt: skip


@dataclass(frozen=True)
class SplitPlan:
    """How a split's scenes are drawn.

    Attributes:
        split: train, seen, similar or novel.
        scenes: how many.
        seed: the base seed (the split's name is mixed in).
        isolated_share: probability of an isolated scene.
        max_objects: most objects in a cluttered scene (at least 2).
    """

    split: Split = "train"
    scenes: int = 256
    seed: int = 0
    isolated_share: float = 0.2
    max_objects: int = 10

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise ConfigError(f"unknown split {self.split!r}; choose one of {', '.join(SPLITS)}")
        if self.scenes < 1 or self.max_objects < 2 or not 0.0 <= self.isolated_share <= 1.0:
            raise ConfigError("scenes must be >= 1, max_objects >= 2 and isolated_share in [0, 1]")

    def stream_seed(self) -> list[int]:
        return [self.seed, zlib.crc32(self.split.encode())]

    def recipes(self, names: Sequence[str]) -> list[SceneRecipe]:
        """The split's scenes over the set's asset names (in set order)."""
        if not names:
            raise ConfigError(f"split {self.split!r} has no objects to draw from")
        rng = np.random.default_rng(self.stream_seed())
        out = []
        clutter = 0
        for index in range(self.scenes):
            seed = int(rng.integers(_SEED_BOUND))
            if len(names) < 2 or rng.random() < self.isolated_share:
                kind: SceneKind = "isolated"
                objects = (names[int(rng.integers(len(names)))],)
            else:
                kind = "pile" if clutter % 2 == 0 else "packed"
                clutter += 1
                count = int(rng.integers(2, min(self.max_objects, len(names)) + 1))
                chosen = rng.choice(len(names), size=count, replace=False)
                objects = tuple(names[int(j)] for j in sorted(chosen))
            out.append(SceneRecipe(index, kind, objects, int(rng.integers(8)), seed))
        return out
