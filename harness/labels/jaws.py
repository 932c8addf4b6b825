"""Closing two parallel jaws on an object's signed-distance grid: where they first touch it.

The jaws start at s = +-opening/2 on the line q + s c (c the closing axis) and move towards each
other; each stops at the first point of the line inside the object. A line is walked by sphere
tracing on the nearest-node field: a step is the node's distance less the node lookup's worst
error (half a cell diagonal), but never shorter than `min_step_m`, so free space costs a few
lookups instead of a dense raster and a wall thinner than `min_step_m` along the line can be
missed, as a raster of that pitch would miss it. The crossing is then refined on the trilinear
field inside the last outside-inside bracket.
"""

from __future__ import annotations

import math

import numpy as np

from harness.assets.sdf import SdfGrid

# Bisections of a crossing's bracket (about 3 mm) before the final linear interpolation.
REFINE_ITERATIONS = 3
# Where a grazing line's widened bracket holds no sign change: scan this far around it, this fine.
GRAZING_SCAN_M = 0.004
GRAZING_SCAN_STEP_M = 0.00025
# The nearest node is at most half a cell diagonal away: the field there can differ by that much.
_NEAREST_ERROR_CELLS = 0.5 * math.sqrt(3.0)


class SdfField:
    """Nearest and trilinear lookups of an SDF grid, and its gradient (points (..., 3))."""

    def __init__(self, sdf: SdfGrid) -> None:
        self.grid = sdf
        self.values = np.ascontiguousarray(sdf.values, np.float32)
        self.flat = self.values.reshape(-1)
        self.step = float(sdf.step_m)
        self.shape = np.array(self.values.shape)
        self._origin32 = np.asarray(sdf.origin_m, np.float32)
        self._top = (self.shape - 1).astype(np.int32)
        self._strides = np.array([self.shape[1] * self.shape[2], self.shape[2], 1], np.int32)
        v = self.values
        # Clamped lookups never fall below the grid's border values.
        self.border_min = float(min(v[[0, -1]].min(), v[:, [0, -1]].min(), v[:, :, [0, -1]].min()))

    def to_index(self, points: np.ndarray) -> np.ndarray:
        """Points (..., 3) in float32 grid-index units (node i at i)."""
        return (np.asarray(points, np.float32) - self._origin32) * np.float32(1.0 / self.step)

    def nearest_index(self, index: np.ndarray) -> np.ndarray:
        """Values (...,) at the nearest node of points given in grid-index units (`to_index`)."""
        idx = np.rint(index).astype(np.int32)
        np.clip(idx, 0, self._top, out=idx)
        return self.flat[idx[..., 0] * self._strides[0] + idx[..., 1] * self._strides[1] + idx[..., 2]]

    def nearest(self, points: np.ndarray) -> np.ndarray:
        """Values (...,) at the nearest grid node (float32 arithmetic: the closing's cost centre)."""
        return self.nearest_index(self.to_index(points))

    def trilinear(self, points: np.ndarray) -> np.ndarray:
        """`SdfGrid.query` over points of any leading shape (..., 3)."""
        flat = np.asarray(points, np.float64).reshape(-1, 3)
        return self.grid.query(flat).reshape(np.shape(points)[:-1])

    def beyond_grid(self, points: np.ndarray, values: np.ndarray) -> np.ndarray:
        """`values` (...,) looked up at `points` (..., 3), corrected where a point lies outside the grid.

        Lookups clamp to the grid's border, whose distance understates a far point's. The object
        lies inside the grid and the projection onto a box is non-expansive, so a point e beyond
        the grid is at least sqrt(v^2 + e^2) from the object, v the value at its projection: that
        lower bound replaces the clamped value (the same for the nearest and trilinear lookups).
        """
        lo = np.asarray(self.grid.origin_m, np.float64)
        hi = lo + self.step * (self.shape - 1)
        p = np.asarray(points, np.float64)
        e2 = np.sum((p - np.clip(p, lo, hi)) ** 2, axis=-1)
        return np.where(e2 > 0.0, np.sqrt(np.square(values, dtype=np.float64) + e2), values)

    def normal(self, points: np.ndarray) -> np.ndarray:
        """Outward unit normals: the normalised central-difference gradient of the trilinear field
        (on a sphere twice as accurate as the interpolant's own per-cell gradient)."""
        h = 0.5 * self.step
        grad = np.stack(
            [self.trilinear(points + h * e) - self.trilinear(points - h * e) for e in np.eye(3)],
            axis=-1,
        )
        return grad / np.maximum(np.linalg.norm(grad, axis=-1, keepdims=True), 1e-12)


def trace_first_hit(
    field: SdfField,
    origin: np.ndarray,
    axis: np.ndarray,
    start: np.ndarray,
    stop: np.ndarray,
    min_step_m: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Walk N lines q + s c from s = start towards s = stop; (hit (N,) bool, s_in, s_out (N,)).

    `origin` q and `axis` c are (N, 3), `start` and `stop` (N,), every stop on the same side of
    its start. s_in is the first sample inside the object (nearest-node value <= 0), s_out the
    sample before it (equal to s_in when the start itself is inside); both are NaN where the walk
    passes `stop` without a hit.
    """
    n = len(origin)
    s_in = np.full(n, np.nan)
    s_out = np.full(n, np.nan)
    if n == 0:
        return np.zeros(0, dtype=bool), s_in, s_out
    # Walk in +s: a walk towards -s is the same walk on the mirrored line q + s (-c).
    sign = 1.0 if float(np.max(stop - start)) >= 0.0 else -1.0
    # Lines in grid-index units, walked with the lines still walking compacted every step.
    ids = np.arange(n)
    q = field.to_index(origin)
    c = np.asarray(axis, np.float32) * np.float32(sign / field.step)
    s = (sign * np.asarray(start)).astype(np.float32)
    end = (sign * np.asarray(stop)).astype(np.float32)
    prev = s.copy()
    slack = np.float32(_NEAREST_ERROR_CELLS * field.step)
    shortest = np.float32(min_step_m)
    for _ in range(math.ceil(float(np.max(end - s)) / min_step_m) + 2):
        if len(ids) == 0:
            break
        value = field.nearest_index(q + s[:, None] * c)
        inside = value <= 0.0
        s_in[ids[inside]], s_out[ids[inside]] = s[inside], prev[inside]
        after = s + np.maximum(value - slack, shortest)
        beyond = after > end
        # The stop itself is the walk's last sample: a line that steps past it looks there once.
        overshoot = beyond & (s < end)
        after[overshoot] = end[overshoot]
        keep = ~inside & (~beyond | overshoot)
        prev, s = s[keep], after[keep]
        ids, q, c, end = ids[keep], q[keep], c[keep], end[keep]
    return ~np.isnan(s_in), sign * s_in, sign * s_out


def refine_crossing(
    field: SdfField, origin: np.ndarray, axis: np.ndarray, s_out: np.ndarray, s_in: np.ndarray
) -> np.ndarray:
    """(N,) the surface crossing of the trilinear field near the walk's last samples.

    The nearest-node test can call a point inside up to half a cell diagonal (in value) before or
    after the interpolated surface, so the bracket is [s_out, s_in] widened by that much on both
    sides, narrowed by bisection and closed by linear interpolation. On a grazing line that error
    stretches along the line; where the widened bracket holds no sign change, a fine scan around
    it finds the first one (s_in itself if there is none).
    """
    outward = np.sign(s_out - s_in)
    widen = _NEAREST_ERROR_CELLS * field.step
    lo = s_out.astype(np.float64) + outward * widen
    hi = s_in.astype(np.float64) - outward * widen
    f_lo = field.trilinear(origin + lo[:, None] * axis)
    f_hi = field.trilinear(origin + hi[:, None] * axis)
    bracket = (f_lo > 0.0) & (f_hi <= 0.0)
    if not bracket.all():
        k = np.nonzero(~bracket)[0]
        # From outside in: s_out + scan margin down to s_in - scan margin, for each bad line.
        start, span = lo[k] + outward[k] * GRAZING_SCAN_M, np.abs(lo[k] - hi[k]) + 2 * GRAZING_SCAN_M
        steps = np.arange(0.0, float(span.max()) + 1e-12, GRAZING_SCAN_STEP_M)
        s = start[:, None] - outward[k, None] * np.minimum(steps[None, :], span[:, None])
        f = field.trilinear(origin[k, None, :] + s[..., None] * axis[k, None, :])
        crossing = (f[:, :-1] > 0.0) & (f[:, 1:] <= 0.0)
        found = crossing.any(axis=1)
        j = np.argmax(crossing, axis=1)
        rows = np.arange(len(k))
        kk = k[found]
        lo[kk], hi[kk] = s[rows, j][found], s[rows, j + 1][found]
        f_lo[kk], f_hi[kk] = f[rows, j][found], f[rows, j + 1][found]
        bracket[kk] = True
    for _ in range(REFINE_ITERATIONS):
        mid = 0.5 * (lo + hi)
        f_mid = field.trilinear(origin + mid[:, None] * axis)
        outside = f_mid > 0.0
        lo, f_lo = np.where(bracket & outside, mid, lo), np.where(bracket & outside, f_mid, f_lo)
        hi, f_hi = np.where(bracket & ~outside, mid, hi), np.where(bracket & ~outside, f_mid, f_hi)
    t = np.where(bracket, f_lo / np.where(bracket, f_lo - f_hi, 1.0), 1.0)
    return np.where(bracket, lo + np.clip(t, 0.0, 1.0) * (hi - lo), s_in)


def close_jaws(
    field: SdfField,
    centre: np.ndarray,
    axis: np.ndarray,
    opening_m: np.ndarray,
    min_step_m: float,
    centring: tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Close jaws opened to `opening_m` (N,) about `centre` (N, 3) along `axis` (N, 3).

    Returns (closed (N,) bool, s_right, s_left (N,)): the contacts are centre + s c. A line is not
    closed when either jaw starts inside the object or the jaws meet nothing.

    `centring` (window, wide), if given, drops pairs the caller rejects anyway, before the costly
    refinement: those with |s_right + s_left| > window unless s_right - s_left > wide (jaws
    centred on the line within the window, or wide enough that the stroke takes any asymmetry).
    Each walk's samples bound where refinement can put its contact, so the drop is conservative:
    the caller's own test on the refined contacts decides every pair it could accept.
    """
    half = 0.5 * np.asarray(opening_m, np.float64)
    hit_r, in_r, out_r = trace_first_hit(field, centre, axis, half, -half, min_step_m)
    closed = hit_r & (out_r != in_r)  # equal: the jaw starts inside
    s_right = np.full(len(centre), np.nan)
    s_left = np.full(len(centre), np.nan)
    idx = np.nonzero(closed)[0]
    if len(idx) == 0:
        return closed, s_right, s_left
    # How far refinement may move a crossing from its walk's samples (widening, grazing scan).
    reach = _NEAREST_ERROR_CELLS * field.step + GRAZING_SCAN_M
    r_lo, r_hi = in_r[idx] - reach, out_r[idx] + reach
    stop = in_r[idx] if centring is None else np.minimum(in_r[idx], -r_lo + centring[0] + reach)
    hit_l, in_l, out_l = trace_first_hit(field, centre[idx], axis[idx], -half[idx], stop, min_step_m)
    ok = hit_l & (out_l != in_l)
    if centring is not None:
        window, wide = centring
        low, high = r_lo + out_l - reach, r_hi + in_l + reach  # bounds of s_right + s_left
        nearest_sum = np.where((low <= 0.0) & (high >= 0.0), 0.0, np.minimum(np.abs(low), np.abs(high)))
        ok &= (nearest_sum <= window) | (r_hi - (out_l - reach) > wide)
    closed[idx[~ok]] = False
    good = idx[ok]
    s_right[good] = refine_crossing(field, centre[good], axis[good], out_r[good], in_r[good])
    s_left[good] = refine_crossing(field, centre[good], axis[good], out_l[ok], in_l[ok])
    return closed, s_right, s_left
