"""`SceneSample`s as torch batches, and what a training set must provide."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import torch

from policies.learned.pcr import ObjectSdf
from policies.learned.sample import SceneSample
from policies.learned.targets import LabelBatch


class SampleSource(Protocol):
    """A training set: how many scenes, one scene's sample from a generator, and a content hash."""

    def __len__(self) -> int: ...

    def sample(self, index: int, rng: np.random.Generator, augment: bool = True) -> Any: ...

    def digest(self) -> str: ...


def _pad(arrays: Sequence[np.ndarray], fill: float = 0) -> np.ndarray:
    """Stack arrays padded along their first axis."""
    size = max(len(a) for a in arrays)
    out = np.full((len(arrays), size, *arrays[0].shape[1:]), fill, dtype=arrays[0].dtype)
    for i, a in enumerate(arrays):
        out[i, : len(a)] = a
    return out


@dataclass
class TrainingBatch:
    """B samples as tensors: points, normals (B, N, 3); objectness (B, N) long; graspness (B, N);
    the labels (`LabelBatch`) and each scene's object SDFs."""

    points: torch.Tensor
    normals: torch.Tensor
    objectness: torch.Tensor
    graspness: torch.Tensor
    labels: LabelBatch
    sdfs: list[list[ObjectSdf]]


def _sdfs(sample: SceneSample) -> list[ObjectSdf]:
    fields = zip(sample.sdf_values, sample.sdf_origin, sample.sdf_step, sample.object_pose, strict=True)
    return [ObjectSdf.from_numpy(*f) for f in fields]


def collate(samples: Sequence[SceneSample]) -> TrainingBatch:
    """Stack samples, padding label points and objects."""
    valid = _pad([np.ones(len(s.label_points), bool) for s in samples], False)
    labels = LabelBatch(
        label_points=torch.from_numpy(_pad([s.label_points for s in samples])),
        label_valid=torch.from_numpy(valid),
        label_object=torch.from_numpy(_pad([s.label_object for s in samples])),
        label_mu=torch.from_numpy(_pad([s.label_mu for s in samples])),
        label_width=torch.from_numpy(_pad([s.label_width for s in samples])),
        object_views=torch.from_numpy(_pad([s.object_views for s in samples])),
        object_roll=torch.from_numpy(_pad([s.object_roll for s in samples])),
        angles=torch.from_numpy(samples[0].angles),
    )
    return TrainingBatch(
        points=torch.from_numpy(np.stack([s.points for s in samples])),
        normals=torch.from_numpy(np.stack([s.normals for s in samples])),
        objectness=torch.from_numpy(np.stack([s.objectness for s in samples])),
        graspness=torch.from_numpy(np.stack([s.graspness for s in samples])),
        labels=labels,
        sdfs=[
            [
                ObjectSdf.from_numpy(*fields)
                for fields in zip(s.sdf_values, s.sdf_origin, s.sdf_step, s.object_pose, strict=True)
            ]
            for s in samples
        ],
    )
