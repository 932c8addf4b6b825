"""DepthCamera: metric depth, edges where the intrinsics put them, instance labels, buffer checks."""

from __future__ import annotations

import math
import multiprocessing

import mujoco
import numpy as np
import pytest

from harness.errors import ConfigError
from harness.perception.camera import INVALID_DEPTH_M, CameraIntrinsics, CameraPose, add_camera
from harness.perception.render import DepthCamera, clip_planes_m, configure_visual, instance_lookup

DEPTH_TOL_M = 1e-3
BOX_HALF_M = 0.1
BOX_TOP_M = 0.1
# Off-centre intrinsics so that a wrong principal-point sign or a half-pixel slip moves edges.
SKEWED = CameraIntrinsics(width=320, height=240, fx=300.0, fy=310.0, cx=150.3, cy=125.6)


def _scene(intr: CameraIntrinsics, *, floor: bool = True) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    configure_visual(spec, near_m=0.1, far_m=3.0, width=intr.width, height=intr.height)
    if floor:
        spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.1])
    add_camera(spec.worldbody, "top", intr, CameraPose.look_at((0, 0, 1.0), (0, 0, 0)))
    return spec


def _compile(spec: mujoco.MjSpec) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def test_configure_visual_pins_clip_planes() -> None:
    spec = _scene(CameraIntrinsics())
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[5, 5, 5], pos=[20, 0, 0])  # big extent
    model, _ = _compile(spec)
    assert clip_planes_m(model) == pytest.approx((0.1, 3.0))
    with pytest.raises(ConfigError, match="near"):
        configure_visual(mujoco.MjSpec(), near_m=2.0, far_m=1.0)


def test_small_offscreen_buffer_is_named() -> None:
    spec = mujoco.MjSpec()
    spec.worldbody.add_camera(name="c")
    with pytest.raises(ConfigError, match="configure_visual"):
        DepthCamera(spec.compile(), 1280, 720)


@pytest.mark.render
def test_plane_one_metre_away_reads_one_metre(gl: None) -> None:
    model, data = _compile(_scene(CameraIntrinsics()))
    with DepthCamera(model) as cam:
        depth = cam.render_depth(data, "top")
    assert depth.shape == (480, 640) and depth.dtype == np.float32
    np.testing.assert_allclose(depth, 1.0, atol=DEPTH_TOL_M)


@pytest.mark.render
def test_background_is_invalid(gl: None) -> None:
    spec = _scene(SKEWED, floor=False)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0])
    spec.worldbody.add_site(name="marker", pos=[0.2, 0, 0.2], size=[0.05, 0, 0])  # hidden by default
    model, data = _compile(spec)
    with DepthCamera(model, SKEWED.width, SKEWED.height) as cam:
        depth = cam.render_depth(data, "top")
    hit = depth != INVALID_DEPTH_M
    assert 0 < hit.sum() < 0.2 * hit.size
    assert depth[hit].min() == pytest.approx(0.95, abs=DEPTH_TOL_M)  # sphere top; no site at 0.8 m
    assert not np.isnan(depth).any()


@pytest.mark.render
@pytest.mark.parametrize("intr", [CameraIntrinsics(), SKEWED], ids=["d435", "skewed"])
def test_box_edges_project_where_intrinsics_say(gl: None, intr: CameraIntrinsics) -> None:
    spec = _scene(intr)
    spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[BOX_HALF_M, BOX_HALF_M, BOX_TOP_M / 2],
        pos=[0, 0, BOX_TOP_M / 2],
    )
    model, data = _compile(spec)
    with DepthCamera(model, intr.width, intr.height) as cam:
        depth = cam.render_depth(data, "top")
    top_z = 1.0 - BOX_TOP_M
    # Opposite corners of the box top in the camera frame (the box is centred under the camera).
    corners = np.array([[-BOX_HALF_M, -BOX_HALF_M, top_z], [BOX_HALF_M, BOX_HALF_M, top_z]])
    (u0, v0), (u1, v1) = intr.project(corners)
    # A pixel shows the box top exactly when its centre (index + 0.5) falls inside the projection.
    cols = np.arange(intr.width) + 0.5
    rows = np.arange(intr.height) + 0.5
    expect = ((cols > u0) & (cols < u1))[None, :] & ((rows > v0) & (rows < v1))[:, None]
    on_top = np.abs(depth - top_z) < DEPTH_TOL_M
    assert min(abs(x % 1.0 - 0.5) for x in (u0, u1, v0, v1)) > 0.05, "edge too close to a pixel centre"
    assert expect.sum() > 0.05 * expect.size
    np.testing.assert_array_equal(on_top, expect)


@pytest.mark.render
def test_segmentation_labels_instances(gl: None) -> None:
    spec = _scene(SKEWED)
    box = spec.worldbody.add_body(name="box", pos=[-0.12, 0, 0.05])
    box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.04, 0.04, 0.05])
    lid = box.add_body(name="lid", pos=[0, 0, 0.06])  # child body: inherits the box's label
    lid.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.03, 0.01])
    ball = spec.worldbody.add_body(name="ball", pos=[0.12, 0.05, 0.04])
    ball.add_freejoint()
    ball.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.04, 0, 0])
    model, data = _compile(spec)
    lookup = instance_lookup(model, {"box": 7, "ball": 2})
    with DepthCamera(model, SKEWED.width, SKEWED.height) as cam:
        frame = cam.capture(data, "top", lookup=lookup, rgb=True)
    assert frame.instances is not None and frame.rgb is not None
    assert frame.rgb.shape == (SKEWED.height, SKEWED.width, 3) and frame.rgb.dtype == np.uint8

    def label_at(point_w: tuple[float, float, float]) -> int:
        (u, v), = SKEWED.project(frame.pose.to_camera(np.array([point_w])))  # fmt: skip
        assert frame.instances is not None
        return int(frame.instances[math.floor(v), math.floor(u)])

    assert label_at((-0.12, 0.0, 0.17)) == 7  # lid top
    assert label_at((-0.15, -0.03, 0.10)) == 7  # box top, beside the lid
    assert label_at((0.12, 0.05, 0.08)) == 2
    assert label_at((0.0, -0.1, 0.0)) == -1  # floor belongs to no instance
    assert set(np.unique(frame.instances)) == {-1, 2, 7}
    with pytest.raises(ConfigError, match="mug"):
        instance_lookup(model, {"mug": 0})


@pytest.mark.render
def test_pose_override_matches_a_camera_placed_there(gl: None) -> None:
    pose = CameraPose.look_at((0.3, -0.2, 0.5), (0.0, 0.0, 0.05))
    spec = _scene(SKEWED)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.03, 0.05], pos=[0, 0, 0.05])
    add_camera(spec.worldbody, "placed", SKEWED, pose)
    model, data = _compile(spec)
    with DepthCamera(model, SKEWED.width, SKEWED.height) as cam:
        moved = cam.render_depth(data, "top", pose)
        placed = cam.render_depth(data, "placed")
        np.testing.assert_allclose(moved, placed, atol=1e-5)
        assert not np.allclose(cam.render_depth(data, "top"), moved)  # the model camera is untouched
    with pytest.raises(RuntimeError, match="closed"):
        cam.render_depth(data, "top")


@pytest.mark.render
def test_lower_resolution_scales_intrinsics(gl: None) -> None:
    model, data = _compile(_scene(CameraIntrinsics()))
    with DepthCamera(model, 320, 240) as cam:
        k = cam.intrinsics("top")
        assert (k.fx, k.cx, k.cy) == pytest.approx((307.5, 160.0, 120.0), abs=1e-3)
        np.testing.assert_allclose(cam.render_depth(data, "top"), 1.0, atol=DEPTH_TOL_M)


def _render_in_child(cam: DepthCamera, data: mujoco.MjData, errors: multiprocessing.Queue[str]) -> None:
    try:
        cam.render_depth(data, "top")
        errors.put("rendered with the parent's GL context")
    except RuntimeError as exc:
        errors.put(str(exc))


@pytest.mark.render
def test_forked_child_refuses_the_parents_context(gl: None) -> None:
    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("fork start method unavailable on this platform")
    model, data = _compile(_scene(SKEWED))
    with DepthCamera(model, SKEWED.width, SKEWED.height) as cam:
        cam.render_depth(data, "top")  # the context now exists in this process
        ctx = multiprocessing.get_context("fork")
        errors: multiprocessing.Queue[str] = ctx.Queue()
        child = ctx.Process(target=_render_in_child, args=(cam, data, errors))
        child.start()
        message = errors.get(timeout=30)
        child.join(timeout=30)
    assert "inside each worker process" in message


@pytest.mark.render
def test_rgb_shadow_switch_does_not_stick(gl: None) -> None:
    spec = _scene(SKEWED)
    spec.worldbody.add_light(pos=[0.3, 0, 2.0], dir=[-0.15, 0, -1], castshadow=True)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.05], pos=[0, 0, 0.15])
    model, data = _compile(spec)
    with DepthCamera(model, SKEWED.width, SKEWED.height) as cam:
        plain = cam.render_rgb(data, "top")
        shadowed = cam.render_rgb(data, "top", shadows=True)
        again = cam.render_rgb(data, "top")
    np.testing.assert_array_equal(plain, again)
    assert np.abs(plain.astype(int) - shadowed.astype(int)).max() > 20
