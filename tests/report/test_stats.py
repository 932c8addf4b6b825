"""Intervals and paired tests against closed forms, scipy, and published values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from report_records import (
    BASELINE_SCENES,
    OURS_SCENES,
    clutter_records,
    isolated_records,
    paper_isolated_masks,
)
from scipy.stats import binomtest

from harness.report.metrics import SceneTally, scene_tallies
from harness.report.stats import (
    IntervalSettings,
    PairedTable,
    bootstrap_ratio_interval,
    compare_isolated,
    mcnemar,
    mcnemar_exact_p,
    newcombe_paired_interval,
    pair_trials,
    paired_scene_bootstrap,
    scr_interval,
    wilson_interval,
)

Z95 = 1.959963984540054


def _wilson_by_quadratic(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The roots in p of (k/n - p)^2 = z^2 p (1 - p) / n: an independent route to Wilson's bounds."""
    ph = k / n
    a = 1 + z * z / n
    b = -(2 * ph + z * z / n)
    c = ph * ph
    root = math.sqrt(b * b - 4 * a * c)
    return (-b - root) / (2 * a), (-b + root) / (2 * a)


def test_wilson_43_of_89() -> None:
    # statsmodels proportion_confint(43, 89, method="wilson") formula, evaluated by hand:
    # centre (p + z^2/2n)/(1 + z^2/n), half-width z sqrt(p(1-p)/n + z^2/4n^2)/(1 + z^2/n).
    w = wilson_interval(43, 89)
    assert w.low == pytest.approx(0.3821927023, abs=1e-9)
    assert w.high == pytest.approx(0.5854941475, abs=1e-9)
    assert (w.low, w.high) == pytest.approx(_wilson_by_quadratic(43, 89), abs=1e-12)


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        # Newcombe (1998), Stat Med 17:857, Table II, method 3 (score, no continuity correction).
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0000, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_published_values(k: int, n: int, low: float, high: float) -> None:
    w = wilson_interval(k, n)
    assert round(w.low, 4) == low
    assert round(w.high, 4) == high


@given(st.integers(1, 500).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wilson_matches_quadratic_roots(kn: tuple[int, int]) -> None:
    k, n = kn
    w = wilson_interval(k, n)
    low, high = _wilson_by_quadratic(k, n)
    assert w.low == pytest.approx(max(0.0, low), abs=1e-9)
    assert w.high == pytest.approx(min(1.0, high), abs=1e-9)
    assert 0.0 <= w.low <= k / n <= w.high <= 1.0


def test_wilson_edges() -> None:
    assert wilson_interval(0, 10).low == 0.0
    assert wilson_interval(10, 10).high == 1.0
    assert math.isnan(wilson_interval(0, 0).low)
    narrower = wilson_interval(43, 89, confidence=0.9)
    assert narrower.low > wilson_interval(43, 89).low
    with pytest.raises(ValueError):
        wilson_interval(5, 4)


@pytest.mark.parametrize("n", [1, 2, 5, 10, 25, 60])
def test_mcnemar_matches_scipy_binomtest(n: int) -> None:
    for only_a in range(n + 1):
        expected = binomtest(only_a, n, 0.5, alternative="two-sided").pvalue
        assert mcnemar_exact_p(only_a, n - only_a) == pytest.approx(expected, rel=1e-12)


def test_mcnemar_textbook_examples() -> None:
    # Fagerland, Lydersen & Laake (2013, BMC Med Res Methodol 13:91; and their book, ch. 8):
    # Bentur et al. airway hyper-responsiveness, discordant 1 and 7: exact conditional p = 0.070.
    assert mcnemar_exact_p(1, 7) == pytest.approx(18 / 256)
    assert round(mcnemar_exact_p(1, 7), 3) == 0.070
    # Cavo et al. table [[59, 6], [16, 80]]: exact conditional p = 0.052479 (R contingencytables).
    assert round(mcnemar_exact_p(6, 16), 6) == 0.052479
    assert mcnemar_exact_p(0, 0) == 1.0
    assert mcnemar_exact_p(5, 5) == 1.0


def test_newcombe_paired_published_value() -> None:
    # R contingencytables::Newcombe_square_and_add_CI_paired_2x2 on Cavo et al.:
    # estimate -0.0621, 95% CI -0.1186 to -0.0046.
    interval = newcombe_paired_interval(PairedTable(both=59, only_a=6, only_b=16, neither=80))
    assert round(interval.low, 4) == -0.1186
    assert round(interval.high, 4) == -0.0046


def test_newcombe_antisymmetric_and_contains_estimate() -> None:
    table = PairedTable(both=33, only_a=8, only_b=2, neither=17)
    swapped = PairedTable(both=33, only_a=2, only_b=8, neither=17)
    forward, backward = newcombe_paired_interval(table), newcombe_paired_interval(swapped)
    assert forward.low == pytest.approx(-backward.high)
    assert forward.high == pytest.approx(-backward.low)
    assert forward.low < 0.1 < forward.high


def test_paper_isolated_comparison() -> None:
    baseline, ours = paper_isolated_masks()
    result = compare_isolated(isolated_records("Ours", ours), isolated_records("Baseline", baseline))
    assert result.table == PairedTable(both=33, only_a=8, only_b=2, neither=17)
    assert result.sr_a == pytest.approx(41 / 60)
    assert result.sr_b == pytest.approx(35 / 60)
    assert result.difference == pytest.approx(0.1)
    assert result.p_value == pytest.approx(112 / 1024)  # 2 (C(10,0) + C(10,1) + C(10,2)) / 2^10
    assert result.p_value == pytest.approx(binomtest(2, 10).pvalue)


def test_pairing_refuses_different_trials() -> None:
    baseline, ours = paper_isolated_masks()
    a = isolated_records("Ours", ours)
    b = isolated_records("Baseline", baseline)[:-1]
    with pytest.raises(ValueError, match="only in A: \\[TrialKey\\(scene_id='iso-59'"):
        pair_trials(a, b)
    with pytest.raises(ValueError, match="no paired trials"):
        mcnemar([], [])


def _naive_bootstrap(num: list[int], den: list[int], n_boot: int, seed: int) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(num), size=(n_boot, len(num)))
    stats = np.asarray(num)[idx].sum(axis=1) / np.asarray(den)[idx].sum(axis=1)
    low, high = np.quantile(stats, [0.025, 0.975])
    return float(low), float(high)


def test_scr_bootstrap_matches_naive_and_is_deterministic() -> None:
    tallies = scene_tallies(clutter_records("Baseline", BASELINE_SCENES))
    interval = scr_interval(tallies, IntervalSettings(n_boot=2000, seed=7))
    naive = _naive_bootstrap([t.successes for t in tallies], [t.presented for t in tallies], 2000, 7)
    assert (interval.low, interval.high) == pytest.approx(naive, abs=0)
    assert scr_interval(tallies, IntervalSettings(n_boot=2000, seed=7)) == interval
    assert interval.low <= 43 / 50 <= interval.high
    # Scenes cleared 4 or 5 of 5: the pooled ratio cannot leave [0.8, 1.0].
    assert 0.8 <= interval.low and interval.high <= 1.0


def test_bootstrap_blocks_do_not_change_the_statistic() -> None:
    tallies = scene_tallies(clutter_records("Ours", OURS_SCENES))
    default = scr_interval(tallies, IntervalSettings(seed=3))  # B = 10000
    assert default.low <= 0.96 <= default.high
    assert default.high == pytest.approx(1.0)


def test_bootstrap_degenerate_cases() -> None:
    assert math.isnan(bootstrap_ratio_interval([], []).low)
    same = bootstrap_ratio_interval([5, 5, 5], [5, 5, 5], IntervalSettings(n_boot=100))
    assert (same.low, same.high) == (1.0, 1.0)
    nothing = bootstrap_ratio_interval([0, 0], [0, 0], IntervalSettings(n_boot=100))
    assert math.isnan(nothing.low)
    with pytest.raises(ValueError, match="n_boot"):
        IntervalSettings(n_boot=0)
    with pytest.raises(ValueError, match="confidence"):
        IntervalSettings(confidence=1.0)


def test_paired_scene_bootstrap() -> None:
    ours = scene_tallies(clutter_records("Ours", OURS_SCENES))
    base = scene_tallies(clutter_records("Baseline", BASELINE_SCENES))
    result = paired_scene_bootstrap(ours, base, IntervalSettings(n_boot=2000, seed=11))
    assert result.scenes == 10
    assert result.sr.estimate == pytest.approx(48 / 74 - 43 / 89)
    assert result.scr.estimate == pytest.approx(0.96 - 0.86)
    assert result.sr.interval.low <= result.sr.estimate <= result.sr.interval.high
    assert result.scr.interval.low <= result.scr.estimate <= result.scr.interval.high
    # Same draws with the policies swapped: exactly the negated interval.
    swapped = paired_scene_bootstrap(base, ours, IntervalSettings(n_boot=2000, seed=11))
    assert swapped.scr.interval.low == pytest.approx(-result.scr.interval.high)
    assert swapped.scr.interval.high == pytest.approx(-result.scr.interval.low)
    assert paired_scene_bootstrap(ours, base, IntervalSettings(n_boot=2000, seed=11)) == result
    itself = paired_scene_bootstrap(ours, ours, IntervalSettings(n_boot=500))
    assert (itself.sr.interval.low, itself.sr.interval.high) == (0.0, 0.0)


def test_paired_scene_bootstrap_needs_the_same_scenes() -> None:
    ours = scene_tallies(clutter_records("Ours", OURS_SCENES))
    other = (*ours[:-1], SceneTally("r", "elsewhere", 9, 5, 3, 3, 0))
    with pytest.raises(ValueError, match="only in A: \\[scene-09\\]; only in B: \\[elsewhere\\]"):
        paired_scene_bootstrap(ours, other)
