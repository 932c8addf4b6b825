"""Recordings hold what a policy did: plan stages as wireframes with their optimisation paths."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from harness.viz.recording import SceneRecorder
from policies.grasp import Grasp
from policies.gripper import ROBOTIQ_2F85
from policies.stages import PlanStage

TOP_DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
RERUN = Path(sys.executable).with_name("rerun")


def _rrd(*args: str) -> str:
    proc = subprocess.run([str(RERUN), "rrd", *args], capture_output=True, text=True, check=False,
                          env={**os.environ, "RERUN_ANALYTICS": "0"})  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return proc.stdout + proc.stderr


def test_plan_stages_are_logged_before_and_after_with_paths(tmp_path: Path) -> None:
    before = tuple(Grasp(np.array([0.1 * i, 0.0, 0.05]), TOP_DOWN, 0.04, 0.02, 1.0) for i in range(2))
    shift = np.array([0.0, 0.005, 0.0])
    after = tuple(Grasp(g.translation + shift, TOP_DOWN, 0.045, 0.02, 1.0) for g in before)
    paths = np.linspace([g.translation for g in before], [g.translation for g in after], 4, axis=1)
    path = tmp_path / "scene.rrd"
    recorder = SceneRecorder(path, "scene", ROBOTIQ_2F85)
    recorder.log_stages([PlanStage("detector", before), PlanStage("refined", after, (True, False), paths)])
    recorder.close()
    assert "verified without error" in _rrd("verify", str(path))
    printed = _rrd("print", "--verbose", str(path))
    for entity in ("/world/stages/detector", "/world/stages/refined", "/world/stages/refined/paths"):
        assert entity in printed
