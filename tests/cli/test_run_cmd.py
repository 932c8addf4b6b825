"""End-to-end smoke test of the main job: `graspbench run --quick` writes trials and the report."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from harness.cli.main import main


@pytest.mark.slow
def test_quick_run_writes_store_and_report(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run"
    assert main(["run", "--quick", "--out", str(out), "--workers", "2"]) == 0
    printed = capsys.readouterr().out
    assert "| Policy | isolated SR (%) | cluttered SR (%) | cluttered SCR (%) |" in printed
    assert "antipodal" in printed and "random" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["policies"]) == {"antipodal", "random"}
    for name in ("trials.sqlite", "report.md", "rates.png", "causes.png"):
        assert (out / name).stat().st_size > 0
    assert len(list((out / "recordings").rglob("*.rrd"))) >= 2  # recorded by default
    capsys.readouterr()
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(out), "--scene", "cluttered_0000"]) == 0
    listed = capsys.readouterr()
    assert listed.out.strip().endswith("cluttered_0000.rrd") and "no display" in listed.err
    # The same folder again without --resume is refused, with the fix named.
    assert main(["run", "--quick", "--out", str(out)]) == 2
    assert "--resume" in capsys.readouterr().err
    # Resuming a finished run adds nothing and reports the same numbers.
    assert main(["run", "--quick", "--out", str(out), "--resume"]) == 0
    assert json.loads((out / "summary.json").read_text())["policies"] == summary["policies"]
