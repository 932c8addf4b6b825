"""The benchmark's procedural object sets and their JSON manifests.

Sets are pure functions of (set name, seed): every family of every set draws from its own
numpy SeedSequence stream keyed by the seed, the set name and the family name, so adding a family
or a set never changes the objects of the others, and nothing depends on Python's hash() or the
global RNG. Parameters are rounded to PARAM_DECIMALS when drawn, so a manifest rebuilds exactly.

- train: household families, TRAIN_PER_FAMILY objects each.
- similar: the same families, each draw at least SIMILAR_MIN_DISTANCE (in range-normalised
  parameter space) from every train draw of its family: same distribution, unseen objects.
- novel: adversarial families, NOVEL_PER_FAMILY objects each: unseen generators.
- realworld: REALWORLD_FROM_NOVEL novel + REALWORLD_FROM_SIMILAR similar objects, spread across
  families, named "<source set>/<name>": the subset that is also fabricated for real trials.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from harness.assets.procedural.families import FAMILIES, family_names, get_family
from harness.assets.procedural.family import PARAM_DECIMALS, Family
from harness.errors import ConfigError

__all__ = [
    "FAMILIES",
    "GENERATOR_VERSION",
    "SET_NAMES",
    "ObjectSpec",
    "get_family",
    "manifest",
    "procedural_set",
    "source_version",
    "write_manifests",
]

#: Bump whenever a range or the drawing scheme changes what a (set, seed) draws; a builder's change
#: to one family's geometry bumps that family's `revision` instead (`source_version`).
GENERATOR_VERSION = "1"
SET_NAMES = ("train", "similar", "novel", "realworld")
TRAIN_PER_FAMILY = 12
SIMILAR_PER_FAMILY = 4
NOVEL_PER_FAMILY = 5
REALWORLD_FROM_NOVEL = 13
REALWORLD_FROM_SIMILAR = 7
#: Minimum Euclidean distance, with every parameter scaled to [0, 1] by its range, between a
#: similar draw and any train draw of the same family.
SIMILAR_MIN_DISTANCE = 0.15
#: Rejection-sampling budget per similar object; far above what the ranges need (a few tries).
_SIMILAR_MAX_TRIES = 10_000
_SPEC_KEYS = frozenset({"name", "family", "params", "density_kg_m3", "source_set"})


@dataclass(frozen=True)
class ObjectSpec:
    """One object of a set: which family builds it, with which parameters and density.

    `params` is a sorted tuple of (name, value) pairs so specs are hashable and compare by value;
    `source_set` is the set the object was drawn for (for realworld objects: novel or similar).
    """

    name: str
    family: str
    params: tuple[tuple[str, float], ...]
    density_kg_m3: float
    source_set: str

    @classmethod
    def create(
        cls, name: str, family: str, params: Mapping[str, float], density_kg_m3: float, source_set: str
    ) -> ObjectSpec:
        """A spec with parameters sorted by name and every float rounded to PARAM_DECIMALS."""
        pairs = tuple(sorted((str(k), round(float(v), PARAM_DECIMALS)) for k, v in params.items()))
        return cls(name, family, pairs, round(float(density_kg_m3), PARAM_DECIMALS), source_set)

    def params_dict(self) -> dict[str, float]:
        """The parameters as a plain dict (what `Family.build` takes)."""
        return dict(self.params)

    def build(self) -> trimesh.Trimesh:
        """The object's mesh in metres, centred on its bounding box; identical on every call."""
        family = get_family(self.family)
        params = self.params_dict()
        family.check_params(params)
        return family.build(params)

    def to_json(self) -> dict[str, Any]:
        """A JSON-serialisable dict; `from_json` inverts it exactly."""
        return {
            "name": self.name,
            "family": self.family,
            "params": self.params_dict(),
            "density_kg_m3": self.density_kg_m3,
            "source_set": self.source_set,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> ObjectSpec:
        """Parse `to_json` output; ConfigError naming the problem on malformed input."""
        if set(data) != _SPEC_KEYS:
            raise ConfigError(f"object spec has keys {sorted(data)}; expected exactly {sorted(_SPEC_KEYS)}")
        params = data["params"]
        if not isinstance(params, Mapping) or not all(isinstance(v, int | float) for v in params.values()):
            raise ConfigError(
                f"object spec {data['name']!r}: params must map names to numbers, got {params!r}"
            )
        return cls.create(
            str(data["name"]),
            str(data["family"]),
            params,
            float(data["density_kg_m3"]),
            str(data["source_set"]),
        )


def _check_seed(seed: int) -> None:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"procedural set seed must be a non-negative integer, got {seed!r}")


def _stream(seed: int, set_name: str, family: str) -> np.random.Generator:
    """The generator for one family of one set: SeedSequence(seed) with a spawn key made of stable
    digests of the two names, independent of PYTHONHASHSEED and of every other stream."""

    def key(text: str) -> int:
        return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little")

    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(key(set_name), key(family))))


def _draw(family: Family, rng: np.random.Generator, name: str, set_name: str) -> ObjectSpec:
    params = family.sample(rng)
    density = float(rng.uniform(*family.density_range_kg_m3))
    return ObjectSpec.create(name, family.name, params, density, set_name)


def _train(seed: int) -> tuple[ObjectSpec, ...]:
    specs: list[ObjectSpec] = []
    for fname in family_names("household"):
        rng = _stream(seed, "train", fname)
        specs += [_draw(FAMILIES[fname], rng, f"{fname}_{i:03d}", "train") for i in range(TRAIN_PER_FAMILY)]
    return tuple(specs)


def _similar(seed: int) -> tuple[ObjectSpec, ...]:
    train = procedural_set("train", seed)
    specs: list[ObjectSpec] = []
    for fname in family_names("household"):
        family, rng = FAMILIES[fname], _stream(seed, "similar", fname)
        seen = np.stack([family.normalise(s.params_dict()) for s in train if s.family == fname])
        for i in range(SIMILAR_PER_FAMILY):
            for _ in range(_SIMILAR_MAX_TRIES):
                spec = _draw(family, rng, f"{fname}_{i:03d}", "similar")
                distance = np.linalg.norm(seen - family.normalise(spec.params_dict()), axis=1).min()
                if distance >= SIMILAR_MIN_DISTANCE:
                    specs.append(spec)
                    break
            else:
                raise ConfigError(
                    f"family {fname!r}: no similar-set draw in {_SIMILAR_MAX_TRIES} tries is "
                    f"{SIMILAR_MIN_DISTANCE} from the train draws; "
                    "lower SIMILAR_MIN_DISTANCE or TRAIN_PER_FAMILY"
                )
    return tuple(specs)


def _novel(seed: int) -> tuple[ObjectSpec, ...]:
    specs: list[ObjectSpec] = []
    for fname in family_names("adversarial"):
        rng = _stream(seed, "novel", fname)
        specs += [_draw(FAMILIES[fname], rng, f"{fname}_{i:03d}", "novel") for i in range(NOVEL_PER_FAMILY)]
    return tuple(specs)


def _spread(specs: Sequence[ObjectSpec], count: int, rng: np.random.Generator) -> list[ObjectSpec]:
    """`count` specs taken round-robin over the families (family order and order within a family
    shuffled by `rng`), so no family gets a second pick before every family has one."""
    groups: dict[str, list[ObjectSpec]] = {}
    for spec in specs:
        groups.setdefault(spec.family, []).append(spec)
    order = [sorted(groups)[i] for i in rng.permutation(len(groups))]
    queues = [[groups[f][i] for i in rng.permutation(len(groups[f]))] for f in order]
    picked: list[ObjectSpec] = []
    for rank in range(max(len(q) for q in queues)):
        picked += [q[rank] for q in queues if rank < len(q)]
    if len(picked) < count:
        raise ConfigError(f"cannot pick {count} objects from a set of {len(picked)}")
    return picked[:count]


def _realworld(seed: int) -> tuple[ObjectSpec, ...]:
    rng = _stream(seed, "realworld", "selection")
    picks = _spread(procedural_set("novel", seed), REALWORLD_FROM_NOVEL, rng)
    picks += _spread(procedural_set("similar", seed), REALWORLD_FROM_SIMILAR, rng)
    renamed = [replace(s, name=f"{s.source_set}/{s.name}") for s in picks]
    return tuple(sorted(renamed, key=lambda s: s.name))


def procedural_set(name: str, seed: int = 0) -> tuple[ObjectSpec, ...]:
    """The specs of set `name` (one of SET_NAMES) for `seed`; a pure function of both.

    Only parameters are drawn here (cheap); meshes are built on demand by ObjectSpec.build.
    """
    _check_seed(seed)
    builders = {"train": _train, "similar": _similar, "novel": _novel, "realworld": _realworld}
    if name not in builders:
        raise ConfigError(f"unknown procedural set {name!r}; valid sets: {', '.join(SET_NAMES)}")
    return builders[name](seed)


def manifest(name: str, seed: int = 0) -> dict[str, Any]:
    """JSON-serialisable description of a set: enough to rebuild every object exactly."""
    return {
        "set": name,
        "seed": int(seed),
        "generator_version": GENERATOR_VERSION,
        "objects": [spec.to_json() for spec in procedural_set(name, seed)],
    }


def write_manifests(out_dir: Path, seed: int = 0) -> list[Path]:
    """Write `<out_dir>/<set>.json` for every set (indented, sorted keys); returns the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in SET_NAMES:
        path = out_dir / f"{name}.json"
        path.write_text(json.dumps(manifest(name, seed), indent=2, sort_keys=True) + "\n", encoding="utf-8")
        paths.append(path)
    return paths


def source_version(spec: ObjectSpec) -> str:
    """The generator version in an object's asset identity: GENERATOR_VERSION, then its family's
    revision where it has one (so objects of unchanged families keep their cached builds)."""
    revision = get_family(spec.family).revision
    return GENERATOR_VERSION if revision == 0 else f"{GENERATOR_VERSION}.{revision}"
