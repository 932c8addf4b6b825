"""Runner tests import the test policies and tiny assets, in this process and in spawned workers."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
PATHS = (str(HERE), str(HERE.parent / "env"))  # runner_setup.PATHS, without importing mujoco here


@pytest.fixture(autouse=True)
def _policy_path(monkeypatch: pytest.MonkeyPatch) -> None:
    for folder in PATHS:
        monkeypatch.syspath_prepend(folder)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([*PATHS, os.environ.get("PYTHONPATH", "")]))
