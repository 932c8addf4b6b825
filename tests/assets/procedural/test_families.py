"""Every procedural family builds valid, correctly sized, deterministic meshes over its whole range."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from harness.assets.procedural.adversarial import (
    ADVERSARIAL_MAX_EXTENT_M,
    ADVERSARIAL_MAX_SMALLEST_EXTENT_M,
    ADVERSARIAL_MIN_EXTENT_M,
)
from harness.assets.procedural.families import FAMILIES, family_names, get_family
from harness.assets.procedural.family import Family
from harness.assets.procedural.household import HOUSEHOLD_MAX_EXTENT_M, HOUSEHOLD_MIN_EXTENT_M
from harness.assets.procedural.sets import ObjectSpec, procedural_set
from harness.errors import ConfigError

#: Face-count band: enough for smooth contacts, few enough for CoACD and MuJoCo.
MIN_FACES, MAX_FACES = 300, 4000
#: Families whose point is non-convexity (necks, fins, knobs, notches, hooks, dents, cavities):
#: their volume must stay well below their convex hull's everywhere in the parameter box.
NONCONVEX_FAMILIES = ("blob", "bowl", "hook", "knobby", "mug", "necked", "star", "thin_fin")
MAX_HULL_FILL = 0.9


def check_mesh(family: Family, mesh: trimesh.Trimesh) -> None:
    """The contract of every build: one closed positive solid, centred, sized for the 2F-85."""
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    assert mesh.volume > 0
    assert mesh.body_count == 1
    assert np.all(np.isfinite(mesh.vertices))
    np.testing.assert_allclose(mesh.bounds.mean(axis=0), 0.0, atol=1e-12)
    assert MIN_FACES <= len(mesh.faces) <= MAX_FACES
    extents = np.sort(mesh.extents)
    if family.kind == "household":
        assert HOUSEHOLD_MIN_EXTENT_M <= extents[-1] <= HOUSEHOLD_MAX_EXTENT_M
    else:
        assert ADVERSARIAL_MIN_EXTENT_M <= extents[-1] <= ADVERSARIAL_MAX_EXTENT_M
        assert extents[0] < ADVERSARIAL_MAX_SMALLEST_EXTENT_M
    if family.name in NONCONVEX_FAMILIES:
        assert mesh.volume / mesh.convex_hull.volume < MAX_HULL_FILL


def test_registry_has_both_kinds() -> None:
    assert len(family_names("household")) >= 9
    assert len(family_names("adversarial")) >= 6
    assert set(family_names("household")) | set(family_names("adversarial")) == set(FAMILIES)


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_family_is_well_formed(name: str) -> None:
    family = FAMILIES[name]
    assert family.name == name
    lo, hi = family.density_range_kg_m3
    assert 50.0 <= lo < hi <= 2500.0
    for key, (low, high) in family.param_ranges.items():
        assert low < high, key
        assert key.endswith(("_m", "_deg", "_frac", "_ratio", "_count", "_seed", "_code")), key
    assert family.integer_params <= set(family.param_ranges)


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_corners_and_middle_build_valid_meshes(name: str) -> None:
    family = FAMILIES[name]
    for params in family.corners_and_middle():
        check_mesh(family, family.build(params))


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_random_parameters_build_valid_meshes(name: str) -> None:
    family = FAMILIES[name]

    @settings(max_examples=8, deadline=None, derandomize=True, database=None)
    @given(st.integers(0, 2**32 - 1))
    def check(seed: int) -> None:
        params = family.sample(np.random.default_rng(seed))
        family.check_params(params)
        check_mesh(family, family.build(params))

    check()


def test_blob_dents_hold_for_many_seeds() -> None:
    """A blob's non-convexity comes from its noise, so check it across seeds at the weakest bumps."""
    family = FAMILIES["blob"]
    weakest = {k: (lo + hi) / 2 for k, (lo, hi) in family.param_ranges.items()}
    weakest["bump_frac"] = family.param_ranges["bump_frac"][0]
    for seed in range(0, 10_000, 250):
        mesh = family.build({**weakest, "noise_seed": float(seed)})
        assert mesh.volume / mesh.convex_hull.volume < MAX_HULL_FILL, seed


def test_mug_and_bowl_are_open_containers() -> None:
    """A vertical ray down the axis enters the cavity and first hits the floor, not a lid."""
    for name in ("mug", "bowl"):
        family = FAMILIES[name]
        mesh = family.build(family.corners_and_middle()[-1])
        top = mesh.bounds[1, 2]
        hits, _, _ = mesh.ray.intersects_location([[0.0, 0.0, top + 0.01]], [[0.0, 0.0, -1.0]])
        assert hits[:, 2].max() < top - 0.02, name


def test_tool_styles_differ() -> None:
    family = FAMILIES["tool"]
    base = {k: (lo + hi) / 2 for k, (lo, hi) in family.param_ranges.items()}
    shapes = {tuple(np.round(family.build({**base, "style_code": c}).extents, 6)) for c in (0.1, 0.5, 0.9)}
    assert len(shapes) == 3


def mesh_digest(mesh: trimesh.Trimesh) -> str:
    return hashlib.sha256(mesh.vertices.tobytes() + mesh.faces.tobytes()).hexdigest()


def sample_specs() -> list[ObjectSpec]:
    """Two objects of every family: the first two of each in train and novel."""
    specs = [*procedural_set("train", 0), *procedural_set("novel", 0)]
    return [s for s in specs if s.name.endswith(("_000", "_001"))]


def test_building_twice_is_bit_identical() -> None:
    for spec in sample_specs():
        a, b = spec.build(), spec.build()
        assert a.vertices.tobytes() == b.vertices.tobytes(), spec.name
        assert a.faces.tobytes() == b.faces.tobytes(), spec.name


def test_builds_match_in_a_fresh_process() -> None:
    """Another interpreter (other hash seed, one thread) builds the same bytes from the JSON specs."""
    specs = sample_specs()
    code = (
        "import hashlib, json, sys\n"
        "from harness.assets.procedural.sets import ObjectSpec\n"
        "for data in json.load(sys.stdin):\n"
        "    m = ObjectSpec.from_json(data).build()\n"
        "    print(hashlib.sha256(m.vertices.tobytes() + m.faces.tobytes()).hexdigest())\n"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345", "OMP_NUM_THREADS": "1"}
    stdin = json.dumps([spec.to_json() for spec in specs])
    out = subprocess.run(
        [sys.executable, "-c", code], input=stdin, capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.split() == [mesh_digest(spec.build()) for spec in specs]


def test_unknown_family_lists_valid_names() -> None:
    with pytest.raises(ConfigError) as info:
        get_family("mugg")
    for name in FAMILIES:
        assert name in str(info.value)


def test_bad_parameters_are_rejected() -> None:
    family = FAMILIES["can"]
    good = family.corners_and_middle()[-1]
    missing = {k: v for k, v in good.items() if k != "rim_m"}
    with pytest.raises(ConfigError, match="rim_m"):
        family.check_params(missing)
    with pytest.raises(ConfigError, match="radius_m"):
        family.check_params({**good, "radius_m": 1.0})
    with pytest.raises(ConfigError, match="whole number"):
        FAMILIES["star"].check_params({**FAMILIES["star"].corners_and_middle()[-1], "points_count": 4.5})
    spec = ObjectSpec.create("can_x", "can", {**good, "height_m": 0.5}, 500.0, "train")
    with pytest.raises(ConfigError, match="height_m"):
        spec.build()


@pytest.mark.slow
def test_a_round_ball_rests_on_its_flat(tmp_path) -> None:
    """MuJoCo has no rolling resistance: train/sphere_001 (aspect ratios 0.97 and 1.06) found no
    resting pose before the balls had their flat, and dropped out of the set."""
    from harness.assets.cache import AssetCache  # noqa: PLC0415
    from harness.assets.config import PipelineConfig  # noqa: PLC0415
    from harness.assets.library import build_entries, set_entries  # noqa: PLC0415

    cache = AssetCache(tmp_path)
    entry = next(e for e in set_entries("train", cache) if e.name == "sphere_001")
    (result,) = build_entries([entry], PipelineConfig(), cache)
    assert result.asset is not None, result.error
    down = np.array(result.asset.stable_poses[0].down_object)
    np.testing.assert_allclose(down, [0.0, 0.0, -1.0], atol=0.02)
