"""The AP table's rows reach the model cards: a detector's own, and C-SJO's in both C-SJO cards."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks import eval_ap_table

REPORT = """# GraspNet AP on the evaluation splits

Commands: `python -m benchmarks.eval_ap_table --policies pcr pcr+csjo antipodal`.

| split | scenes | policy | standard AP | AP0.8 | AP0.4 | balanced AP | AP0.8 | AP0.4 | plan s |
|---|---|---|---|---|---|---|---|---|---|
| seen | 30 | pcr | 37.70 | 43.76 | 35.05 | 47.46 | 56.23 | 44.40 | 0.23 |
| seen | 30 | pcr+csjo | 27.16 | 1 | 1 | 41.78 | 1 | 1 | 3.1 |
| seen | 30 | antipodal | 3.64 | 4.24 | 3.17 | 4.35 | 5.13 | 3.06 | 0.11 |
| seen | 30 | pcr+csjo-no-score | 24.83 | 1 | 1 | 38.43 | 1 | 1 | 3.0 |
"""


def test_rows_reach_the_detector_and_csjo_cards(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("pcr", "baseline", "contactnet", "scorenet"):
        (tmp_path / f"{name}.md").write_text(f"# {name}\n\n## Results\n\nold\n")
    monkeypatch.setattr(eval_ap_table, "weights_path", lambda name: tmp_path / f"{name}.pt")
    monkeypatch.setattr(eval_ap_table, "shipped_path", lambda net: tmp_path / f"{net}.pt")
    eval_ap_table.update_cards(REPORT, ["pcr", "pcr+csjo", "antipodal"])  # no-score: kept from before
    pcr = (tmp_path / "pcr.md").read_text()
    assert "| seen | 30 | pcr | 37.70 |" in pcr and "| pcr+csjo |" not in pcr
    assert "old" not in pcr
    for net in ("contactnet", "scorenet"):
        card = (tmp_path / f"{net}.md").read_text()
        assert "| seen | 30 | pcr | 37.70 |" in card and "| seen | 30 | pcr+csjo | 27.16 |" in card
        assert "| seen | 30 | pcr+csjo-no-score | 24.83 |" in card
        assert "| antipodal |" not in card
    assert (tmp_path / "baseline.md").read_text().endswith("old\n")  # not evaluated, left alone
