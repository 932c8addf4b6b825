"""Fixtures for tests that need the Menagerie robot models."""

from __future__ import annotations

import pytest

from harness.errors import MenagerieError
from harness.sim.robot import ROBOTIQ_ENTRY, ROBOTIQ_ROBOT, UR10E_ENTRY, UR10E_ROBOT, load_menagerie


@pytest.fixture(scope="session")
def menagerie() -> None:
    """Skip, with the reason, where the UR10e and 2F-85 models cannot be loaded."""
    try:
        load_menagerie(UR10E_ROBOT, UR10E_ENTRY)
        load_menagerie(ROBOTIQ_ROBOT, ROBOTIQ_ENTRY)
    except MenagerieError as exc:
        pytest.skip(str(exc))
