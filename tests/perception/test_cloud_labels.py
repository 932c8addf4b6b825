"""Cloud points take the instance their views' segmentation shows, by vote, or -1."""

from __future__ import annotations

import numpy as np

from harness.perception.camera import CameraIntrinsics, CameraPose
from harness.perception.cloud_labels import LabelledView, cloud_instances

INTRINSICS = CameraIntrinsics(width=64, height=48, fx=60.0, fy=60.0, cx=32.0, cy=24.0)
# Looking straight down from 1 m: camera z is world -z, so depth = 1 - world z.
POSE = CameraPose.look_at((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0))
POINTS = np.array([[0.0, 0.0, 0.0], [0.1, 0.05, 0.0], [0.0, 0.0, 0.5]])


def _view(segmentation_id: int) -> LabelledView:
    depth = np.ones((INTRINSICS.height, INTRINSICS.width))
    return LabelledView(POSE, depth, np.full(depth.shape, segmentation_id, np.int32))


def test_points_the_view_sees_take_its_instance() -> None:
    out = cloud_instances(POINTS, [_view(3)], INTRINSICS)
    # The third point floats 0.5 m above the surface the view saw there: not seen.
    assert out.tolist() == [3, 3, -1] and out.dtype == np.int32


def test_views_that_show_no_instance_label_nothing() -> None:
    """A view of only table and robot (every pixel -1) is not an error: every point is -1."""
    assert cloud_instances(POINTS, [_view(-1), _view(-1)], INTRINSICS).tolist() == [-1, -1, -1]
    assert cloud_instances(POINTS, [], INTRINSICS).tolist() == [-1, -1, -1]
    assert cloud_instances(np.zeros((0, 3)), [_view(2)], INTRINSICS).shape == (0,)
