"""Metric depth, instance segmentation and RGB from MuJoCo cameras, one Renderer per process.

MuJoCo's Renderer already returns metric planar z; background reads the far plane, which is
mapped here to `INVALID_DEPTH_M`. The clip planes are `vis.map.znear/zfar * stat.extent`, and
the extent grows as objects are added, so `configure_visual` pins extent to 1 and makes
znear/zfar literal metres. Sites and tendons are hidden by default: MuJoCo draws sites in
groups 0-2, and they would otherwise show up in depth as floating spheres.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import TracebackType

import mujoco
import numpy as np

from harness.errors import ConfigError
from harness.headless import check_renderer_backend
from harness.perception.camera import (
    INVALID_DEPTH_M,
    CameraIntrinsics,
    CameraPose,
    camera_id,
    intrinsics_from_model,
)

DEFAULT_NEAR_M = 0.1
DEFAULT_FAR_M = 3.0
DEFAULT_GEOM_GROUPS = (0, 1, 2)
# Background pixels read the far plane to within float32 rounding (measured: 1.2e-6 relative).
FAR_PLANE_REL_TOL = 1e-4
BACKGROUND_INSTANCE = -1
_NUM_GROUPS = 6


def probe_gl(size_px: int = 16) -> str | None:
    """None if an offscreen `mujoco.Renderer` can be created in this process, else the reason.

    Lets callers (tests, the CLI) skip or fail with the GL error text instead of a traceback.
    """
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.1, 0, 0])
    try:
        check_renderer_backend()
        renderer = mujoco.Renderer(spec.compile(), size_px, size_px)
    except Exception as exc:  # EGL/OSMesa/GLFW each fail with their own exception types
        return f"no offscreen GL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): {exc!r}"
    renderer.close()
    return None


def configure_visual(
    spec: mujoco.MjSpec,
    near_m: float = DEFAULT_NEAR_M,
    far_m: float = DEFAULT_FAR_M,
    width: int = 640,
    height: int = 480,
) -> None:
    """Fix the clip planes in metres and size the offscreen buffer, on `spec` before compile.

    Sets stat.extent = 1 so that znear/zfar are metres whatever the scene holds (the extent
    otherwise also moves the clip planes). The offscreen buffer only grows, never shrinks, and is
    not multisampled: resolving MuJoCo's default 4 samples cost a quarter of each depth render and
    over a third of each segmentation render on llvmpipe, where depth and segmentation images
    come out identical either way (the golden records did not move); colour loses its antialiasing.
    """
    if not 0.0 < near_m < far_m:
        raise ConfigError(f"clip planes near_m={near_m}, far_m={far_m} must satisfy 0 < near < far")
    spec.stat.extent = 1.0
    spec.visual.map.znear = near_m
    spec.visual.map.zfar = far_m
    spec.visual.global_.offwidth = max(int(spec.visual.global_.offwidth), width)
    spec.visual.global_.offheight = max(int(spec.visual.global_.offheight), height)
    spec.visual.quality.offsamples = 0


def set_clip_planes(model: mujoco.MjModel, near_m: float, far_m: float) -> None:
    """Same clip planes on an already compiled model (relative to its extent)."""
    if not 0.0 < near_m < far_m:
        raise ConfigError(f"clip planes near_m={near_m}, far_m={far_m} must satisfy 0 < near < far")
    model.vis.map.znear = near_m / model.stat.extent
    model.vis.map.zfar = far_m / model.stat.extent


def clip_planes_m(model: mujoco.MjModel) -> tuple[float, float]:
    """(near, far) in metres as the renderer uses them."""
    extent = float(model.stat.extent)
    return float(model.vis.map.znear) * extent, float(model.vis.map.zfar) * extent


def instance_lookup(model: mujoco.MjModel, instance_of_body: Mapping[str, int]) -> np.ndarray:
    """Instance index of every geom, shape (ngeom,), int32; -1 for unmapped geoms.

    A geom belongs to the nearest mapped body among its body and that body's ancestors, so
    mapping an object's (or robot's) root body labels all of its links.
    """
    body_instance = np.full(model.nbody, BACKGROUND_INSTANCE, np.int32)
    remaining = dict(instance_of_body)
    for b in range(model.nbody):  # MuJoCo orders parents before children.
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
        if name is not None and name in remaining:
            body_instance[b] = remaining.pop(name)
        elif b > 0:
            body_instance[b] = body_instance[model.body_parentid[b]]
    if remaining:
        raise ConfigError(f"bodies {sorted(remaining)} are not in the model; map existing body names")
    return body_instance[model.geom_bodyid]


@dataclass(frozen=True, eq=False)
class CameraFrame:
    """One view: depth (H, W) float32 metres, optional instances (H, W) int32 and rgb (H, W, 3)."""

    depth_m: np.ndarray
    intrinsics: CameraIntrinsics
    pose: CameraPose
    instances: np.ndarray | None = None
    rgb: np.ndarray | None = None


class DepthCamera:
    """Renders any camera of one model; owns one lazily created `mujoco.Renderer`.

    The GL context belongs to the process that first renders; using the object in another
    process (after fork) raises instead of touching a foreign context. Call `close()` (or use
    `with`) to free it. Every render can override the camera's pose with a `CameraPose`
    (world-from-camera), which is how known wrist poses are rendered without editing the model,
    and the geom groups it shows (`geom_groups`, default the camera's own), so views of one model
    that show different groups share one renderer: creating one uploads every mesh of the model
    (0.3 s with the UR10e's visual meshes).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int = 640,
        height: int = 480,
        *,
        geom_groups: Sequence[int] = DEFAULT_GEOM_GROUPS,
        max_geom: int = 10000,
    ) -> None:
        buf_w, buf_h = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
        if width > buf_w or height > buf_h:
            raise ConfigError(
                f"render size {width}x{height} exceeds the model's offscreen buffer {buf_w}x{buf_h}; "
                "call harness.perception.render.configure_visual(spec, ..., width, height) before "
                "compiling, or set <visual><global offwidth=... offheight=.../></visual>"
            )
        self.model = model
        self.width = width
        self.height = height
        self._max_geom = max_geom
        self._groups = tuple(geom_groups)
        self._options: dict[tuple[int, ...], mujoco.MjvOption] = {}
        self._renderer: mujoco.Renderer | None = None
        self._pid: int | None = None
        self._closed = False

    @property
    def clip_planes_m(self) -> tuple[float, float]:
        return clip_planes_m(self.model)

    def intrinsics(self, camera: int | str) -> CameraIntrinsics:
        return intrinsics_from_model(self.model, camera, self.width, self.height)

    def _get_renderer(self) -> mujoco.Renderer:
        if self._closed:
            raise RuntimeError("DepthCamera was closed; create a new one")
        if self._renderer is None:
            check_renderer_backend()
            self._renderer = mujoco.Renderer(self.model, self.height, self.width, max_geom=self._max_geom)
            self._pid = os.getpid()
        elif self._pid != os.getpid():
            raise RuntimeError(
                f"DepthCamera's GL context was created in process {self._pid}, not {os.getpid()}; "
                "create the DepthCamera inside each worker process"
            )
        return self._renderer

    def _option(self, geom_groups: Sequence[int] | None) -> mujoco.MjvOption:
        """The visualisation options that show `geom_groups` (None: the camera's own) and no
        sites or tendons."""
        groups = self._groups if geom_groups is None else tuple(geom_groups)
        if groups not in self._options:
            option = mujoco.MjvOption()
            option.geomgroup[:] = [int(g in groups) for g in range(_NUM_GROUPS)]
            option.sitegroup[:] = 0
            option.tendongroup[:] = 0
            self._options[groups] = option
        return self._options[groups]

    def _update(
        self, data: mujoco.MjData, cid: int, pose: CameraPose | None, geom_groups: Sequence[int] | None
    ) -> mujoco.Renderer:
        renderer = self._get_renderer()
        option = self._option(geom_groups)
        if pose is None:
            renderer.update_scene(data, cid, option)
            return renderer
        saved_pos, saved_mat = data.cam_xpos[cid].copy(), data.cam_xmat[cid].copy()
        try:
            data.cam_xpos[cid] = pose.position_m
            data.cam_xmat[cid] = pose.mujoco_xmat().ravel()
            renderer.update_scene(data, cid, option)
        finally:
            data.cam_xpos[cid], data.cam_xmat[cid] = saved_pos, saved_mat
        return renderer

    def render_depth(
        self,
        data: mujoco.MjData,
        camera: int | str,
        pose: CameraPose | None = None,
        *,
        geom_groups: Sequence[int] | None = None,
    ) -> np.ndarray:
        """Metric planar depth, shape (H, W), float32; background is `INVALID_DEPTH_M`."""
        renderer = self._update(data, camera_id(self.model, camera), pose, geom_groups)
        renderer.enable_depth_rendering()
        depth = renderer.render()
        renderer.disable_depth_rendering()
        far = self.clip_planes_m[1]
        depth[depth >= far * (1.0 - FAR_PLANE_REL_TOL)] = INVALID_DEPTH_M
        return depth

    def render_instances(
        self,
        data: mujoco.MjData,
        camera: int | str,
        lookup: np.ndarray,
        pose: CameraPose | None = None,
        *,
        geom_groups: Sequence[int] | None = None,
    ) -> np.ndarray:
        """Instance index per pixel, shape (H, W), int32; -1 for background and unmapped geoms.

        `lookup` is `instance_lookup(model, {body name: instance})`, computed once per scene.
        """
        if lookup.shape != (self.model.ngeom,):
            raise ConfigError(f"lookup has shape {lookup.shape}; expected ({self.model.ngeom},)")
        renderer = self._update(data, camera_id(self.model, camera), pose, geom_groups)
        renderer.enable_segmentation_rendering()
        seg = renderer.render()
        renderer.disable_segmentation_rendering()
        objid, objtype = seg[..., 0], seg[..., 1]
        is_geom = (objtype == int(mujoco.mjtObj.mjOBJ_GEOM)) & (objid >= 0)
        out = np.full(objid.shape, BACKGROUND_INSTANCE, np.int32)
        out[is_geom] = lookup[objid[is_geom]]
        return out

    def render_rgb(
        self, data: mujoco.MjData, camera: int | str, pose: CameraPose | None = None, *, shadows: bool = False
    ) -> np.ndarray:
        """Colour image, shape (H, W, 3), uint8. Shadows are off by default: 7-15x faster on llvmpipe."""
        renderer = self._update(data, camera_id(self.model, camera), pose, None)
        # Scene flags persist across renders, so set the flag both ways.
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
        return renderer.render()

    def capture(
        self,
        data: mujoco.MjData,
        camera: int | str,
        pose: CameraPose | None = None,
        *,
        lookup: np.ndarray | None = None,
        rgb: bool = False,
    ) -> CameraFrame:
        """Depth plus, on request, instances (pass `lookup`) and RGB, with intrinsics and pose."""
        cid = camera_id(self.model, camera)
        return CameraFrame(
            depth_m=self.render_depth(data, cid, pose),
            intrinsics=self.intrinsics(cid),
            pose=pose if pose is not None else CameraPose.from_data(self.model, data, cid),
            instances=None if lookup is None else self.render_instances(data, cid, lookup, pose),
            rgb=self.render_rgb(data, cid, pose) if rgb else None,
        )

    def close(self) -> None:
        """Free the GL context (idempotent). In a forked child the inherited context is left
        alone (kept referenced, never freed there): it belongs to the parent."""
        if self._renderer is not None and self._pid == os.getpid():
            self._renderer.close()
            self._renderer = None
        self._closed = True

    def __enter__(self) -> DepthCamera:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
