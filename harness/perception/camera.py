"""Pinhole intrinsics, camera poses and MuJoCo cameras that reproduce them exactly.

Frames: a `CameraPose` is world-from-camera in the OpenCV camera frame (x right, y down,
z forward), the frame depth un-projection and TSDF fusion work in. MuJoCo's camera frame has
x right, y up and looks along -z; the two differ by diag(1, -1, -1) on the camera side.

Cameras are added to an MjSpec with `sensor_size/focal_pixel/principal_pixel/resolution`
rather than `fovy`: that is the only MuJoCo form that represents fx != fy and an off-centre
principal point (real D435 calibrations have both), and the compiled model then records the
full pinhole model in `cam_intrinsic`, so `intrinsics_from_model` can read it back at any
render size. `fovy` forces fx = fy and a centred principal point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from harness.errors import ConfigError

# Depth value of pixels with no measurement: background, beyond the far plane, dropouts.
# 0 rather than NaN: arithmetic stays finite, and it is the Open3D/VGN convention.
INVALID_DEPTH_M = 0.0
# RealSense D435 colour stream aligned at 640 x 480 (the intrinsics the benchmark assumes).
D435_WIDTH_PX = 640
D435_HEIGHT_PX = 480
D435_FOCAL_PX = 615.0
# Nominal pixel pitch for MuJoCo's sensor_size; it cancels out of the projection.
NOMINAL_PIXEL_PITCH_M = 1e-6
# OpenCV camera axes expressed in MuJoCo camera axes (and back): y and z flip.
CV_FROM_MJ = np.diag([1.0, -1.0, -1.0])
_DEGENERATE_NORM = 1e-9


def camera_id(model: mujoco.MjModel, camera: int | str) -> int:
    """The id of a camera given by name or id; ConfigError listing the cameras if absent."""
    if isinstance(camera, str):
        cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cid < 0:
            names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
            raise ConfigError(f"camera {camera!r} is not in the model; cameras: {names}")
        return cid
    if not 0 <= camera < model.ncam:
        raise ConfigError(f"camera id {camera} is out of range [0, {model.ncam})")
    return camera


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics; every field is in pixels. Pixel centres sit at integer + 0.5.

    Defaults: RealSense D435 colour-aligned 640 x 480, fx = fy = 615, principal point at the
    image centre.
    """

    width: int = D435_WIDTH_PX
    height: int = D435_HEIGHT_PX
    fx: float = D435_FOCAL_PX
    fy: float = D435_FOCAL_PX
    cx: float = D435_WIDTH_PX / 2
    cy: float = D435_HEIGHT_PX / 2

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ConfigError(f"image size {self.width}x{self.height} must be positive")
        if not (self.fx > 0 and self.fy > 0):
            raise ConfigError(f"focal lengths fx={self.fx}, fy={self.fy} must be positive pixels")

    @classmethod
    def from_fovy(cls, fovy_deg: float, width: int, height: int) -> CameraIntrinsics:
        """Square pixels and a centred principal point from a vertical field of view."""
        if not 0.0 < fovy_deg < 180.0:
            raise ConfigError(f"fovy_deg {fovy_deg} must be in (0, 180)")
        f = 0.5 * height / math.tan(0.5 * math.radians(fovy_deg))
        return cls(width=width, height=height, fx=f, fy=f, cx=width / 2, cy=height / 2)

    @property
    def fovy_deg(self) -> float:
        """Vertical field of view through the image centre, degrees."""
        return math.degrees(2.0 * math.atan(0.5 * self.height / self.fy))

    @property
    def matrix(self) -> np.ndarray:
        """The 3 x 3 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, width: int, height: int) -> CameraIntrinsics:
        """The same frustum sampled at another resolution (what MuJoCo renders at that size)."""
        sx, sy = width / self.width, height / self.height
        return CameraIntrinsics(width, height, self.fx * sx, self.fy * sy, self.cx * sx, self.cy * sy)

    def project(self, points_cam_m: np.ndarray) -> np.ndarray:
        """OpenCV camera-frame points (N, 3) -> continuous pixel coordinates (N, 2) as (u, v)."""
        p = np.asarray(points_cam_m, np.float64)
        return np.stack([self.fx * p[:, 0] / p[:, 2] + self.cx, self.fy * p[:, 1] / p[:, 2] + self.cy], -1)


@dataclass(frozen=True, eq=False)
class CameraPose:
    """World-from-camera rigid transform, camera frame OpenCV (x right, y down, z forward).

    Attributes:
        world_from_camera: shape (4, 4), float64, read-only; maps camera-frame points to world.
    """

    world_from_camera: np.ndarray

    def __post_init__(self) -> None:
        t = np.array(self.world_from_camera, dtype=np.float64)
        if t.shape != (4, 4):
            raise ConfigError(f"world_from_camera must be 4x4, got shape {t.shape}")
        r = t[:3, :3]
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise ConfigError("world_from_camera rotation must be orthonormal and right-handed")
        t.setflags(write=False)
        object.__setattr__(self, "world_from_camera", t)

    @classmethod
    def from_rt(cls, rotation: ArrayLike, position_m: ArrayLike) -> CameraPose:
        """From a world-from-camera rotation (3, 3) (OpenCV axes as columns) and position (3,)."""
        t = np.eye(4)
        t[:3, :3] = rotation
        t[:3, 3] = position_m
        return cls(t)

    @classmethod
    def look_at(cls, eye_m: ArrayLike, target_m: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> CameraPose:
        """Camera at `eye_m` (3,) looking at `target_m` (3,), image "up" (-y) toward `up` (3,).

        When the view direction is parallel to `up` (looking straight down with a z-up), world
        +y is used instead, so image rows run along world -y.
        """
        eye = np.asarray(eye_m, np.float64)
        z = np.asarray(target_m, np.float64) - eye
        if np.linalg.norm(z) < _DEGENERATE_NORM:
            raise ConfigError("look_at needs eye and target at different points")
        z /= np.linalg.norm(z)
        x = np.cross(z, np.asarray(up, np.float64))
        if np.linalg.norm(x) < 1e-6:
            x = np.cross(z, np.array([0.0, 1.0, 0.0]))
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        return cls.from_rt(np.stack([x, y, z], axis=1), eye)

    @classmethod
    def from_mujoco(cls, pos_m: ArrayLike, xmat: ArrayLike) -> CameraPose:
        """From MuJoCo's camera position (3,) and orientation (9,) or (3, 3), e.g. data.cam_xmat."""
        r_mj = np.asarray(xmat, np.float64).reshape(3, 3)
        return cls.from_rt(r_mj @ CV_FROM_MJ, np.asarray(pos_m, np.float64))

    @classmethod
    def from_data(cls, model: mujoco.MjModel, data: mujoco.MjData, camera: int | str) -> CameraPose:
        """The current world pose of a model camera (needs mj_forward or mj_kinematics first)."""
        cid = camera_id(model, camera)
        return cls.from_mujoco(data.cam_xpos[cid], data.cam_xmat[cid])

    @property
    def rotation(self) -> np.ndarray:
        """World-from-camera rotation, shape (3, 3)."""
        return self.world_from_camera[:3, :3]

    @property
    def position_m(self) -> np.ndarray:
        """Camera centre in the world, shape (3,)."""
        return self.world_from_camera[:3, 3]

    def mujoco_xmat(self) -> np.ndarray:
        """MuJoCo camera orientation (3, 3): columns are MuJoCo camera axes in the world."""
        return self.rotation @ CV_FROM_MJ

    def mujoco_quat(self) -> np.ndarray:
        """MuJoCo camera orientation as a unit quaternion (w, x, y, z), shape (4,)."""
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(self.mujoco_xmat()).ravel())
        return quat

    def camera_from_world(self) -> np.ndarray:
        """The inverse transform, shape (4, 4)."""
        inv = np.eye(4)
        inv[:3, :3] = self.rotation.T
        inv[:3, 3] = -self.rotation.T @ self.position_m
        return inv

    def to_world(self, points_cam_m: np.ndarray) -> np.ndarray:
        """Camera-frame points (N, 3) -> world (N, 3)."""
        return np.asarray(points_cam_m) @ self.rotation.T + self.position_m

    def to_camera(self, points_world_m: np.ndarray) -> np.ndarray:
        """World points (N, 3) -> camera frame (N, 3)."""
        return (np.asarray(points_world_m) - self.position_m) @ self.rotation


def add_camera(
    parent: mujoco.MjsBody, name: str, intrinsics: CameraIntrinsics, pose: CameraPose
) -> mujoco.MjsCamera:
    """Add a camera with exactly these intrinsics to `parent` (a body of an MjSpec).

    `pose` is parent-body-from-camera (world-from-camera for spec.worldbody). The intrinsics
    hold at the camera's own resolution; rendering it at another size samples the same frustum
    (`CameraIntrinsics.scaled`). Set offwidth/offheight with `render.configure_visual`.
    """
    cam = parent.add_camera(name=name, pos=pose.position_m.tolist(), quat=pose.mujoco_quat().tolist())
    w, h = intrinsics.width, intrinsics.height
    cam.resolution = np.array([w, h], np.int32)
    cam.sensor_size = np.array([w, h], np.float32) * NOMINAL_PIXEL_PITCH_M
    cam.focal_pixel = np.array([intrinsics.fx, intrinsics.fy], np.float32)
    # MuJoCo's principal point is the offset of the image centre from it (measured: a point
    # lands at OpenCV's u = fx*x/z + cx only with this sign).
    cam.principal_pixel = np.array([w / 2 - intrinsics.cx, h / 2 - intrinsics.cy], np.float32)
    return cam


def intrinsics_from_model(
    model: mujoco.MjModel, camera: int | str, width: int, height: int
) -> CameraIntrinsics:
    """The intrinsics MuJoCo renders `camera` with into a width x height image.

    Handles both camera forms: sensor_size/focal (any pinhole; the fixed frustum is stretched to
    the image) and fovy (square pixels, centred principal point).
    """
    cid = camera_id(model, camera)
    if model.cam_projection[cid] == mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC:
        raise ConfigError(f"camera {camera!r} is orthographic; depth perception needs a pinhole camera")
    sensor = [float(x) for x in model.cam_sensorsize[cid]]
    if sensor[1] > 0:
        f_x, f_y, p_x, p_y = (float(x) for x in model.cam_intrinsic[cid])
        return CameraIntrinsics(
            width=width,
            height=height,
            fx=f_x / sensor[0] * width,
            fy=f_y / sensor[1] * height,
            cx=width / 2 - p_x / sensor[0] * width,
            cy=height / 2 - p_y / sensor[1] * height,
        )
    return CameraIntrinsics.from_fovy(float(model.cam_fovy[cid]), width, height)
