"""Runner tests import the test policies and tiny assets, in this process and in spawned workers."""

from __future__ import annotations

import os

import pytest
from runner_setup import PATHS


@pytest.fixture(autouse=True)
def _policy_path(monkeypatch: pytest.MonkeyPatch) -> None:
    for folder in PATHS:
        monkeypatch.syspath_prepend(folder)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([*PATHS, os.environ.get("PYTHONPATH", "")]))
