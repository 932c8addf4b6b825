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
  families, named "<source set>/<name>": the subset that is also fabricated for real trials. Only
  objects a 2F-85 can pinch as they rest on the table are taken (harness.assets.procedural.stroke_fit),
  as only such objects were picked for the paper's real trials.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from harness.assets.procedural.families import FAMILIES, family_names, get_family
from harness.assets.procedural.family import PARAM_DECIMALS, Family
from harness.assets.procedural.stroke_fit import (
    StrokeFit,
    load_memo,
    memo_key,
    selection_version,
    store_memo,
    stroke_fit,
)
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
#: to one family's geometry bumps that family's `revision` instead (`source_version`). Which objects
#: `realworld` takes has its own version (stroke_fit.RULE_VERSION, in that manifest): it changes no
#: object's geometry, so no cached build.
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


def _spread(
    specs: Sequence[ObjectSpec], count: int, rng: np.random.Generator, keep: Callable[[ObjectSpec], bool]
) -> list[ObjectSpec]:
    """The first `count` specs that `keep` accepts, taken round-robin over the families (family order
    and order within a family shuffled by `rng`), so no family gets a second pick before every
    family has one. `keep` is asked in that order and only until `count` are found."""
    groups: dict[str, list[ObjectSpec]] = {}
    for spec in specs:
        groups.setdefault(spec.family, []).append(spec)
    order = [sorted(groups)[i] for i in rng.permutation(len(groups))]
    queues = [[groups[f][i] for i in rng.permutation(len(groups[f]))] for f in order]
    picked: list[ObjectSpec] = []
    for rank in range(max(len(q) for q in queues)):
        for spec in (q[rank] for q in queues if rank < len(q)):
            if keep(spec):
                picked.append(spec)
                if len(picked) == count:
                    return picked
    raise ConfigError(f"cannot pick {count} objects from a set of {len(specs)}: only {len(picked)} qualify")


def stroke_memo_key(spec: ObjectSpec) -> str:
    """The memo key of a spec's verdict: its geometry (family, source version, parameters) only."""
    return memo_key({"family": spec.family, "source": source_version(spec), "params": spec.params_dict()})


def fits_stroke(spec: ObjectSpec, memo_dir: Path | None = None) -> StrokeFit:
    """`stroke_fit` of the spec's mesh, read from or written to `memo_dir` when given (a verdict
    takes about 0.3 s; the asset cache keeps them so a run does not redo them)."""
    key = stroke_memo_key(spec)
    cached = load_memo(memo_dir, key) if memo_dir is not None else None
    if cached is not None:
        return cached
    fit = stroke_fit(spec.build())
    if memo_dir is not None:
        store_memo(memo_dir, key, fit)
    return fit


def _realworld(seed: int, memo_dir: Path | None) -> tuple[ObjectSpec, ...]:
    rng = _stream(seed, "realworld", "selection")

    def keep(spec: ObjectSpec) -> bool:
        return fits_stroke(spec, memo_dir).fits

    picks = _spread(procedural_set("novel", seed), REALWORLD_FROM_NOVEL, rng, keep)
    picks += _spread(procedural_set("similar", seed), REALWORLD_FROM_SIMILAR, rng, keep)
    renamed = [replace(s, name=f"{s.source_set}/{s.name}") for s in picks]
    return tuple(sorted(renamed, key=lambda s: s.name))


def procedural_set(name: str, seed: int = 0, *, memo_dir: Path | None = None) -> tuple[ObjectSpec, ...]:
    """The specs of set `name` (one of SET_NAMES) for `seed`; a pure function of both.

    Only parameters are drawn here (cheap); meshes are built on demand by ObjectSpec.build, except
    that `realworld` builds its candidates' meshes to judge them (`fits_stroke`, remembered in
    `memo_dir` when given: the verdicts, not the choice, so a memo can never change the set).
    """
    _check_seed(seed)
    builders: dict[str, Callable[[int], tuple[ObjectSpec, ...]]] = {
        "train": _train,
        "similar": _similar,
        "novel": _novel,
        "realworld": lambda s: _realworld(s, memo_dir),
    }
    if name not in builders:
        raise ConfigError(f"unknown procedural set {name!r}; valid sets: {', '.join(SET_NAMES)}")
    return builders[name](seed)


def manifest(name: str, seed: int = 0, *, memo_dir: Path | None = None) -> dict[str, Any]:
    """JSON-serialisable description of a set: enough to rebuild every object exactly."""
    data: dict[str, Any] = {
        "set": name,
        "seed": int(seed),
        "generator_version": GENERATOR_VERSION,
        "objects": [spec.to_json() for spec in procedural_set(name, seed, memo_dir=memo_dir)],
    }
    if name == "realworld":
        data["selection"] = selection_version()
    return data


def write_manifests(out_dir: Path, seed: int = 0, *, memo_dir: Path | None = None) -> list[Path]:
    """Write `<out_dir>/<set>.json` for every set (indented, sorted keys); returns the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in SET_NAMES:
        path = out_dir / f"{name}.json"
        path.write_text(
            json.dumps(manifest(name, seed, memo_dir=memo_dir), indent=2, sort_keys=True) + "\n",
            encoding="utf-8",
        )
        paths.append(path)
    return paths


def source_version(spec: ObjectSpec) -> str:
    """The generator version in an object's asset identity: GENERATOR_VERSION, then its family's
    revision where it has one (so objects of unchanged families keep their cached builds)."""
    revision = get_family(spec.family).revision
    return GENERATOR_VERSION if revision == 0 else f"{GENERATOR_VERSION}.{revision}"
