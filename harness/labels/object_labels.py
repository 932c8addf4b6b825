"""Dense analytic grasp labels of one object, as GraspNet-1Billion annotates (method-facts 3.1, 5.1).

Candidates: `n_points` surface points (farthest-point sampled from the asset's surface samples) x
the 300 approach views x 12 in-plane angles x 4 depths (0.01 to 0.04 m); the grasp point t is the
surface point. Each candidate is judged on the true mesh through its signed-distance grid:

1. Closing: the jaws close from the 2F-85's full stroke along the closing axis on the line through
   t + (d - h/2) a (the contact line of method-facts 1.2) until they meet the surface; the two
   first hits are the contacts (`harness.labels.jaws`: sphere tracing on the grid with steps of at
   least `line_step_m`, 2 mm, about the grid's own step, so a wall thinner than that along the
   line can be missed; refined on the trilinear field). No hit, or the object already between the
   jaws at full stroke (wider than the stroke), is no grasp; so is a contact pair that is not
   centred on t within the width margin (a jaw would sit inside the object).
2. Force closure: the antipodal test with friction mu (the angle between each contact's inward
   normal, the SDF gradient, and the line between the contacts is at most arctan mu); the label is
   the smallest mu of `mu_grid` that passes, 0 if none does.
3. The gripper against the object itself: the finger and palm boxes of the single `GripperSpec`,
   at the contacts' width plus `width_margin_m`, must not enter the object by more than
   `collision_tolerance_m`; a colliding candidate is labelled 0. Each box is probed on its
   mid-plane with balls of the box's half thickness (the palm: its front 2 cm), so the probe
   stays inside the box and the threshold is a distance, not a guess.

Everything is vectorised over the candidates of a chunk of points (no per-grasp Python loop).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from harness.assets.sdf import SdfGrid
from harness.errors import ConfigError
from harness.labels.jaws import SdfField, close_jaws
from harness.labels.probes import enters_field, gripper_probes
from harness.labels.views import GRASPNET_DEPTHS_M, fibonacci_views, grasp_rotations, label_angles
from policies.cloud import farthest_point_indices
from policies.gripper import ROBOTIQ_2F85, GripperSpec

MU_GRID = tuple(round(0.1 * k, 1) for k in range(1, 11))
# Labels store mu as tenths in a uint8 (0 = no valid grasp).
MU_SCALE = 10
# GraspNet's u_max: a label's score is ln(U_MAX / mu), so mu = 0.1 scores ln 10 and mu = 1.0 scores 0.
U_MAX = 1.0


def label_scores(mu_tenths: np.ndarray) -> np.ndarray:
    """ln(U_MAX / mu) of tenths-of-mu labels (any shape), 0 where there is no grasp (label 0)."""
    return np.where(mu_tenths > 0, np.log(U_MAX * MU_SCALE / np.maximum(mu_tenths, 1)), 0.0)


@dataclass(frozen=True)
class LabelConfig:
    """How dense the labels are and how candidates are judged (module docstring)."""

    n_points: int = 256
    n_views: int = 300
    n_angles: int = 12
    depths_m: tuple[float, ...] = GRASPNET_DEPTHS_M
    mu_grid: tuple[float, ...] = MU_GRID
    line_step_m: float = 0.002
    width_margin_m: float = 0.01
    collision_tolerance_m: float = 0.001
    points_per_chunk: int = 4

    def __post_init__(self) -> None:
        if min(self.n_points, self.n_views, self.n_angles, self.points_per_chunk) < 1:
            raise ConfigError("n_points, n_views, n_angles and points_per_chunk must be >= 1")
        if not self.depths_m or min(self.depths_m) < 0 or self.line_step_m <= 0:
            raise ConfigError("depths_m must be non-negative and line_step_m positive")

    def key_json(self) -> dict[str, Any]:
        """What decides the labels (the chunking does not)."""
        out = dataclasses.asdict(self)
        out.pop("points_per_chunk")
        return out


@dataclass(frozen=True)
class ObjectLabels:
    """Labels of one object in its own frame.

    Attributes:
        points_m: (P, 3) float32 grasp points on the surface.
        mu: (P, V, A, D) uint8, the smallest force-closure mu times 10 (0: no valid grasp).
        width_m: (P, V, A, D) float16 jaw opening (contacts' distance plus the margin, never above the
            stroke; 0 if none).
        views: (V, 3) the view vectors (approach = -view); angles_rad (A,); depths_m (D,).
    """

    points_m: np.ndarray
    mu: np.ndarray
    width_m: np.ndarray
    views: np.ndarray
    angles_rad: np.ndarray
    depths_m: np.ndarray

    def counts_per_mu(self) -> dict[float, int]:
        """Candidates per label value (0.0: invalid), in mu order."""
        values, counts = np.unique(self.mu, return_counts=True)
        return {float(v) / MU_SCALE: int(c) for v, c in zip(values, counts, strict=True)}

    def rotations(self) -> np.ndarray:
        """(V, A, 3, 3) grasp rotations of the label grid."""
        return grasp_rotations(-self.views, self.angles_rad)


def judge_grasps(
    field: SdfField,
    translations: np.ndarray,
    rotations: np.ndarray,
    depths_m: np.ndarray,
    config: LabelConfig,
    spec: GripperSpec = ROBOTIQ_2F85,
) -> tuple[np.ndarray, np.ndarray]:
    """Label N grasps (t (N, 3), R (N, 3, 3), d (N,)) on one object: (mu (N,) float, jaw width (N,)).

    mu is the smallest value of `config.mu_grid` at which the grasp is force-closed and free of the
    object, 0.0 if none (module docstring); the width is the contacts' distance plus the margin,
    capped at the stroke (0.0 where mu is 0).
    """
    n = len(translations)
    approach, close = rotations[:, :, 0], rotations[:, :, 1]
    stroke = spec.max_width_m
    q = translations + (depths_m - spec.contact_h_m / 2.0)[:, None] * approach  # (N, 3)
    # The fit test below, as close_jaws's early drop: centred within the margin, or at full stroke.
    window = config.width_margin_m + 2.0 * config.collision_tolerance_m
    centring = (window, stroke - config.width_margin_m)
    closed, s_right, s_left = close_jaws(field, q, close, np.full(n, stroke), config.line_step_m, centring)
    label = np.zeros(n)
    width = np.zeros(n)
    hits = np.nonzero(closed)[0]
    if len(hits) == 0:
        return label, width
    qh, c = q[hits], close[hits]
    s_right, s_left = s_right[hits], s_left[hits]
    distance = s_right - s_left
    jaw = np.minimum(distance + config.width_margin_m, stroke)
    # The jaws sit at +-jaw/2 about t: a contact beyond a jaw's inner face puts that finger inside
    # the object on the contact line itself, a sure collision, so such candidates stop here.
    fits = (distance <= stroke) & (np.maximum(s_right, -s_left) <= jaw / 2.0 + config.collision_tolerance_m)
    f_i = np.nonzero(fits)[0]
    cf = c[f_i]
    cos_r = np.einsum("ij,ij->i", field.normal(qh[f_i] + s_right[f_i, None] * cf), cf)  # inward . (-c)
    cos_l = -np.einsum("ij,ij->i", field.normal(qh[f_i] + s_left[f_i, None] * cf), cf)  # inward . (+c)
    worst = np.minimum(cos_r, cos_l)
    need = np.tan(np.arccos(np.clip(worst, -1.0, 1.0)))
    grid = np.asarray(config.mu_grid)
    ok = (worst > 0.0) & (need <= grid[-1] + 1e-9)
    mu = np.where(ok, grid[np.minimum(np.searchsorted(grid, need - 1e-9), len(grid) - 1)], 0.0)
    good = np.nonzero(ok)[0]
    if len(good):
        g = hits[f_i[good]]
        probes = gripper_probes(spec, translations[g], rotations[g], jaw[f_i[good]], depths_m[g])
        hit = enters_field(field, probes, config.collision_tolerance_m)
        mu[good[hit]] = 0.0
    label[hits[f_i]] = mu
    width[hits[f_i]] = np.where(mu > 0, jaw[f_i], 0.0)
    return label, width


def _chunk(
    field: SdfField,
    spec: GripperSpec,
    config: LabelConfig,
    points: np.ndarray,
    rotations: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(mu, width) labels, each (Pc, V, A, D), of a chunk of grasp points (Pc, 3)."""
    depths = np.asarray(config.depths_m, np.float64)
    pc, (v, a), d = len(points), rotations.shape[:2], len(depths)
    shape = (pc, v, a, d)
    p_i, v_i, a_i, d_i = (x.ravel() for x in np.indices(shape))
    label, width = judge_grasps(field, points[p_i], rotations[v_i, a_i], depths[d_i], config, spec)
    mu = np.rint(label * MU_SCALE).astype(np.uint8).reshape(shape)
    # float16 rounds the stroke itself up; keep every stored width a valid Grasp width.
    half = width.astype(np.float16)
    top = np.float16(spec.max_width_m)
    if float(top) > spec.max_width_m:
        top = np.nextafter(top, np.float16(0.0))
    return mu, np.minimum(half, top).reshape(shape)


def build_object_labels(
    sdf: SdfGrid,
    surface_points: np.ndarray,
    config: LabelConfig | None = None,
    spec: GripperSpec = ROBOTIQ_2F85,
) -> ObjectLabels:
    """Labels of an object from its SDF grid and surface samples (N, 3), object frame."""
    cfg = config or LabelConfig()
    field = SdfField(sdf)
    surface = np.asarray(surface_points, np.float64)
    points = surface[farthest_point_indices(surface, min(cfg.n_points, len(surface)))]
    views = fibonacci_views(cfg.n_views)
    angles = label_angles(cfg.n_angles)
    rotations = grasp_rotations(-views, angles)
    mus, widths = [], []
    for start in range(0, len(points), cfg.points_per_chunk):
        mu, width = _chunk(field, spec, cfg, points[start : start + cfg.points_per_chunk], rotations)
        mus.append(mu)
        widths.append(width)
    return ObjectLabels(
        points_m=points.astype(np.float32),
        mu=np.concatenate(mus),
        width_m=np.concatenate(widths),
        views=views,
        angles_rad=angles,
        depths_m=np.asarray(cfg.depths_m, np.float64),
    )
