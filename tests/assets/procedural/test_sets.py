"""The object sets are pure, correctly sized, disjoint where promised, and round-trip through JSON."""

from __future__ import annotations

import json
import random
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from harness.assets.procedural.families import FAMILIES, family_names
from harness.assets.procedural.sets import (
    GENERATOR_VERSION,
    REALWORLD_FROM_NOVEL,
    REALWORLD_FROM_SIMILAR,
    SET_NAMES,
    SIMILAR_MIN_DISTANCE,
    ObjectSpec,
    manifest,
    procedural_set,
    write_manifests,
)
from harness.errors import ConfigError

SEEDS = (0, 1, 7, 123_456)


@pytest.mark.parametrize("seed", SEEDS)
def test_set_sizes_and_families(seed: int, stroke_memo: Path) -> None:
    train = procedural_set("train", seed)
    similar = procedural_set("similar", seed)
    novel = procedural_set("novel", seed)
    realworld = procedural_set("realworld", seed, memo_dir=stroke_memo)
    assert len(train) >= 100 and len(similar) >= 30 and len(novel) >= 30 and len(realworld) == 20

    household, adversarial = set(family_names("household")), set(family_names("adversarial"))
    train_counts = Counter(s.family for s in train)
    assert set(train_counts) == household and len(set(train_counts.values())) == 1
    assert {s.family for s in similar} == household
    assert set(Counter(s.family for s in novel)) == adversarial

    sources = Counter(s.source_set for s in realworld)
    assert sources == {"novel": REALWORLD_FROM_NOVEL, "similar": REALWORLD_FROM_SIMILAR}
    # Spread: every adversarial family is picked, and no household family twice.
    assert {s.family for s in realworld if s.source_set == "novel"} == adversarial
    similar_picks = [s.family for s in realworld if s.source_set == "similar"]
    assert len(similar_picks) == len(set(similar_picks))


@pytest.mark.parametrize("name", SET_NAMES)
def test_names_unique_and_sources_recorded(name: str, stroke_memo: Path) -> None:
    specs = procedural_set(name, 0, memo_dir=stroke_memo)
    assert len({s.name for s in specs}) == len(specs)
    for spec in specs:
        if name == "realworld":
            assert spec.name.startswith(f"{spec.source_set}/")
        else:
            assert spec.source_set == name and spec.name.startswith(f"{spec.family}_")


def test_realworld_objects_are_copies_of_their_sources(stroke_memo: Path) -> None:
    sources = {n: {s.name: s for s in procedural_set(n, 3)} for n in ("novel", "similar")}
    for spec in procedural_set("realworld", 3, memo_dir=stroke_memo):
        set_name, _, original = spec.name.partition("/")
        assert replace(spec, name=original) == sources[set_name][original]


@pytest.mark.parametrize("seed", SEEDS)
def test_similar_draws_keep_their_distance_from_train(seed: int) -> None:
    train = procedural_set("train", seed)
    for spec in procedural_set("similar", seed):
        family = FAMILIES[spec.family]
        seen = np.stack([family.normalise(t.params_dict()) for t in train if t.family == spec.family])
        distances = np.linalg.norm(seen - family.normalise(spec.params_dict()), axis=1)
        assert distances.min() >= SIMILAR_MIN_DISTANCE, spec.name


@pytest.mark.parametrize("name", SET_NAMES)
def test_sets_are_pure_functions_of_name_and_seed(name: str, stroke_memo: Path) -> None:
    """Realworld's first draw here computes every verdict (no memo); the rest read the memo."""
    first = procedural_set(name, 0)
    # Disturbing the global generators must not matter (the legacy call is the point here).
    np.random.seed(99)  # noqa: NPY002
    random.seed(99)
    assert procedural_set(name, 0, memo_dir=stroke_memo) == first
    assert procedural_set(name, 1, memo_dir=stroke_memo) != first
    assert hash(first) == hash(procedural_set(name, 0, memo_dir=stroke_memo))


def test_draws_are_pinned() -> None:
    """Seed 0 names the same objects for everyone: a change here needs a GENERATOR_VERSION bump."""
    assert GENERATOR_VERSION == "1"
    first = procedural_set("train", 0)[0]
    assert first.name == "banana_000" and first.density_kg_m3 == 556.215272
    assert first.params_dict() == {"bend_deg": 46.754748, "length_m": 0.202698, "radius_m": 0.014545}
    blob = procedural_set("novel", 0)[0]
    assert blob.name == "blob_000" and blob.params_dict()["noise_seed"] == 1291.0


def test_params_are_rounded_and_in_range(stroke_memo: Path) -> None:
    for name in SET_NAMES:
        for spec in procedural_set(name, 0, memo_dir=stroke_memo):
            family = FAMILIES[spec.family]
            family.check_params(spec.params_dict())
            lo, hi = family.density_range_kg_m3
            assert lo <= spec.density_kg_m3 <= hi
            assert all(round(v, 6) == v for _, v in spec.params)
            assert [k for k, _ in spec.params] == sorted(family.param_ranges)


def test_every_object_of_every_set_builds() -> None:
    for name in ("train", "similar", "novel"):
        for spec in procedural_set(name, 0):
            mesh = spec.build()
            assert mesh.is_volume, spec.name


def test_manifest_round_trip(tmp_path: Path, stroke_memo: Path) -> None:
    paths = write_manifests(tmp_path / "manifests", seed=5, memo_dir=stroke_memo)
    assert [p.name for p in paths] == [f"{n}.json" for n in SET_NAMES]
    for name, path in zip(SET_NAMES, paths, strict=True):
        text = path.read_text(encoding="utf-8")
        data = json.loads(text)
        assert data == manifest(name, 5, memo_dir=stroke_memo)
        assert text == json.dumps(data, indent=2, sort_keys=True) + "\n"
        assert data["set"] == name and data["seed"] == 5 and data["generator_version"] == GENERATOR_VERSION
        specs = tuple(ObjectSpec.from_json(o) for o in data["objects"])
        assert specs == procedural_set(name, 5, memo_dir=stroke_memo)
    spec = procedural_set("novel", 5)[0]
    rebuilt = ObjectSpec.from_json(json.loads(json.dumps(spec.to_json()))).build()
    assert rebuilt.vertices.tobytes() == spec.build().vertices.tobytes()


def test_malformed_spec_json_is_rejected() -> None:
    good = procedural_set("train", 0)[0].to_json()
    with pytest.raises(ConfigError, match="keys"):
        ObjectSpec.from_json({k: v for k, v in good.items() if k != "density_kg_m3"})
    with pytest.raises(ConfigError, match="params"):
        ObjectSpec.from_json({**good, "params": {"length_m": "long"}})


def test_unknown_set_lists_valid_names() -> None:
    with pytest.raises(ConfigError) as info:
        procedural_set("trian", 0)
    for name in SET_NAMES:
        assert name in str(info.value)


@pytest.mark.parametrize("seed", [-1, 1.5, True])
def test_bad_seed_is_rejected(seed: object) -> None:
    with pytest.raises(ConfigError, match="seed"):
        procedural_set("train", seed)  # type: ignore[arg-type]
