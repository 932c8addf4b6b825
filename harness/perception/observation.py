"""What a policy sees of a compiled scene: one fixed RealSense-like view, optionally a fused cloud.

Two modes:
- "single": one D435-like camera in front of and above the workspace (look-at from
  `camera_distance_m`, `camera_elevation_deg` down), opposite the arm so the arm at home does not
  occlude the workspace. The cloud, if on, is that view back-projected and cropped to the workspace.
- "fused": the same fixed view for depth, segmentation and RGB, plus `n_views` wrist-sweep views
  (VGN: 6 views, 0.6 m away, 30 deg from vertical) fused into a 5 mm TSDF over the workspace; the
  cloud is the TSDF's surface with its normals. Sweep views hide the robot (geom group 2): a wrist
  camera rides on the arm and never sees the arm from the outside, whereas rendering from those
  poses with the arm at home would put the gripper right in front of one of the lenses.

Clouds have a fixed size for Gymnasium: voxel-downsampled, then `max_points` drawn without
replacement from the per-call Generator (kept in voxel order), or padded with zeros and
`cloud_mask` False. Every random draw (depth noise, point sampling) comes from the Generator the
caller passes, so an observation is a pure function of (scene state, config, generator state).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import mujoco
import numpy as np
from gymnasium import spaces

from harness.errors import ConfigError
from harness.perception.camera import CameraIntrinsics, CameraPose, add_camera
from harness.perception.cloud import PointCloud, depth_to_cloud, voxel_downsample
from harness.perception.cloud_labels import LabelledView, cloud_instances
from harness.perception.noise import get_noise_model
from harness.perception.render import DepthCamera, configure_visual, instance_lookup
from harness.perception.tsdf import TSDFVolume, wrist_sweep_poses
from harness.scene.spec import DEFAULT_CELL, Cell
from policies import observation as keys

ObservationMode = Literal["single", "fused"]
OBSERVATION_MODES: tuple[str, ...] = get_args(ObservationMode)
OBSERVATION_CAMERA = "observer"
# Geom groups the wrist-sweep renders show: objects and furniture (0), not the robot's visuals (2).
SWEEP_GEOM_GROUPS = (0, 1)
# Box bounds of the unbounded observation entries, chosen finite so check_env does not warn.
POSE_BOUND = 100.0
PIXEL_BOUND = 1e5


@dataclass(frozen=True)
class ObservationConfig:
    """How a scene is observed (all lengths in metres, angles in degrees).

    Attributes:
        mode: "single" (the fixed view) or "fused" (fixed view + TSDF of wrist-sweep views).
        intrinsics: pinhole model and image size of every view (D435 colour 640 x 480 by default).
        noise: depth noise model name (`harness.perception.noise`: "none", "dex", "realsense").
        camera_distance_m, camera_elevation_deg, camera_azimuth_deg: the fixed camera's look-at
            from the workspace's bottom centre; azimuth from world +x counter-clockwise (0: the
            side opposite the arm, which stands at -x).
        n_views, sweep_distance_m, sweep_polar_deg: fused mode's wrist views on a circle around
            the workspace centre, `sweep_polar_deg` from the vertical.
        tsdf_voxel_m: TSDF voxel edge (VGN/GIGA: 5 mm).
        cloud: include cloud, normals and cloud_mask (required in fused mode).
        cloud_voxel_m: voxel size of the downsampling before the fixed-size draw.
        max_points: fixed cloud size N.
        crop_margin_m: the cloud (and the TSDF volume) extends this far beyond the workspace on
            every side, so the table surface under and around the objects is kept.
        segmentation: include per-pixel instance ids of the fixed view.
        cloud_instances: include the simulator's instance of every cloud point (`cloud_labels`;
            the ground-truth object masks C-SJO can use), -1 for none and for padding.
        rgb: include the fixed view's colour image.
        near_m, far_m: clip planes; depth beyond far is invalid (0).
    """

    mode: ObservationMode = "single"
    intrinsics: CameraIntrinsics = field(default_factory=CameraIntrinsics)
    noise: str = "none"
    camera_distance_m: float = 0.6
    camera_elevation_deg: float = 45.0
    camera_azimuth_deg: float = 0.0
    n_views: int = 6
    sweep_distance_m: float = 0.6
    sweep_polar_deg: float = 30.0
    tsdf_voxel_m: float = 0.005
    cloud: bool = True
    cloud_voxel_m: float = 0.005
    max_points: int = 20000
    crop_margin_m: float = 0.02
    segmentation: bool = True
    cloud_instances: bool = False
    rgb: bool = False
    near_m: float = 0.1
    far_m: float = 3.0

    def __post_init__(self) -> None:
        if self.mode not in OBSERVATION_MODES:
            raise ConfigError(f"observation mode {self.mode!r} is not one of {OBSERVATION_MODES}")
        if self.mode == "fused" and not self.cloud:
            raise ConfigError("fused observations produce a cloud; set cloud=True or use mode='single'")
        if self.n_views < 1 or self.max_points < 1:
            raise ConfigError(f"n_views ({self.n_views}) and max_points ({self.max_points}) must be >= 1")
        if not 0.0 < self.camera_elevation_deg <= 90.0 or not 0.0 <= self.sweep_polar_deg < 90.0:
            raise ConfigError("camera_elevation_deg must be in (0, 90] and sweep_polar_deg in [0, 90)")
        if min(self.camera_distance_m, self.sweep_distance_m, self.tsdf_voxel_m, self.cloud_voxel_m) <= 0:
            raise ConfigError("camera distances and voxel sizes must be positive")
        get_noise_model(self.noise)  # ConfigError naming the models if unknown


def fixed_camera_pose(config: ObservationConfig, cell: Cell = DEFAULT_CELL) -> CameraPose:
    """World-from-camera pose of the fixed view: look-at of the workspace's bottom centre."""
    target = cell.workspace_centre_m
    el, az = math.radians(config.camera_elevation_deg), math.radians(config.camera_azimuth_deg)
    offset = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    return CameraPose.look_at(target + config.camera_distance_m * offset, target)


def sweep_poses(config: ObservationConfig, cell: Cell = DEFAULT_CELL) -> list[CameraPose]:
    """Fused mode's `n_views` wrist-camera poses around the workspace centre."""
    polar = math.radians(config.sweep_polar_deg)
    return wrist_sweep_poses(
        cell.workspace_centre_m,
        radius_m=config.sweep_distance_m * math.sin(polar),
        height_m=config.sweep_distance_m * math.cos(polar),
        n_views=config.n_views,
    )


def prepare_spec(spec: mujoco.MjSpec, config: ObservationConfig, cell: Cell = DEFAULT_CELL) -> None:
    """Add the observation camera and fix clip planes and the offscreen buffer; before compile."""
    add_camera(spec.worldbody, OBSERVATION_CAMERA, config.intrinsics, fixed_camera_pose(config, cell))
    w, h = config.intrinsics.width, config.intrinsics.height
    configure_visual(spec, config.near_m, config.far_m, w, h)


def observation_space(config: ObservationConfig, max_instances: int) -> spaces.Dict:
    """The Gymnasium space of `Observer.observe`'s dict; segmentation ids lie in [-1, max_instances)."""
    h, w, n = config.intrinsics.height, config.intrinsics.width, config.max_points

    def box(low: float, high: float, shape: tuple[int, ...], dtype: type) -> spaces.Box:
        return spaces.Box(np.full(shape, low, dtype), np.full(shape, high, dtype), dtype=dtype)

    entries: dict[str, spaces.Space[np.ndarray]] = {
        keys.DEPTH: box(0.0, config.far_m, (h, w), np.float32),
        keys.INTRINSICS: box(-PIXEL_BOUND, PIXEL_BOUND, (3, 3), np.float32),
        keys.EXTRINSICS: box(-POSE_BOUND, POSE_BOUND, (4, 4), np.float32),
        keys.TABLE_TOP_Z: box(-POSE_BOUND, POSE_BOUND, (1,), np.float32),
    }
    if config.segmentation:
        entries[keys.SEGMENTATION] = box(-1, max(max_instances, 1) - 1, (h, w), np.int32)
    if config.rgb:
        entries[keys.RGB] = box(0, 255, (h, w, 3), np.uint8)
    if config.cloud:
        entries[keys.CLOUD] = box(-POSE_BOUND, POSE_BOUND, (n, 3), np.float32)
        entries[keys.NORMALS] = box(-1.0, 1.0, (n, 3), np.float32)
        entries[keys.CLOUD_MASK] = box(0, 1, (n,), np.bool_)
        if config.cloud_instances:
            entries[keys.CLOUD_INSTANCE] = box(-1, max(max_instances, 1) - 1, (n,), np.int32)
    return spaces.Dict(entries)


class Observer:
    """Observes one compiled scene whose spec went through `prepare_spec` with the same config.

    Owns its renderer (a GL context): create it in the process that renders, `close()` it (or use
    `with`) before dropping the model.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        config: ObservationConfig,
        instance_ids: Mapping[str, int],
        cell: Cell = DEFAULT_CELL,
    ) -> None:
        """`instance_ids` maps object body names to the ids written into `segmentation`."""
        self.model, self.config, self.cell = model, config, cell
        w, h = config.intrinsics.width, config.intrinsics.height
        self._camera = DepthCamera(model, w, h)  # the sweep views too, with their own geom groups
        self._lookup = instance_lookup(model, instance_ids)
        self._noise = get_noise_model(config.noise)
        self.intrinsics = self._camera.intrinsics(OBSERVATION_CAMERA)
        self._sweep_poses = sweep_poses(config, cell)
        margin = config.crop_margin_m
        self._crop_lo = np.asarray(cell.workspace_low_m) - margin
        self._crop_hi = np.asarray(cell.workspace_high_m) + margin
        self._render_s = 0.0
        self.last_timings_s: dict[str, float] = {}
        """The last `observe`'s wall time: rendering, and the rest (noise, fusion, the cloud)."""

    def observe(self, data: mujoco.MjData, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """The observation dict (fresh arrays; keys `policies.observation`, shapes `observation_space`):

        depth (H, W) float32 metres (0 invalid), intrinsics (3, 3) float32, extrinsics (4, 4)
        float32 world-from-camera (OpenCV axes), table_top_z (1,) float32; optionally segmentation
        (H, W) int32 (-1: not an object), rgb (H, W, 3) uint8, cloud (N, 3) float32 world metres,
        normals (N, 3) float32, cloud_mask (N,) bool (False rows are padding, zeros).
        """
        cfg = self.config
        start, self._render_s = time.perf_counter(), 0.0
        pose = CameraPose.from_data(self.model, data, OBSERVATION_CAMERA)
        depth = self._noisy_depth(data, None, rng)
        obs: dict[str, np.ndarray] = {
            keys.DEPTH: depth,
            keys.INTRINSICS: self.intrinsics.matrix.astype(np.float32),
            keys.EXTRINSICS: pose.world_from_camera.astype(np.float32),
            keys.TABLE_TOP_Z: np.array([self.cell.table_top_z_m], np.float32),
        }
        if cfg.segmentation:
            obs[keys.SEGMENTATION] = self._render(
                self._camera.render_instances, data, OBSERVATION_CAMERA, self._lookup
            )
        if cfg.rgb:
            obs[keys.RGB] = self.render_rgb(data)
        if cfg.cloud:
            views: list[LabelledView] = []
            if cfg.mode == "fused":
                cloud = self._fused_cloud(data, rng, views if cfg.cloud_instances else None)
            else:
                cloud = self._single_cloud(depth, pose)
                if cfg.cloud_instances:
                    seg = obs.get(keys.SEGMENTATION)
                    if seg is None:
                        seg = self._render(
                            self._camera.render_instances, data, OBSERVATION_CAMERA, self._lookup
                        )
                    views.append(LabelledView(pose, depth, seg))
            obs[keys.CLOUD], obs[keys.NORMALS], obs[keys.CLOUD_MASK] = self._fixed_size(cloud, rng)
            if cfg.cloud_instances:
                instance = cloud_instances(obs[keys.CLOUD], views, self.intrinsics)
                obs[keys.CLOUD_INSTANCE] = np.where(obs[keys.CLOUD_MASK], instance, -1).astype(np.int32)
        total = time.perf_counter() - start
        self.last_timings_s = {"render": self._render_s, "cloud": total - self._render_s}
        return obs

    def _render(self, method: Callable[..., np.ndarray], *args: Any, **kwargs: Any) -> np.ndarray:
        """`method(*args, **kwargs)`, a render of `self._camera`, its time added to `_render_s`."""
        start = time.perf_counter()
        try:
            return method(*args, **kwargs)
        finally:
            self._render_s += time.perf_counter() - start

    def render_rgb(self, data: mujoco.MjData) -> np.ndarray:
        """The fixed view in colour, (H, W, 3) uint8 (robot included)."""
        return self._render(self._camera.render_rgb, data, OBSERVATION_CAMERA)

    def _noisy_depth(
        self,
        data: mujoco.MjData,
        pose: CameraPose | None,
        rng: np.random.Generator,
        geom_groups: tuple[int, ...] | None = None,
    ) -> np.ndarray:
        clean = self._render(
            self._camera.render_depth, data, OBSERVATION_CAMERA, pose, geom_groups=geom_groups
        )
        depth = self._noise.apply(clean, rng)
        return np.minimum(depth, np.float32(self.config.far_m))  # noise may not leave the space

    def _single_cloud(self, depth: np.ndarray, pose: CameraPose) -> PointCloud:
        cloud = depth_to_cloud(depth, self.intrinsics, pose).crop(self._crop_lo, self._crop_hi)
        return voxel_downsample(cloud, self.config.cloud_voxel_m)

    def _fused_cloud(
        self, data: mujoco.MjData, rng: np.random.Generator, views: list[LabelledView] | None = None
    ) -> PointCloud:
        """The TSDF surface of the sweep views; with `views`, each view's depth and segmentation
        are appended to it (rendering them draws nothing from `rng`)."""
        volume = self.empty_volume()
        for pose in self._sweep_poses:
            depth = self._noisy_depth(data, pose, rng, SWEEP_GEOM_GROUPS)
            volume.integrate(depth, self.intrinsics, pose)
            if views is not None:
                seg = self._render(
                    self._camera.render_instances,
                    data,
                    OBSERVATION_CAMERA,
                    self._lookup,
                    pose,
                    geom_groups=SWEEP_GEOM_GROUPS,
                )
                views.append(LabelledView(pose, depth, seg))
        return voxel_downsample(volume.extract_cloud(), self.config.cloud_voxel_m)

    def empty_volume(self) -> TSDFVolume:
        """An empty TSDF over the observed box (the workspace and the crop margin), as the sweep
        views are fused into."""
        return TSDFVolume(self._crop_lo, self._crop_hi - self._crop_lo, self.config.tsdf_voxel_m)

    def _fixed_size(self, cloud: PointCloud, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
        n = self.config.max_points
        points = np.zeros((n, 3), np.float32)
        normals = np.zeros((n, 3), np.float32)
        mask = np.zeros(n, np.bool_)
        if len(cloud) > n:
            cloud = cloud.select(np.sort(rng.choice(len(cloud), n, replace=False)))
        k = len(cloud)
        points[:k] = cloud.points_m
        if cloud.normals is not None:
            normals[:k] = np.clip(cloud.normals, -1.0, 1.0)
        mask[:k] = True
        return points, normals, mask

    def close(self) -> None:
        """Free the GL context (idempotent)."""
        self._camera.close()

    def __enter__(self) -> Observer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
