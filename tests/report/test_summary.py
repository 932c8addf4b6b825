"""write_report: the files, their content, the PNGs, and that importing it stays light."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from report_records import BASELINE_SCENES, clutter_records, paper_records

from harness.report.plots import plot_cause_counts, plot_success_rates
from harness.report.stats import IntervalSettings
from harness.report.summary import write_report
from harness.report.tables import summarize_policy

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SETTINGS = IntervalSettings(n_boot=500)


def test_write_report(tmp_path: Path) -> None:
    paths = write_report(paper_records(), tmp_path / "out", IntervalSettings(n_boot=500, seed=3))
    for path in paths.all():
        assert path.is_file() and path.stat().st_size > 0, path
    for png in (paths.rates_png, paths.causes_png):
        assert png.read_bytes()[:8] == PNG_SIGNATURE

    summary = json.loads(paths.summary_json.read_text())
    assert summary["settings"] == {"n_boot": 500, "seed": 3, "confidence": 0.95}
    assert summary["baseline"] == "Baseline"
    clutter = summary["policies"]["Baseline"]["protocols"]["clutter"]
    assert (clutter["sr"]["k"], clutter["sr"]["n"]) == (43, 89)
    assert (clutter["scr"]["k"], clutter["scr"]["n"]) == (43, 50)
    assert clutter["clutter"]["cleared"] == {"k": 3, "n": 10, "rate": 0.3}
    iso = summary["comparisons"]["isolated"][0]
    assert (iso["a"], iso["b"], iso["protocol"]) == ("Ours", "Baseline", "isolated")
    assert iso["p_value"] == pytest.approx(0.109375)
    assert iso["difference"] == pytest.approx(0.1)
    scr_diff = summary["comparisons"]["clutter"][0]["scr"]
    assert scr_diff["estimate"] == pytest.approx(0.1)

    report = paths.report_md.read_text()
    assert "| Baseline | 58.33 (35/60) [45.7, 69.9] | 48.31 (43/89) [38.2, 58.5] | 86.00 (43/50) [" in report
    assert "| Ours | Baseline | isolated | 60 | 8 / 2 | 10.00 [-0.5, 20.2] | 0.109 |" in report
    assert "## Per object: isolated" in report and "## Causes: clutter" in report
    assert "![rates](rates.png)" in report


def test_write_report_is_deterministic(tmp_path: Path) -> None:
    a = write_report(paper_records(), tmp_path / "a", SETTINGS)
    b = write_report(paper_records(), tmp_path / "b", SETTINGS)
    assert a.summary_json.read_text() == b.summary_json.read_text()
    assert a.report_md.read_text() == b.report_md.read_text()


def test_unpaired_policies_are_not_compared(tmp_path: Path) -> None:
    records = {
        "A": clutter_records("A", BASELINE_SCENES),
        "B": clutter_records("B", BASELINE_SCENES[:-1]),
    }
    paths = write_report(records, tmp_path, SETTINGS)
    summary = json.loads(paths.summary_json.read_text())
    assert summary["comparisons"]["clutter"] == []
    assert "scene-09" in summary["comparisons"]["skipped"][0]
    assert "not compared: B vs A on clutter" in paths.report_md.read_text()


def test_write_report_refuses_empty_input(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no policies"):
        write_report({}, tmp_path)
    with pytest.raises(ValueError, match="'A' has no records"):
        write_report({"A": []}, tmp_path)


def test_plots_single_policy_and_empty(tmp_path: Path) -> None:
    summary = summarize_policy("A", clutter_records("A", BASELINE_SCENES), SETTINGS)
    for path in (
        plot_success_rates([summary], tmp_path / "r.png"),
        plot_cause_counts([summary], tmp_path / "c.png"),
    ):
        assert path.read_bytes()[:8] == PNG_SIGNATURE
    assert plot_success_rates([], tmp_path / "empty.png").stat().st_size > 0


def test_import_does_not_load_matplotlib() -> None:
    code = "import sys, harness.report.summary; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
