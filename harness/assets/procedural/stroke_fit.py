"""Whether a Robotiq 2F-85 can pinch an object as it rests on the table: the rule `realworld` draws by.

The paper's real objects are ones its 2F-85 can pick: every one of the 13 Dex-Net and 7 YCB meshes
passes this rule (tests/assets/procedural/test_stroke_fit.py checks them where ../shared/objects is
present). The procedural families draw some objects no 2F-85 can hold as they lie (a 95 mm ball, a
can wider than the stroke standing on its lid, a box lying on its largest face), so `realworld`
takes only objects that pass; `train`, `similar` and `novel` keep every draw. The rule uses the
mesh and the gripper only, never a policy's results.

A pinch is a pair of surface points (`SURFACE_SAMPLES`, seeded) at most `PINCH_MAX_WIDTH_M` apart
whose outward normals both lie within arctan(PINCH_MU) of the line between them (antipodal at
GraspNet's "good grasp" friction). A resting pose fits if at least `PINCH_MIN_PAIRS` pinches close
within `PINCH_MAX_TILT_DEG` of horizontal (a grasp from above) with both points at least
`PINCH_MIN_HEIGHT_M` above the table. An object fits if at least half of its `POSES_CHECKED` most
probable distinct resting poses (trimesh's quasi-static analysis, as harness.assets.stable_poses
proposes them) fit. Not checked: whether the fingers collide with the rest of the object on the way
down, which the labels and the simulator judge.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import KDTree

from harness.assets.sdf import sample_surface
from harness.assets.stable_poses import POSE_SEPARATION_DEG, analytic_poses
from harness.atomic_file import write_text_atomic
from policies.cloud import TABLE_CLEARANCE_M
from policies.grasp import MAX_GRASP_WIDTH_M

#: Each pad opens at least this much wider than the pinch it closes on.
PINCH_CLEARANCE_M = 0.005
PINCH_MAX_WIDTH_M = MAX_GRASP_WIDTH_M - 2 * PINCH_CLEARANCE_M
#: GraspNet counts grasps with friction coefficient at most 0.4 as good (method-facts 5.1).
PINCH_MU = 0.4
PINCH_MAX_TILT_DEG = 30.0
#: Points the cloud calls table (policies.cloud) cannot be seen, so cannot be pinched.
PINCH_MIN_HEIGHT_M = TABLE_CLEARANCE_M
#: Fewer pinches than this in a pose are sampling noise at the rule's limits, not a grasp.
PINCH_MIN_PAIRS = 10
SURFACE_SAMPLES = 1000
SAMPLE_SEED = 0
#: The isolated protocol rests each object in its first ISOLATED_POSES_PER_OBJECT (3) poses.
POSES_CHECKED = 3
#: Bump when the rule changes what it decides: part of every memo's key.
RULE_VERSION = "1"
#: Memo files are read by everyone who shares the asset cache.
MEMO_FILE_MODE = 0o644


@dataclass(frozen=True)
class StrokeFit:
    """The rule's verdict on one object: pinches per checked pose, most probable pose first."""

    pinches_per_pose: tuple[int, ...]

    @property
    def poses_fit(self) -> int:
        return sum(n >= PINCH_MIN_PAIRS for n in self.pinches_per_pose)

    @property
    def fits(self) -> bool:
        """At least half of the checked poses (rounded up) hold a pinch."""
        checked = len(self.pinches_per_pose)
        return checked > 0 and self.poses_fit >= math.ceil(checked / 2)


def _antipodal_pairs(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface points (N, 3) and the index pairs (M,), (M,) of every pinch among them."""
    points, normals = sample_surface(mesh, SURFACE_SAMPLES, seed=SAMPLE_SEED)
    pairs = KDTree(points).query_pairs(PINCH_MAX_WIDTH_M, output_type="ndarray")
    first, second = pairs[:, 0], pairs[:, 1]
    line = points[second] - points[first]
    line /= np.maximum(np.linalg.norm(line, axis=1), 1e-12)[:, None]
    cos_cone = math.cos(math.atan(PINCH_MU))
    out_first = -(normals[first] * line).sum(axis=1)
    out_second = (normals[second] * line).sum(axis=1)
    keep = (out_first >= cos_cone) & (out_second >= cos_cone)
    return points, first[keep], second[keep]


def _resting_rotations(mesh: trimesh.Trimesh) -> list[np.ndarray]:
    """The POSES_CHECKED most probable distinct resting rotations (3, 3), object -> world."""
    rotations: list[np.ndarray] = []
    downs: list[np.ndarray] = []
    cos_sep = math.cos(math.radians(POSE_SEPARATION_DEG))
    for rotation, _ in analytic_poses(mesh, np.asarray(mesh.center_mass, dtype=np.float64)):
        down = rotation.T @ np.array([0.0, 0.0, -1.0])
        if all(float(down @ d) < cos_sep for d in downs):
            rotations.append(rotation)
            downs.append(down)
        if len(rotations) == POSES_CHECKED:
            break
    return rotations


def stroke_fit(mesh: trimesh.Trimesh) -> StrokeFit:
    """The rule's verdict on a watertight mesh in metres (any frame); deterministic."""
    points, first, second = _antipodal_pairs(mesh)
    sin_tilt = math.sin(math.radians(PINCH_MAX_TILT_DEG))
    counts = []
    for rotation in _resting_rotations(mesh):
        posed = points @ rotation.T
        height = posed[:, 2] - posed[:, 2].min()
        line = posed[second] - posed[first]
        tilt = np.abs(line[:, 2]) / np.maximum(np.linalg.norm(line, axis=1), 1e-12)
        ok = (
            (tilt <= sin_tilt)
            & (height[first] >= PINCH_MIN_HEIGHT_M)
            & (height[second] >= PINCH_MIN_HEIGHT_M)
        )
        counts.append(int(ok.sum()))
    return StrokeFit(tuple(counts))


def memo_key(geometry: dict[str, object]) -> str:
    """Digest of what decides an object's mesh (family, its source version, parameters), the rule
    version and trimesh's version (which samples the points): a verdict is reused only for the same
    geometry judged the same way, whatever the object is named or which set it is in."""
    payload = {"geometry": geometry, "rule": RULE_VERSION, "trimesh": trimesh.__version__}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:32]


def selection_version() -> str:
    """What a set drawn by this rule records: the rule and the trimesh that sampled the points."""
    return f"stroke_fit/{RULE_VERSION} (trimesh {trimesh.__version__})"


def load_memo(folder: Path, key: str) -> StrokeFit | None:
    """A verdict stored by `store_memo`, or None if absent or unreadable (then it is recomputed)."""
    path = folder / f"{key}.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return StrokeFit(tuple(int(n) for n in data["pinches_per_pose"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def store_memo(folder: Path, key: str, fit: StrokeFit) -> None:
    """Write a verdict atomically (a concurrent reader sees the whole file or none), readable by
    everyone sharing the cache; a write that fails is skipped (the memo is only a shortcut)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        write_text_atomic(folder / f"{key}.json", json.dumps(asdict(fit)), MEMO_FILE_MODE)
    except OSError:
        return
