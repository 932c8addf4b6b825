"""Object masks from the cloud alone, for C-SJO without the simulator's ground truth.

The paper's "predicted mask" comes from a learned 3-D segmentation (SAM3D). Here it is the
classical baseline: the points above the table, on a voxel grid, split into connected components
(26-neighbourhood), each component of at least `min_points` points an object. Objects that touch
merge into one, as they would for any purely geometric segmentation; the GT mask
(`cloud_instance` from the harness) has no such failure, which is what the paper's GT-vs-predicted
comparison measures.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from policies.cloud import TABLE_CLEARANCE_M

# Voxel edge of the connectivity grid: twice the 5 mm cloud spacing, so a surface stays connected.
SEGMENT_VOXEL_M = 0.01
MIN_SEGMENT_POINTS = 30


def segment_objects(
    points: np.ndarray,
    table_top_z: float,
    voxel_m: float = SEGMENT_VOXEL_M,
    min_points: int = MIN_SEGMENT_POINTS,
    clearance_m: float = TABLE_CLEARANCE_M,
) -> np.ndarray:
    """(N,) int32 object index of each point (N, 3), -1 for the table, noise and tiny components;
    objects are numbered by their first point in the grid's raster order."""
    out = np.full(len(points), -1, np.int32)
    above = np.flatnonzero(points[:, 2] > table_top_z + clearance_m)
    if len(above) == 0:
        return out
    cells = np.floor((points[above] - points[above].min(axis=0)) / voxel_m).astype(np.int64)
    grid = np.zeros(cells.max(axis=0) + 1, dtype=bool)
    grid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    labelled: tuple[np.ndarray, int] = ndimage.label(grid, structure=np.ones((3, 3, 3), dtype=bool))  # type: ignore[assignment]
    labels = np.asarray(labelled[0], np.int64)
    component: np.ndarray = labels[cells[:, 0], cells[:, 1], cells[:, 2]] - 1
    sizes = np.bincount(component)
    kept = np.flatnonzero(sizes >= min_points)
    renumber = np.full(len(sizes), -1, np.int32)
    renumber[kept] = np.arange(len(kept), dtype=np.int32)
    out[above] = renumber[component.astype(np.int64)]
    return out
