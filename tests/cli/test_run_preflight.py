"""`graspbench run` stops before the first trial, in one line, on a systemic fault."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from harness.cli import main


def _graspbench(args: list[str], env: dict[str, str], cwd: Path) -> tuple[int, str]:
    done = subprocess.run(
        [sys.executable, "-m", "harness.cli", *args],
        env=env,
        cwd=cwd,
        capture_output=True,
        text=True,
        check=False,
    )
    return done.returncode, done.stderr


def test_no_robot_model_and_no_network_is_one_line_naming_menagerie_root(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("MENAGERIE_ROOT", "DISPLAY", "MUJOCO_GL")}
    # An empty model cache and a download host that refuses at once: what an offline machine sees.
    env.update(
        MENAGERIE_CACHE_DIR=str(tmp_path / "menagerie"), MENAGERIE_BASE_URL="http://127.0.0.1:9/assets"
    )
    code, err = _graspbench(["run", "--out", str(tmp_path / "run")], env, tmp_path)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2
    assert len(lines) == 1 and lines[0].startswith("graspbench: error:") and "MENAGERIE_ROOT" in lines[0]
    assert not (tmp_path / "run").exists()  # no trial, no store, no folder


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--policies", "antipodal", "nope"], "available: antipodal, baseline, baseline+csjo, pcr, pcr+csjo"),
        (["--policies", "no.such.module:Policy"], "cannot import 'no.such.module'"),
        (["--protocol", "nope"], "available: paper, isolated"),
        (["--set", "nope"], "available: train, similar, novel, realworld"),
        (["--noise", "bogus"], "not one of: dex, none, realsense"),
        (["--trials", "0"], "--trials"),
        (["--workers", "-1"], "--workers"),
        (["--objects", "0"], "--objects"),
    ],
)
def test_bad_choices_are_one_line_before_any_trial(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], named: str
) -> None:
    out = tmp_path / "run"
    assert main(["run", "--objects", "5", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("graspbench: error:") and "\n" not in err and named in err
    assert not (out / "trials.sqlite").exists()
