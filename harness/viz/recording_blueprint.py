"""The layout every recording opens with: the grasp framed in 3D, what the camera saw, and the outcome.

Without a blueprint the viewer fits its 3D view to everything logged, so the camera frustum and
the floor beyond the table fill the screen and the object is a few pixels in a corner. This one
looks at the workspace from the side and above (the arm's side), leaves the camera's image plane
out of the 3D view (it has its own panels), hides the collision hulls behind their toggle (the
eye icon of `world/objects/NAME/hulls`), and puts the simulation clock in the time panel, where
the grasp phases (`phases`) show as events.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import rerun.blueprint as rrb

# Where the 3D view's eye sits relative to the workspace centre (metres): beside the arm's reach,
# in front of the table and above it, so the gripper meets the object in the middle of the view.
EYE_OFFSET_M = (0.45, -0.65, 0.45)
# The point it looks at, above the table top (objects are 3 to 25 cm tall).
LOOK_HEIGHT_M = 0.06
TIMELINE = "sim_time"


def hull_entity(instance: str) -> str:
    return f"world/objects/{instance}/hulls"


def scene_blueprint(
    workspace_centre_m: np.ndarray, table_top_z_m: float, instances: Iterable[str]
) -> rrb.Blueprint:
    """The blueprint of one scene's recording, framed on its workspace (world metres)."""
    centre = np.asarray(workspace_centre_m, np.float64)
    target = np.array([centre[0], centre[1], table_top_z_m + LOOK_HEIGHT_M])
    eye = target + np.asarray(EYE_OFFSET_M)
    view = rrb.Spatial3DView(
        name="grasp",
        origin="world",
        contents=["+ world/**", "- world/camera/image/**"],
        eye_controls=rrb.EyeControls3D(position=eye, look_target=target, eye_up=[0.0, 0.0, 1.0]),
        overrides={hull_entity(i): rrb.EntityBehavior(visible=False) for i in instances},
    )
    side = rrb.Vertical(
        rrb.Spatial2DView(name="depth", origin="world/camera/image", contents="$origin/depth"),
        rrb.Spatial2DView(name="rgb", origin="world/camera/image", contents="$origin/rgb"),
        rrb.TextLogView(name="outcome", origin="log"),
        row_shares=[1, 1, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(view, side, column_shares=[3, 1]),
        rrb.TimePanel(timeline=TIMELINE, state="expanded"),
        collapse_panels=True,
    )
