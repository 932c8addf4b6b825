"""The stroke-fit rule: what a 2F-85 can pinch as an object rests, on shapes with known answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from harness.assets.procedural.sets import fits_stroke, procedural_set, stroke_memo_key
from harness.assets.procedural.stroke_fit import (
    PINCH_MAX_WIDTH_M,
    POSES_CHECKED,
    StrokeFit,
    load_memo,
    store_memo,
    stroke_fit,
)
from harness.protocols.protocols import ISOLATED_POSES_PER_OBJECT


def test_checks_as_many_poses_as_the_isolated_protocol_uses() -> None:
    """The rule judges trimesh's analytic resting poses; the protocol rests objects in the
    MuJoCo-confirmed ones (harness.assets.stable_poses), the same candidates, most probable first."""
    assert POSES_CHECKED == ISOLATED_POSES_PER_OBJECT


@pytest.mark.parametrize(
    ("diameter_m", "fits"), [(0.060, True), (PINCH_MAX_WIDTH_M - 0.005, True), (0.095, False), (0.110, False)]
)
def test_a_ball_fits_only_if_narrower_than_the_stroke(diameter_m: float, fits: bool) -> None:
    ball = trimesh.creation.icosphere(subdivisions=3, radius=diameter_m / 2)
    assert stroke_fit(ball).fits is fits


def test_a_box_fits_when_its_resting_face_is_narrow() -> None:
    # A 150 x 120 x 75 mm box rests on its 150 x 120 face: every horizontal pinch is wider than the
    # stroke, and its 75 mm height is vertical, which no grasp from above closes across.
    assert not stroke_fit(trimesh.creation.box((0.150, 0.120, 0.075))).fits
    assert stroke_fit(trimesh.creation.box((0.150, 0.050, 0.040))).fits


def test_a_can_wider_than_the_stroke_does_not_fit_standing_up() -> None:
    # Standing on its lid, a 110 mm can offers only chords whose normals are far off the line.
    can = trimesh.creation.cylinder(radius=0.055, height=0.12, sections=48)
    verdict = stroke_fit(can)
    assert not verdict.fits
    slim = trimesh.creation.cylinder(radius=0.033, height=0.12, sections=48)
    assert stroke_fit(slim).fits


def test_a_flat_part_below_the_table_cut_cannot_be_pinched() -> None:
    # A 4 mm plate: its pinch points are below the 5 mm the cloud calls table.
    assert not stroke_fit(trimesh.creation.box((0.06, 0.04, 0.004))).fits


def test_verdict_is_deterministic() -> None:
    mesh = trimesh.creation.annulus(r_min=0.03, r_max=0.045, height=0.06, sections=48)
    assert stroke_fit(mesh) == stroke_fit(mesh.copy())


def test_memo_round_trip_and_a_corrupt_memo_is_recomputed(tmp_path: Path) -> None:
    spec = procedural_set("similar", 0)[0]
    key = stroke_memo_key(spec)
    assert load_memo(tmp_path, key) is None
    fresh = fits_stroke(spec, tmp_path)
    assert load_memo(tmp_path, key) == fresh == fits_stroke(spec)
    (tmp_path / f"{key}.json").write_text("{not json", encoding="utf-8")
    assert fits_stroke(spec, tmp_path) == fresh
    store_memo(tmp_path, key, StrokeFit((0, 0, 0)))
    assert fits_stroke(spec, tmp_path) == StrokeFit((0, 0, 0))  # the memo is what it reads


def test_every_realworld_object_fits_and_some_similar_draws_do_not(stroke_memo: Path) -> None:
    realworld = procedural_set("realworld", 0, memo_dir=stroke_memo)
    assert all(fits_stroke(s, stroke_memo).fits for s in realworld)
    verdicts = {s.name: fits_stroke(s, stroke_memo).fits for s in procedural_set("similar", 0)}
    assert not verdicts["sphere_001"] and not verdicts["box_001"]  # 95 mm ball, box on its face


def test_the_paper_real_meshes_all_fit(shared_objects: Path) -> None:
    """The rule accepts every object the paper's real robot was tested on."""
    meshes = sorted(shared_objects.glob("*/*.obj"))
    assert len(meshes) == 20
    for path in meshes:
        mesh = trimesh.load(path, force="mesh")
        assert isinstance(mesh, trimesh.Trimesh)
        if np.max(mesh.extents) > 1.0:  # millimetres
            mesh.apply_scale(0.001)
        verdict = stroke_fit(mesh)
        assert verdict.fits, f"{path.name}: {verdict}"
