"""Rendering tests request the `gl` fixture: they skip, naming the reason, when no GL context can be made."""

from __future__ import annotations

import pytest

from harness.perception.render import probe_gl


@pytest.fixture(scope="session")
def gl() -> None:
    """Skip the requesting test when no offscreen GL context can be created (probed once)."""
    reason = probe_gl()
    if reason is not None:
        pytest.skip(reason)
