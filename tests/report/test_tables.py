"""Markdown tables from hand-made records: the paper's cells, per-object and per-cause tables."""

from __future__ import annotations

import json
import re

import pytest
from report_records import (
    BASELINE_SCENES,
    clutter_records,
    clutter_scene,
    isolated_records,
    paper_records,
    record,
)

from harness.execution.outcome import Cause
from harness.report.metrics import Proportion
from harness.report.stats import Interval, IntervalSettings
from harness.report.tables import (
    MISSING,
    Estimate,
    PolicySummary,
    cause_table,
    clutter_table,
    estimate_cell,
    object_table,
    paper_table,
    summarize_policy,
    summarize_protocol,
)

SETTINGS = IntervalSettings(n_boot=2000)


def _summaries() -> list[PolicySummary]:
    return [summarize_policy(name, records, SETTINGS) for name, records in paper_records().items()]


def _row(table: str, first_cell: str) -> list[str]:
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[0] == first_cell:
            return cells
    raise AssertionError(f"no row {first_cell!r} in\n{table}")


def test_estimate_cell_format() -> None:
    cell = estimate_cell(Estimate(Proportion(43, 89), Interval(0.38219, 0.58549, 0.95, "wilson")))
    assert cell == "48.31 (43/89) [38.2, 58.5]"
    assert estimate_cell(None) == MISSING
    assert (
        estimate_cell(Estimate(Proportion(0, 0), Interval(float("nan"), float("nan"), 0.95, "w"))) == MISSING
    )


def test_paper_table_cells() -> None:
    table = paper_table(_summaries())
    header = _row(table, "Policy")
    assert header == ["Policy", "isolated SR (%)", "clutter SR (%)", "clutter SCR (%)"]
    baseline, ours = _row(table, "Baseline"), _row(table, "Ours")
    # SR cells: Wilson intervals, fully determined.
    assert baseline[1] == "58.33 (35/60) [45.7, 69.9]"
    assert baseline[2] == "48.31 (43/89) [38.2, 58.5]"
    assert ours[1] == "68.33 (41/60) [55.8, 78.7]"
    assert ours[2] == "64.86 (48/74) [53.5, 74.8]"
    # SCR cells: the scene bootstrap interval must bracket the estimate.
    for cell, value in ((baseline[3], 86.0), (ours[3], 96.0)):
        match = re.fullmatch(r"(\d+\.\d\d) \((\d+)/(\d+)\) \[(\d+\.\d), (\d+\.\d)\]", cell)
        assert match is not None, cell
        assert float(match[1]) == value and match[3] == "50"
        assert float(match[4]) <= value <= float(match[5])


def test_paper_table_missing_protocol() -> None:
    only_clutter = summarize_policy("C", clutter_records("C", BASELINE_SCENES), SETTINGS)
    table = paper_table([*_summaries(), only_clutter])
    assert _row(table, "C")[1] == MISSING
    assert _row(table, "C")[2].startswith("48.31 (43/89)")


def test_clutter_table() -> None:
    table = clutter_table(_summaries())
    row = _row(table, "Baseline")
    assert row[1:6] == ["clutter", "10", "30.00 (3/10)", "2.07", "0"]
    assert row[6] == "48.3"  # one run = one VGN seed: no spread to print, so no "± 0.0"
    assert _row(table, "Ours")[3] == "80.00 (8/10)"


def test_clutter_table_prints_std_across_seeds() -> None:
    # Two seeds (runs) of one policy: GSR 50 % and 100 %, population std 25 points.
    records = [
        *clutter_scene("S", "clutter", 0, 1, 2, run_id="seed0"),
        *clutter_scene("S", "clutter", 0, 2, 2, run_id="seed1"),
    ]
    row = _row(clutter_table([summarize_policy("S", records, SETTINGS)]), "S")
    assert row[6] == "75.0 ± 25.0 (n=2)"


def test_object_table() -> None:
    records = [
        record("p", "iso", "a", 0, 0, Cause.SUCCESS, presented=1, target="mug"),
        record("p", "iso", "b", 1, 0, Cause.MISSED, presented=1, target="mug"),
        record("p", "iso", "c", 2, 0, Cause.SUCCESS, presented=1, target="bowl"),
    ]
    other = [record("q", "iso", "a", 0, 0, Cause.MISSED, presented=1, target="mug")]
    summaries = [summarize_policy("p", records), summarize_policy("q", other)]
    table = object_table(summaries, "iso")
    assert _row(table, "Object") == ["Object", "p", "q"]
    assert _row(table, "mug")[1] == "50.00 (1/2) [9.5, 90.5]"
    assert _row(table, "mug")[2].startswith("0.00 (0/1) [0.0, ")
    assert _row(table, "bowl")[2] == MISSING


def test_cause_table() -> None:
    table = cause_table(_summaries(), "isolated")
    assert _row(table, "success")[1:] == ["35 (58.3%)", "41 (68.3%)"]
    assert _row(table, "missed")[1:] == ["13 (21.7%)", "10 (16.7%)"]
    assert _row(table, "sim_unstable")[1:] == ["0 (0.0%)", "0 (0.0%)"]
    assert [line.split("|")[1].strip() for line in table.splitlines()[2:]] == [c.value for c in Cause]


def test_names_with_pipes_are_escaped() -> None:
    baseline = isolated_records("a|b", [True] * 60)
    table = paper_table([summarize_policy("a|b", baseline)])
    assert "| a\\|b |" in table


def test_summary_json_is_standard_json() -> None:
    s = summarize_policy("p", [record("p", "pile", "s", 0, 0, Cause.NO_GRASP)], IntervalSettings(n_boot=50))
    text = json.dumps(s.to_json(), allow_nan=False)
    data = json.loads(text)["protocols"]["pile"]
    assert data["sr"]["rate"] is None
    assert data["sr"]["interval"]["low"] is None
    assert summarize_policy("p", []).protocols == ()
    with pytest.raises(ValueError, match="no records"):
        summarize_protocol([])
