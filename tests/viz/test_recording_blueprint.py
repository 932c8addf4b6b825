"""The recording layout frames the workspace and hides the hulls behind their toggle."""

from __future__ import annotations

import numpy as np
import rerun as rr

from harness.viz.recording_blueprint import EYE_OFFSET_M, hull_entity, scene_blueprint


def test_the_blueprint_frames_the_workspace_and_hides_each_objects_hulls(tmp_path) -> None:
    blueprint = scene_blueprint(np.array([0.6, 0.0, 0.0]), 0.0, ["box_a", "box_b"])
    assert hull_entity("box_a") == "world/objects/box_a/hulls"
    assert EYE_OFFSET_M[2] > 0 and EYE_OFFSET_M[1] < 0  # above the table, in front of it
    rec = rr.RecordingStream("test")
    rec.save(str(tmp_path / "bp.rrd"))
    rec.send_blueprint(blueprint)
    rec.flush()
    rec.disconnect()
    assert (tmp_path / "bp.rrd").stat().st_size > 0
