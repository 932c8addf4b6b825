"""Contact sheets: one rendered tile per object of a set, labelled with its name and size.

All objects go into one MuJoCo model (spaced well apart) rendered by one offscreen Renderer, with
a free camera framing each object in turn, so a 100-object sheet costs one compile.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import trimesh
from PIL import Image, ImageDraw, ImageFont

from harness.errors import GraspbenchError

# Objects sit this far apart so that no neighbour enters a tile.
SPACING_M = 2.0
# The camera looks down at this elevation, from this azimuth (degrees, MuJoCo's convention).
ELEVATION_DEG = -35.0
AZIMUTH_DEG = 135.0
LABEL_HEIGHT_PX = 34
NEAR_CLIP_M = 0.002
FAR_CLIP_M = 100.0
PALETTE = ((0.85, 0.45, 0.25), (0.3, 0.55, 0.8), (0.45, 0.7, 0.35), (0.8, 0.7, 0.3), (0.6, 0.4, 0.7))


@dataclass(frozen=True)
class SheetItem:
    """One object to draw: its name and its surface mesh in metres."""

    name: str
    mesh: trimesh.Trimesh


def render_contact_sheet(
    items: Sequence[SheetItem], out: Path, *, title: str, tile_px: int = 200, columns: int = 10
) -> Path:
    """Render `items` into a labelled grid PNG at `out` and return the path."""
    if not items:
        raise GraspbenchError(f"contact sheet {title!r}: no objects to draw")
    spec = mujoco.MjSpec()
    spec.visual.global_.offwidth = tile_px
    spec.visual.global_.offheight = tile_px
    # Clip planes scale with the model extent, which spans the whole grid: fix them so a camera
    # a few centimetres from a small object does not cut through it.
    spec.stat.extent = 1.0
    spec.visual.map.znear = NEAR_CLIP_M
    spec.visual.map.zfar = FAR_CLIP_M
    spec.visual.headlight.ambient = np.array([0.45, 0.45, 0.45])
    spec.visual.headlight.diffuse = np.array([0.55, 0.55, 0.55])
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[1.0, 1.0, 1.0],
        rgb2=[0.82, 0.85, 0.9],
        width=64,
        height=64,
    )
    centres = []
    for i, item in enumerate(items):
        mesh = item.mesh
        centre = np.array([SPACING_M * (i % columns), SPACING_M * (i // columns), 0.0])
        spec.add_mesh(
            name=f"m{i}",
            uservert=(np.asarray(mesh.vertices) - mesh.bounds.mean(axis=0)).astype(np.float32).ravel(),
            userface=np.asarray(mesh.faces, np.int32).ravel().tolist(),
        )
        geom = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"m{i}", pos=centre.tolist())
        geom.rgba = np.array([*PALETTE[i % len(PALETTE)], 1.0], np.float32)
        centres.append((centre, float(np.linalg.norm(mesh.extents))))
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rows = math.ceil(len(items) / columns)
    sheet = Image.new("RGB", (columns * tile_px, rows * (tile_px + LABEL_HEIGHT_PX) + 40), "white")
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default(size=12)
    draw.text((8, 8), title, fill="black", font=ImageFont.load_default(size=20))
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.elevation, camera.azimuth = ELEVATION_DEG, AZIMUTH_DEG
    with mujoco.Renderer(model, height=tile_px, width=tile_px) as renderer:
        for i, (item, (centre, diagonal)) in enumerate(zip(items, centres, strict=True)):
            camera.lookat[:] = centre
            camera.distance = 1.6 * diagonal / (2 * math.tan(math.radians(model.vis.global_.fovy) / 2))
            renderer.update_scene(data, camera)
            tile = Image.fromarray(renderer.render())
            x, y = (i % columns) * tile_px, 40 + (i // columns) * (tile_px + LABEL_HEIGHT_PX)
            sheet.paste(tile, (x, y))
            size_cm = " x ".join(f"{e * 100:.0f}" for e in sorted(item.mesh.extents, reverse=True))
            draw.text((x + 4, y + tile_px + 2), item.name[-28:], fill="black", font=font)
            draw.text((x + 4, y + tile_px + 17), f"{size_cm} cm", fill="gray", font=font)
    out.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(out)
    return out
