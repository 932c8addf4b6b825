"""The report of a benchmark: summary.json, report.md and the figures, from stored records only.

The first policy given is the baseline; every other policy is compared with it on each protocol
both ran, paired trial by trial (isolated: exact McNemar + Newcombe) or scene by scene (clutter:
paired bootstrap). A comparison needs both policies to have seen exactly the same trials or scenes;
where they did not, the report says so instead of comparing unpaired numbers.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.report.metrics import by_protocol, scene_tallies
from harness.report.paper_reference import paper_reference_table
from harness.report.plots import plot_cause_counts, plot_success_rates
from harness.report.stats import (
    DEFAULT_SETTINGS,
    ClutterComparison,
    IntervalSettings,
    McNemarResult,
    compare_isolated,
    paired_scene_bootstrap,
)
from harness.report.tables import (
    PolicySummary,
    cause_table,
    clutter_comparison_table,
    clutter_table,
    isolated_comparison_table,
    object_table,
    paper_table,
    protocol_order,
    summarize_policy,
)
from harness.store import TrialRecord

SUMMARY_JSON = "summary.json"
REPORT_MD = "report.md"
RATES_PNG = "rates.png"
CAUSES_PNG = "causes.png"


@dataclass(frozen=True)
class ReportPaths:
    summary_json: Path
    report_md: Path
    rates_png: Path
    causes_png: Path

    def all(self) -> tuple[Path, ...]:
        return (self.summary_json, self.report_md, self.rates_png, self.causes_png)


@dataclass(frozen=True)
class Comparisons:
    """Each entry is (A, B, protocol, result) with A the compared policy and B the baseline."""

    isolated: tuple[tuple[str, str, str, McNemarResult], ...]
    clutter: tuple[tuple[str, str, str, ClutterComparison], ...]
    skipped: tuple[str, ...]
    """Why a protocol shared by two policies was not compared (they did not see the same trials)."""

    def to_json(self) -> dict[str, Any]:
        return {
            "isolated": [{"a": a, "b": b, "protocol": p, **r.to_json()} for a, b, p, r in self.isolated],
            "clutter": [{"a": a, "b": b, "protocol": p, **r.to_json()} for a, b, p, r in self.clutter],
            "skipped": list(self.skipped),
        }


def compare_with_baseline(
    records_by_policy: Mapping[str, Sequence[TrialRecord]],
    summaries: Sequence[PolicySummary],
    settings: IntervalSettings = DEFAULT_SETTINGS,
) -> Comparisons:
    """Every policy after the first against the first, on each protocol both have."""
    names = list(records_by_policy)
    isolated: list[tuple[str, str, str, McNemarResult]] = []
    clutter: list[tuple[str, str, str, ClutterComparison]] = []
    skipped: list[str] = []
    if not names:
        return Comparisons((), (), ())
    baseline = names[0]
    base_groups = by_protocol(records_by_policy[baseline])
    kinds = {p.protocol: p.kind for p in summaries[0].protocols}
    for name in names[1:]:
        for protocol, group in by_protocol(records_by_policy[name]).items():
            if protocol not in base_groups:
                continue
            try:
                if kinds[protocol] == "isolated":
                    result = compare_isolated(group, base_groups[protocol], settings.confidence)
                    isolated.append((name, baseline, protocol, result))
                else:
                    tallies = scene_tallies(group), scene_tallies(base_groups[protocol])
                    boot = paired_scene_bootstrap(*tallies, settings)
                    clutter.append((name, baseline, protocol, boot))
            except ValueError as exc:
                skipped.append(f"{name} vs {baseline} on {protocol}: {exc}")
    return Comparisons(tuple(isolated), tuple(clutter), tuple(skipped))


def _markdown_report(
    summaries: Sequence[PolicySummary], comparisons: Comparisons, intro: str, confidence: float
) -> str:
    parts = ["# Grasp benchmark report\n", intro + "\n", "## Results\n", paper_table(summaries)]
    reference = paper_reference_table(summaries)
    if reference:
        parts.append(reference)
    details = clutter_table(summaries)
    if details:
        parts += ["## Clutter details\n", details]
    if comparisons.isolated or comparisons.clutter or comparisons.skipped:
        parts.append("## Paired comparisons with the baseline\n")
        if comparisons.isolated:
            parts.append(isolated_comparison_table(comparisons.isolated))
        if comparisons.clutter:
            parts.append(clutter_comparison_table(comparisons.clutter))
        parts += [f"- not compared: {note}\n" for note in comparisons.skipped]
    for protocol, _ in protocol_order(summaries):
        parts += [f"## Per object: {protocol}\n", object_table(summaries, protocol, confidence)]
        parts += [f"## Causes: {protocol}\n", cause_table(summaries, protocol)]
    parts += ["## Figures\n", f"![rates]({RATES_PNG})\n", f"![causes]({CAUSES_PNG})\n"]
    return "\n".join(parts)


def write_report(
    records_by_policy: Mapping[str, Sequence[TrialRecord]],
    out_dir: str | Path,
    settings: IntervalSettings = DEFAULT_SETTINGS,
) -> ReportPaths:
    """Write summary.json, report.md, rates.png and causes.png into `out_dir`; return their paths.

    Keys of `records_by_policy` are the names shown in the report; the first is the baseline.
    """
    if not records_by_policy:
        raise ValueError("no policies to report on")
    for name, records in records_by_policy.items():
        if not records:
            raise ValueError(f"policy {name!r} has no records")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summaries = [summarize_policy(name, records, settings) for name, records in records_by_policy.items()]
    comparisons = compare_with_baseline(records_by_policy, summaries, settings)
    paths = ReportPaths(out / SUMMARY_JSON, out / REPORT_MD, out / RATES_PNG, out / CAUSES_PNG)
    summary = {
        "settings": settings.to_json(),
        "baseline": summaries[0].policy,
        "policies": {s.policy: s.to_json() for s in summaries},
        "comparisons": comparisons.to_json(),
    }
    paths.summary_json.write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    intro = (
        f"Intervals: {settings.confidence:.0%}, Wilson for SR, scene bootstrap (B = {settings.n_boot}, "
        f"seed {settings.seed}) for SCR; paired differences: Newcombe (isolated), paired scene bootstrap "
        f"(clutter). Baseline: {summaries[0].policy}."
    )
    paths.report_md.write_text(_markdown_report(summaries, comparisons, intro, settings.confidence))
    plot_success_rates(summaries, paths.rates_png)
    plot_cause_counts(summaries, paths.causes_png)
    return paths
