"""The paper's real-robot table shows beside the paper's protocols, and only there."""

from __future__ import annotations

from report_records import isolated_records, paper_records

from harness.report.paper_reference import paper_reference_table
from harness.report.stats import IntervalSettings
from harness.report.tables import summarize_policy

SETTINGS = IntervalSettings(n_boot=200)


def test_the_papers_rows_come_with_the_paper_protocols() -> None:
    summaries = [summarize_policy(name, records, SETTINGS) for name, records in paper_records().items()]
    table = paper_reference_table(summaries)
    assert "| Baseline | 58.33 (35/60) | 48.31 (43/89) | 86.00 (43/50) |" in table
    assert "| Ours (PCR + C-SJO) | 68.33 (41/60) | 64.86 (48/74) | 96.00 (48/50) |" in table
    assert "prints 48.21" in table


def test_other_protocols_get_no_paper_rows() -> None:
    vgn = summarize_policy("a", isolated_records("a", [True, False] * 30, protocol="vgn_pile"), SETTINGS)
    assert paper_reference_table([vgn]) == ""
