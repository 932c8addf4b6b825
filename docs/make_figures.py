"""Render the pictures in docs/simulation.md: an isolated and a cluttered scene with the arm.

Run:  MUJOCO_GL=egl python docs/make_figures.py   (writes docs/images/scene_*.png)
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from PIL import Image

from harness.assets.cache import AssetCache
from harness.assets.config import PipelineConfig
from harness.assets.library import build_entries, set_entries
from harness.perception.camera import CameraIntrinsics, CameraPose, add_camera
from harness.perception.render import DepthCamera, configure_visual
from harness.scene.build import build_mjspec, set_scene_state
from harness.scene.clutter import pile_scene
from harness.scene.isolated import isolated_scene
from harness.scene.spec import SceneSpec

OUT = Path(__file__).parent / "images"
VIEW = CameraIntrinsics.from_fovy(45.0, 1024, 640)
EYE_M = (0.9, -1.1, 0.9)
TARGET_M = (-0.15, 0.0, 0.1)
CLOSE_EYE_M = (0.45, -0.45, 0.45)
CLOSE_TARGET_M = (0.0, 0.0, 0.03)
PALETTE = (
    (0.85, 0.45, 0.25, 1),
    (0.3, 0.55, 0.8, 1),
    (0.45, 0.7, 0.35, 1),
    (0.8, 0.7, 0.3, 1),
    (0.6, 0.4, 0.7, 1),
)


def render(scene: SceneSpec, assets: dict, eye: tuple, target: tuple) -> np.ndarray:
    spec = build_mjspec(scene, assets)
    configure_visual(spec, near_m=0.05, far_m=10.0, width=VIEW.width, height=VIEW.height)
    pose = CameraPose.look_at(eye, target)
    add_camera(spec.worldbody, "figure", VIEW, pose)
    spec.visual.headlight.ambient[:] = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse[:] = [0.5, 0.5, 0.5]
    spec.worldbody.add_light(
        pos=[0.3, -0.5, 2.0], dir=[-0.15, 0.25, -1.0], diffuse=[0.6, 0.6, 0.6], castshadow=True
    )
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.95, 0.96, 1.0],
        rgb2=[0.7, 0.75, 0.82],
        width=64,
        height=64,
    )
    model = spec.compile()
    for i, placed in enumerate(scene.objects):
        body = model.body(placed.instance).id
        model.geom_rgba[model.geom_bodyid == body] = PALETTE[i % len(PALETTE)]
    data = mujoco.MjData(model)
    set_scene_state(model, data, scene)
    with DepthCamera(model, VIEW.width, VIEW.height) as camera:
        return camera.render_rgb(data, "figure", shadows=True)


def main() -> None:
    cache = AssetCache()
    assets = {
        r.asset.name: r.asset
        for r in build_entries(set_entries("realworld", cache), PipelineConfig(), cache)
        if r.asset is not None
    }
    rng = np.random.default_rng(0)
    mug = assets["similar/mug_003"]
    isolated = isolated_scene(mug, 0, rng)
    names = [
        "similar/mug_003",
        "novel/necked_003",
        "similar/banana_003",
        "novel/star_001",
        "similar/bottle_001",
    ]
    pile = pile_scene([assets[n] for n in names], rng)
    for name, scene in (("isolated", isolated), ("clutter", pile)):
        Image.fromarray(render(scene, assets, EYE_M, TARGET_M)).save(OUT / f"scene_{name}.png")
        Image.fromarray(render(scene, assets, CLOSE_EYE_M, CLOSE_TARGET_M)).save(
            OUT / f"scene_{name}_close.png"
        )


if __name__ == "__main__":
    main()
