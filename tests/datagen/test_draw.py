"""A recipe that does not fit loses objects, deterministically, instead of leaving a gap."""

from __future__ import annotations

import pytest
import trimesh
from tiny_assets import TinyAsset, tiny_asset

from harness.datagen.draw import draw_recipe
from harness.datagen.plan import SceneRecipe
from harness.env.config import EnvConfig
from harness.scene.clutter import PackedConfig
from harness.scene.spec import Cell, SceneError

# A 14 cm square workspace: two 6 cm cubes stand in it, five do not.
SMALL_CELL = Cell(workspace_low_m=(-0.07, -0.07, 0.0), workspace_high_m=(0.07, 0.07, 0.3))


@pytest.fixture(scope="module")
def cubes() -> dict[str, TinyAsset]:
    return {f"cube_{c}": tiny_asset(f"cube_{c}", trimesh.creation.box((0.06,) * 3)) for c in "abcde"}


def _env(cubes: dict[str, TinyAsset], cell: Cell = SMALL_CELL) -> EnvConfig:
    return EnvConfig(
        assets=tuple(cubes.values()),
        cell=cell,
        max_scene_draws=2,
        packed=PackedConfig(max_attempts_per_object=40),
    )


def test_a_packed_recipe_too_large_for_the_cell_drops_the_objects_that_found_no_spot(
    cubes: dict[str, TinyAsset],
) -> None:
    recipe = SceneRecipe(index=0, kind="packed", objects=tuple(cubes), pose_index=0, seed=11)
    drawn = draw_recipe(recipe, cubes, _env(cubes))
    kept = [o.asset for o in drawn.scene.objects]
    assert drawn.dropped and len(kept) + len(drawn.dropped) == len(recipe.objects)
    assert set(kept).isdisjoint(drawn.dropped)
    # Each drop is the object its layout failed on, and the reason says so.
    assert all(repr(name) in reason for name, reason in zip(drawn.dropped, drawn.reasons, strict=True))
    assert drawn.redraw_json() == {"dropped": list(drawn.dropped), "reasons": list(drawn.reasons)}
    again = draw_recipe(recipe, cubes, _env(cubes))
    assert again.dropped == drawn.dropped
    assert again.scene.objects == drawn.scene.objects


def test_a_recipe_that_fits_is_drawn_unchanged(cubes: dict[str, TinyAsset]) -> None:
    recipe = SceneRecipe(index=0, kind="packed", objects=("cube_a", "cube_b"), pose_index=0, seed=3)
    drawn = draw_recipe(recipe, cubes, _env(cubes, Cell()))
    assert drawn.dropped == () and [o.asset for o in drawn.scene.objects] == ["cube_a", "cube_b"]


def test_a_recipe_that_fails_with_one_object_left_raises(cubes: dict[str, TinyAsset]) -> None:
    tiny = Cell(workspace_low_m=(-0.02, -0.02, 0.0), workspace_high_m=(0.02, 0.02, 0.3))
    recipe = SceneRecipe(index=0, kind="packed", objects=("cube_a", "cube_b"), pose_index=0, seed=3)
    with pytest.raises(SceneError, match="packed"):
        draw_recipe(recipe, cubes, _env(cubes, tiny))
