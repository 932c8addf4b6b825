"""A recipe's scene, made to fit: objects that cannot be laid out are dropped, deterministically.

A split must hold the scenes it promises, but a recipe drawn blind can ask for more than the cell
holds (ten packed objects with a wide bowl among them) or for a pile an object keeps rolling out
of. Rather than leave a gap, the scene is redrawn with one object fewer, until it can be made:
the object the layout failed on when the error names one, else the next of a removal order drawn
from the recipe's own seed. Every step depends only on the recipe, so a rerun on any worker makes
the same scene, and what was dropped (and why) is stored with it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from harness.datagen.plan import SceneRecipe
from harness.env.config import EnvConfig
from harness.env.scenes import draw_scene
from harness.scene.spec import SceneAsset, SceneError, SceneSpec

# The stream of the fallback removal order (stream 1 is the observation noise).
_DROP_STREAM = 2


@dataclass(frozen=True)
class DrawnScene:
    """The scene made for a recipe, the objects dropped to make it, and the error behind each drop."""

    scene: SceneSpec
    dropped: tuple[str, ...] = ()
    reasons: tuple[str, ...] = ()

    def redraw_json(self) -> dict[str, list[str]]:
        return {"dropped": list(self.dropped), "reasons": list(self.reasons)}


def draw_recipe(recipe: SceneRecipe, assets: Mapping[str, SceneAsset], env: EnvConfig) -> DrawnScene:
    """Draw `recipe`'s scene, dropping one object per failed layout; SceneError if one object fails."""
    objects = list(recipe.objects)
    shuffle = np.random.default_rng([recipe.seed, _DROP_STREAM]).permutation(len(objects))
    order = [objects[int(i)] for i in shuffle]
    dropped: list[str] = []
    reasons: list[str] = []
    while True:
        try:
            scene = draw_scene(recipe.kind, [assets[n] for n in objects], recipe.pose_index, recipe.seed, env)
            return DrawnScene(scene, tuple(dropped), tuple(reasons))
        except SceneError as exc:
            if len(objects) <= 1:
                raise
            victim = exc.culprit if exc.culprit in objects else next(n for n in order if n in objects)
            objects.remove(victim)
            dropped.append(victim)
            reasons.append(str(exc))
