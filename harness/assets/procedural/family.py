"""A procedural object family: a named parameter box, a density range and a mesh builder."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import trimesh
from numpy.typing import NDArray

from harness.errors import ConfigError

FamilyKind = Literal["household", "adversarial"]

#: Manifests store every float rounded to this many decimals; specs are rounded before building.
PARAM_DECIMALS = 6
#: Slack for range checks on values that were rounded to PARAM_DECIMALS.
_RANGE_SLACK = 10.0 ** (-PARAM_DECIMALS)


@dataclass(frozen=True)
class Family:
    """A generator of one kind of object.

    `param_ranges` maps each parameter (unit in its name: `_m`, `_deg`, `_ratio`, `_frac`,
    `_count`, `_seed`) to its inclusive (low, high) range. Parameters in `integer_params` are
    whole numbers stored as floats (counts, noise seeds). `build` turns a full parameter mapping
    into a watertight mesh in metres centred on its bounding-box centre; it is deterministic.
    `revision` counts changes to what `build` makes of the same parameters: it is part of each
    object's asset identity, so a cache rebuilds that family's objects and no others.
    """

    name: str
    kind: FamilyKind
    param_ranges: Mapping[str, tuple[float, float]]
    density_range_kg_m3: tuple[float, float]
    build: Callable[[Mapping[str, float]], trimesh.Trimesh]
    integer_params: frozenset[str] = field(default_factory=frozenset)
    revision: int = 0

    @property
    def param_names(self) -> tuple[str, ...]:
        """Parameter names in sorted order: the axis order of `normalise` vectors."""
        return tuple(sorted(self.param_ranges))

    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        """Draw one parameter set uniformly from the box, rounded to PARAM_DECIMALS.

        Draws happen in `param_names` order so a given generator state always yields the same set.
        """
        out: dict[str, float] = {}
        for key in self.param_names:
            low, high = self.param_ranges[key]
            if key in self.integer_params:
                out[key] = float(rng.integers(int(low), int(high), endpoint=True))
            else:
                out[key] = round(float(rng.uniform(low, high)), PARAM_DECIMALS)
        return out

    def normalise(self, params: Mapping[str, float]) -> NDArray[np.float64]:
        """(len(param_names),) vector of the parameters scaled to [0, 1] by their ranges."""
        self.check_params(params)
        low = np.array([self.param_ranges[k][0] for k in self.param_names])
        high = np.array([self.param_ranges[k][1] for k in self.param_names])
        values = np.array([params[k] for k in self.param_names], dtype=np.float64)
        return (values - low) / (high - low)

    def corners_and_middle(self) -> list[dict[str, float]]:
        """Parameter sets at every corner of the box plus its centre: the extremes a test must cover."""
        names = self.param_names
        out: list[dict[str, float]] = []
        for bits in range(2 ** len(names)):
            out.append({k: self.param_ranges[k][(bits >> i) & 1] for i, k in enumerate(names)})
        middle = {k: (lo + hi) / 2 for k, (lo, hi) in self.param_ranges.items()}
        for key in self.integer_params:
            middle[key] = float(round(middle[key]))
        out.append(middle)
        return out

    def check_params(self, params: Mapping[str, float]) -> None:
        """Raise ConfigError unless `params` has exactly this family's keys, each within its range."""
        missing = sorted(set(self.param_ranges) - set(params))
        unknown = sorted(set(params) - set(self.param_ranges))
        if missing or unknown:
            raise ConfigError(
                f"family {self.name!r}: missing parameters {missing}, unknown parameters {unknown}; "
                f"expected exactly {list(self.param_names)}"
            )
        for key, (low, high) in self.param_ranges.items():
            value = params[key]
            if not low - _RANGE_SLACK <= value <= high + _RANGE_SLACK:
                raise ConfigError(f"family {self.name!r}: {key}={value} is outside its range [{low}, {high}]")
            if key in self.integer_params and value != round(value):
                raise ConfigError(f"family {self.name!r}: {key}={value} must be a whole number")
