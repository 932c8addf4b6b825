"""The ground truth of one scene from its built assets: scene labels and the AP's scene model.

One place turns a `SceneSpec` and the `ObjectAsset`s it names into what training and evaluation
read: `SceneLabels` (posed object labels minus the grasps the scene blocks, graspness) and the
`SceneModel` the AP judges grasps against. Object labels come from the label cache (built on a
miss), so every scene of a set shares them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from harness.ap.judge import SceneModel, scene_model
from harness.assets.asset import ObjectAsset
from harness.assets.cache import AssetCache
from harness.errors import ConfigError
from harness.labels.jaws import SdfField
from harness.labels.object_labels import LabelConfig
from harness.labels.scene_labels import SceneLabelConfig, SceneLabels, scene_labels
from harness.labels.store import object_labels
from harness.scene.spec import SceneSpec


@dataclass(frozen=True)
class SceneTruth:
    labels: SceneLabels
    model: SceneModel


def scene_truth(
    scene: SceneSpec,
    assets: Mapping[str, ObjectAsset],
    cache: AssetCache,
    label_config: LabelConfig | None = None,
    scene_config: SceneLabelConfig | None = None,
) -> SceneTruth:
    """Scene labels and scene model of `scene`, its assets given by name."""
    names = sorted({o.asset for o in scene.objects})
    absent = [n for n in names if n not in assets]
    if absent:
        raise ConfigError(f"the scene names assets {absent} that were not given; have: {sorted(assets)}")
    fields = {n: SdfField(assets[n].sdf) for n in names}
    labels = {n: object_labels(assets[n], cache, label_config)[0] for n in names}
    world = scene_labels(scene, labels, fields, scene_config)
    return SceneTruth(world, scene_model_of(scene, assets, fields))


def scene_model_of(
    scene: SceneSpec, assets: Mapping[str, ObjectAsset], fields: Mapping[str, SdfField] | None = None
) -> SceneModel:
    """The AP's model of `scene` (fields in scene order), reusing `fields` by asset name if given."""
    placed = scene.objects
    by_name = fields or {o.asset: SdfField(assets[o.asset].sdf) for o in placed}
    return scene_model(
        [by_name[o.asset] for o in placed],
        [o.transform() for o in placed],
        [assets[o.asset].surface_points for o in placed],
        scene.cell.table_top_z_m,
    )
