"""An atomic write replaces the file whole, with the asked permissions, and leaves no temporary."""

from __future__ import annotations

import stat
from pathlib import Path

import pytest

from harness.atomic_file import write_text_atomic


def test_replaces_whole_with_mode_and_no_leftovers(tmp_path: Path) -> None:
    path = tmp_path / "a.json"
    path.write_text("old", encoding="utf-8")
    write_text_atomic(path, '{"new": 1}', 0o644)
    assert path.read_text(encoding="utf-8") == '{"new": 1}'
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    path = tmp_path / "a.json"
    path.write_text("old", encoding="utf-8")
    with pytest.raises(TypeError):
        write_text_atomic(path, 123)  # type: ignore[arg-type]
    assert path.read_text(encoding="utf-8") == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]
