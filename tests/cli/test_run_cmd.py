"""The main job end to end: `graspbench run --quick` writes trials, progress lines and the report,
and its trial records match the golden records committed in tests/golden (any change in outcomes
is a visible diff there)."""

from __future__ import annotations

import io
import json
import os
import sys
from pathlib import Path
from typing import Any

import pytest

from harness.cli import main
from harness.cli.run_cmd import DEFAULT_POLICIES, Run
from harness.runner.run import STORE_FILE
from harness.store import TrialRecord, TrialStore

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "quick_run.json"
WRITE_GOLDEN = "GRASPBENCH_WRITE_GOLDEN"
"""Set to 1 to rewrite the golden file from this run (after a deliberate change of outcomes)."""
GOLDEN_POLICIES = ("antipodal", "random")
"""The golden records hold the physics and the analytic policies: a learned policy's floats may
differ in the last bits across CPUs (torch's kernels), so the default learned pair is not in them."""
NUMBER_TOL = 1e-3
"""Absolute tolerance on the golden numbers (metres, unitless rotation entries)."""


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """`graspbench run --quick` once for the module: (run folder, what it printed on stdout)."""
    out = tmp_path_factory.mktemp("quick") / "run"
    capture = pytest.MonkeyPatch()
    buffer = io.StringIO()
    capture.setattr(sys, "stdout", buffer)
    try:
        assert (
            main(["run", "--quick", "--out", str(out), "--workers", "2", "--policies", *GOLDEN_POLICIES]) == 0
        )
    finally:
        capture.undo()
    return out, buffer.getvalue()


def golden_view(record: TrialRecord) -> dict[str, Any]:
    """What the golden file keeps of a record: the outcome and the numbers that decide it."""
    grasp = None if record.grasp is None else [round(v, 4) for v in record.grasp]
    return {
        "policy": record.policy,
        "scene_id": record.scene_id,
        "attempt": record.attempt,
        "cause": record.outcome.cause.value,
        "target": record.target,
        "held": record.outcome.held,
        "grasp": grasp,
        "lift_m": round(record.outcome.lift_m, 4),
        "slip_m": round(record.outcome.slip_m, 4),
    }


def _differences(expected: dict[str, Any], got: dict[str, Any]) -> list[str]:
    where = f"{got['policy']} {got['scene_id']} attempt {got['attempt']}"
    out = []
    for key, want in expected.items():
        have = got.get(key)
        if isinstance(want, list) and isinstance(have, list) and len(want) == len(have):
            if any(abs(a - b) > NUMBER_TOL for a, b in zip(want, have, strict=True)):
                out.append(f"{where}: {key} {want} -> {have}")
        elif isinstance(want, float) and isinstance(have, float):
            if abs(want - have) > NUMBER_TOL:
                out.append(f"{where}: {key} {want} -> {have}")
        elif want != have:
            out.append(f"{where}: {key} {want!r} -> {have!r}")
    return out


@pytest.mark.slow
def test_quick_run_writes_store_progress_and_report(quick_run: tuple[Path, str]) -> None:
    out, printed = quick_run
    assert "| Policy | isolated SR (%) | cluttered SR (%) | cluttered SCR (%) |" in printed
    assert "antipodal" in printed and "random" in printed
    # Not a terminal: one plain progress line per finished scene, 16 per policy.
    lines = [line for line in printed.splitlines() if line.startswith("[")]
    assert len(lines) == 32 and lines[-1].startswith("[16/16] random ") and "ETA" in lines[-1]
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["policies"]) == {"antipodal", "random"}
    for name in ("trials.sqlite", "report.md", "rates.png", "causes.png"):
        assert (out / name).stat().st_size > 0
    assert len(list((out / "recordings").rglob("*.rrd"))) >= 2  # recorded by default


@pytest.mark.slow
def test_quick_run_matches_the_golden_records(quick_run: tuple[Path, str]) -> None:
    out, _ = quick_run
    with TrialStore(out / STORE_FILE) as store:
        got = [golden_view(r) for rid in store.run_ids() for r in store.records(rid)]
    if os.environ.get(WRITE_GOLDEN) == "1":
        GOLDEN.parent.mkdir(parents=True, exist_ok=True)
        GOLDEN.write_text(json.dumps(got, indent=1) + "\n")
    expected = json.loads(GOLDEN.read_text())
    assert [(e["policy"], e["scene_id"], e["attempt"]) for e in expected] == [
        (g["policy"], g["scene_id"], g["attempt"]) for g in got
    ], f"the trials differ from {GOLDEN.name}; if the change is deliberate, rerun with {WRITE_GOLDEN}=1"
    diffs = [d for e, g in zip(expected, got, strict=True) for d in _differences(e, g)]
    assert not diffs, (
        f"{len(diffs)} golden differences (a change in outcomes; if deliberate, rerun with "
        f"{WRITE_GOLDEN}=1 and explain the change in the commit):\n" + "\n".join(diffs[:20])
    )


@pytest.mark.slow
def test_view_resume_and_refusals(
    quick_run: tuple[Path, str], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    out, _ = quick_run
    summary = json.loads((out / "summary.json").read_text())
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(out), "--scene", "cluttered_0000"]) == 0
    listed = capsys.readouterr()
    assert listed.out.strip().endswith("cluttered_0000.rrd") and "no display" in listed.err
    # The same folder again without --resume is refused, with the fix named.
    assert main(["run", "--quick", "--out", str(out), "--policies", *GOLDEN_POLICIES]) == 2
    assert "--resume" in capsys.readouterr().err
    # Resuming a finished run adds nothing and reports the same numbers.
    assert main(["run", "--quick", "--out", str(out), "--resume", "--policies", *GOLDEN_POLICIES]) == 0
    assert json.loads((out / "summary.json").read_text())["policies"] == summary["policies"]


def test_the_default_run_is_the_papers_comparison() -> None:
    assert DEFAULT_POLICIES == ("baseline", "pcr+csjo")
    assert Run().policies == DEFAULT_POLICIES and Run().set_name == "realworld" and Run().protocol == "paper"
