"""Uncertainty for the benchmark's proportions, and paired comparisons of two policies.

Choices, and why:

* Wilson score intervals for a single proportion: close to nominal coverage at the sample sizes a
  benchmark has (tens of trials) and never outside [0, 1], unlike the Wald interval.
* Scene-level percentile bootstrap for SCR (and clutter SR): objects and attempts within a scene are
  not independent (one bad scene ends with several objects left), so the scene is resampled.
* Exact (conditional) McNemar test for two policies on the same isolated trials: the two-sided
  binomial test of the discordant pairs against 1/2; exact because discordant counts are small.
* Newcombe's square-and-add interval for the paired SR difference (Newcombe 1998, Stat Med 17:2635,
  method 10, as in R's contingencytables): closed form, so deterministic, and good coverage for
  small n, where a paired bootstrap of 60 binary pairs is coarse.
* Paired scene bootstrap for clutter differences: both policies saw the same scenes, so scene ids are
  resampled jointly and the difference of pooled ratios is taken per replicate.

Every random quantity comes from `numpy.random.default_rng(seed)`: same inputs and seed, same answer.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
from scipy.special import ndtri

from harness.report.metrics import SceneTally
from harness.store import TrialKey, TrialRecord

CONFIDENCE = 0.95
N_BOOT = 10_000
DEFAULT_SEED = 0
BOOT_CHUNK_ELEMENTS = 1 << 18
"""Resampled indices drawn per block: bounds memory (2 MiB of indices, 12 MiB gathered for a paired
comparison) for any number of scenes. Part of the result's determinism: changing it changes draws."""
MAX_LISTED_KEYS = 5
"""How many unmatched keys an error message lists."""


@dataclass(frozen=True)
class IntervalSettings:
    """How every interval of a report is computed; summary.json records it next to the numbers."""

    confidence: float = CONFIDENCE
    n_boot: int = N_BOOT
    seed: int = DEFAULT_SEED

    def __post_init__(self) -> None:
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"confidence must be in (0, 1), got {self.confidence}")
        if self.n_boot < 1:
            raise ValueError(f"n_boot must be >= 1, got {self.n_boot}")

    def to_json(self) -> dict[str, Any]:
        return {"confidence": self.confidence, "n_boot": self.n_boot, "seed": self.seed}


DEFAULT_SETTINGS = IntervalSettings()


@dataclass(frozen=True)
class Interval:
    """A two-sided interval; NaN bounds when there is nothing to estimate from."""

    low: float
    high: float
    confidence: float
    method: str

    def to_json(self) -> dict[str, Any]:
        finite = math.isfinite(self.low) and math.isfinite(self.high)
        return {
            "low": self.low if finite else None,
            "high": self.high if finite else None,
            "confidence": self.confidence,
            "method": self.method,
        }


def _z(confidence: float) -> float:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    return float(ndtri(1.0 - (1.0 - confidence) / 2.0))


def wilson_interval(k: int, n: int, confidence: float = CONFIDENCE) -> Interval:
    """Wilson score interval for k successes in n trials (no continuity correction)."""
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got {k}/{n}")
    if n == 0:
        return Interval(math.nan, math.nan, confidence, "wilson")
    z = _z(confidence)
    p = k / n
    z2n = z * z / n
    centre = (p + z2n / 2.0) / (1.0 + z2n)
    half = z * math.sqrt(p * (1.0 - p) / n + z2n / (4.0 * n)) / (1.0 + z2n)
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return Interval(low, high, confidence, "wilson")


def _resampled_statistic(
    n_units: int, statistic: Callable[[np.ndarray], np.ndarray], settings: IntervalSettings
) -> np.ndarray:
    """`statistic` of `n_boot` resamples (rows of unit indices, with replacement), in blocks."""
    rng = np.random.default_rng(settings.seed)
    rows = max(1, BOOT_CHUNK_ELEMENTS // n_units)
    out = []
    for start in range(0, settings.n_boot, rows):
        index = rng.integers(0, n_units, size=(min(rows, settings.n_boot - start), n_units))
        out.append(statistic(index))
    return np.concatenate(out)


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1), np.nan)


def _percentile(values: np.ndarray, confidence: float, method: str) -> Interval:
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return Interval(math.nan, math.nan, confidence, method)
    alpha = 1.0 - confidence
    low, high = np.quantile(finite, [alpha / 2.0, 1.0 - alpha / 2.0])
    return Interval(float(low), float(high), confidence, method)


def bootstrap_ratio_interval(
    numerators: Sequence[int],
    denominators: Sequence[int],
    settings: IntervalSettings = DEFAULT_SETTINGS,
) -> Interval:
    """Percentile interval of sum(num)/sum(den) when whole units (scenes) are resampled.

    Replicates whose denominator is 0 (possible for attempts) are dropped.
    """
    num = np.asarray(numerators, dtype=np.int64)
    den = np.asarray(denominators, dtype=np.int64)
    if num.shape != den.shape or num.ndim != 1:
        raise ValueError(
            f"numerators and denominators must be equal-length 1-D, got {num.shape}, {den.shape}"
        )
    if num.size == 0:
        return Interval(math.nan, math.nan, settings.confidence, "scene bootstrap")
    stats = _resampled_statistic(
        num.size, lambda idx: _ratio(num[idx].sum(axis=1), den[idx].sum(axis=1)), settings
    )
    return _percentile(stats, settings.confidence, "scene bootstrap")


def scr_interval(tallies: Sequence[SceneTally], settings: IntervalSettings = DEFAULT_SETTINGS) -> Interval:
    """Scene-bootstrap interval for SCR = removed / presented."""
    return bootstrap_ratio_interval([t.successes for t in tallies], [t.presented for t in tallies], settings)


def clutter_sr_interval(
    tallies: Sequence[SceneTally], settings: IntervalSettings = DEFAULT_SETTINGS
) -> Interval:
    """Scene-bootstrap interval for clutter SR = successes / attempts (attempts cluster in scenes)."""
    return bootstrap_ratio_interval([t.successes for t in tallies], [t.attempts for t in tallies], settings)


@dataclass(frozen=True)
class PairedTable:
    """The paired 2x2 table: A's outcome by B's outcome on the same trials."""

    both: int
    only_a: int
    only_b: int
    neither: int

    @property
    def n(self) -> int:
        return self.both + self.only_a + self.only_b + self.neither

    @classmethod
    def from_outcomes(cls, a: Sequence[bool], b: Sequence[bool]) -> PairedTable:
        if len(a) != len(b):
            raise ValueError(f"paired outcomes need equal lengths, got {len(a)} and {len(b)}")
        pairs = list(zip((bool(x) for x in a), (bool(y) for y in b), strict=True))
        return cls(
            pairs.count((True, True)),
            pairs.count((True, False)),
            pairs.count((False, True)),
            pairs.count((False, False)),
        )

    def to_json(self) -> dict[str, int]:
        return {"both": self.both, "only_a": self.only_a, "only_b": self.only_b, "neither": self.neither}


def mcnemar_exact_p(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p: 2 x P(X <= min) for X ~ Bin(discordant, 1/2), capped at 1.

    Computed in exact rationals; for p = 1/2 this equals scipy.stats.binomtest's two-sided p.
    """
    n = only_a + only_b
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(only_a, only_b) + 1))
    return float(min(Fraction(1), Fraction(2 * tail, 2**n)))


def newcombe_paired_interval(table: PairedTable, confidence: float = CONFIDENCE) -> Interval:
    """Newcombe's square-and-add interval for SR(A) - SR(B) on paired trials (his method 10)."""
    n = table.n
    if n == 0:
        return Interval(math.nan, math.nan, confidence, "newcombe paired")
    a_succ, b_succ = table.both + table.only_a, table.both + table.only_b
    p1, p2 = a_succ / n, b_succ / n
    w1, w2 = wilson_interval(a_succ, n, confidence), wilson_interval(b_succ, n, confidence)
    margins = a_succ * (n - a_succ) * b_succ * (n - b_succ)
    cross = table.both * table.neither - table.only_a * table.only_b
    if margins == 0 or 0 <= cross <= n / 2:
        psi = 0.0
    elif cross > n / 2:
        psi = (cross - n / 2) / math.sqrt(margins)
    else:
        psi = cross / math.sqrt(margins)
    d1, e2 = p1 - w1.low, w2.high - p2
    e1, d2 = w1.high - p1, p2 - w2.low
    low = (p1 - p2) - math.sqrt(max(0.0, d1 * d1 + e2 * e2 - 2.0 * psi * d1 * e2))
    high = (p1 - p2) + math.sqrt(max(0.0, d2 * d2 + e1 * e1 - 2.0 * psi * d2 * e1))
    return Interval(low, high, confidence, "newcombe paired")


@dataclass(frozen=True)
class McNemarResult:
    """Two policies on the same trials: the table, the exact p and SR(A) - SR(B) with its interval."""

    table: PairedTable
    p_value: float
    sr_a: float
    sr_b: float
    difference: float
    interval: Interval

    def to_json(self) -> dict[str, Any]:
        return {
            "table": self.table.to_json(),
            "p_value": self.p_value,
            "sr_a": self.sr_a,
            "sr_b": self.sr_b,
            "difference": self.difference,
            "interval": self.interval.to_json(),
        }


def mcnemar(a: Sequence[bool], b: Sequence[bool], confidence: float = CONFIDENCE) -> McNemarResult:
    table = PairedTable.from_outcomes(a, b)
    if table.n == 0:
        raise ValueError("no paired trials to compare")
    sr_a, sr_b = (table.both + table.only_a) / table.n, (table.both + table.only_b) / table.n
    return McNemarResult(
        table, mcnemar_exact_p(table.only_a, table.only_b), sr_a, sr_b, sr_a - sr_b,
        newcombe_paired_interval(table, confidence),
    )  # fmt: skip


def _unmatched(a: set[Any], b: set[Any]) -> str:
    def listed(keys: set[Any]) -> str:
        shown = sorted(keys)[:MAX_LISTED_KEYS]
        return ", ".join(map(str, shown)) + (" ..." if len(keys) > MAX_LISTED_KEYS else "")

    return f"only in A: [{listed(a - b)}]; only in B: [{listed(b - a)}]"


def pair_trials(
    records_a: Sequence[TrialRecord], records_b: Sequence[TrialRecord]
) -> tuple[tuple[TrialKey, ...], list[bool], list[bool]]:
    """Success of A and B per (scene id, attempt), in key order; the key sets must be identical."""
    maps = []
    for name, records in (("A", records_a), ("B", records_b)):
        by_key = {r.key: r.success for r in records}
        if len(by_key) != len(records):
            raise ValueError(
                f"policy {name} has a (scene_id, attempt) more than once; pass one run per policy"
            )
        maps.append(by_key)
    if maps[0].keys() != maps[1].keys():
        raise ValueError(
            f"the policies did not see the same trials: {_unmatched(set(maps[0]), set(maps[1]))}"
        )
    keys = tuple(sorted(maps[0]))
    return keys, [maps[0][k] for k in keys], [maps[1][k] for k in keys]


def compare_isolated(
    records_a: Sequence[TrialRecord], records_b: Sequence[TrialRecord], confidence: float = CONFIDENCE
) -> McNemarResult:
    _, a, b = pair_trials(records_a, records_b)
    return mcnemar(a, b, confidence)


@dataclass(frozen=True)
class PairedDifference:
    """A - B of a pooled ratio over the shared scenes, with its paired-bootstrap interval."""

    estimate: float
    interval: Interval

    def to_json(self) -> dict[str, Any]:
        return {
            "estimate": self.estimate if math.isfinite(self.estimate) else None,
            "interval": self.interval.to_json(),
        }


@dataclass(frozen=True)
class ClutterComparison:
    scenes: int
    sr: PairedDifference
    scr: PairedDifference

    def to_json(self) -> dict[str, Any]:
        return {"scenes": self.scenes, "sr": self.sr.to_json(), "scr": self.scr.to_json()}


def paired_scene_bootstrap(
    tallies_a: Sequence[SceneTally],
    tallies_b: Sequence[SceneTally],
    settings: IntervalSettings = DEFAULT_SETTINGS,
) -> ClutterComparison:
    """Clutter SR and SCR differences (A - B), resampling the shared scene ids jointly."""
    maps = []
    for name, tallies in (("A", tallies_a), ("B", tallies_b)):
        by_scene = {t.scene_id: t for t in tallies}
        if len(by_scene) != len(tallies):
            raise ValueError(f"policy {name} has a scene id in several runs; pass one run per policy")
        maps.append(by_scene)
    if maps[0].keys() != maps[1].keys():
        raise ValueError(
            f"the policies did not see the same scenes: {_unmatched(set(maps[0]), set(maps[1]))}"
        )
    scenes = sorted(maps[0])
    if not scenes:
        raise ValueError("no scenes to compare")
    # columns: successes A, attempts A, presented A, successes B, attempts B, presented B
    counts = np.array(
        [[m[s].successes, m[s].attempts, m[s].presented] for s in scenes for m in maps], dtype=np.int64
    ).reshape(len(scenes), 6)

    def differences(index: np.ndarray) -> np.ndarray:
        sums = counts[index].sum(axis=1)  # (rows, 6)
        sr = _ratio(sums[:, 0], sums[:, 1]) - _ratio(sums[:, 3], sums[:, 4])
        scr = _ratio(sums[:, 0], sums[:, 2]) - _ratio(sums[:, 3], sums[:, 5])
        return np.stack([sr, scr], axis=1)

    stats = _resampled_statistic(len(scenes), differences, settings)
    method, confidence = "paired scene bootstrap", settings.confidence
    point = differences(np.arange(len(scenes))[None, :])[0]
    return ClutterComparison(
        scenes=len(scenes),
        sr=PairedDifference(float(point[0]), _percentile(stats[:, 0], confidence, method)),
        scr=PairedDifference(float(point[1]), _percentile(stats[:, 1], confidence, method)),
    )
