"""The shipped manifests in assets/manifests are exactly what the generators produce for seed 0."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from harness.assets.procedural.sets import SET_NAMES, manifest

MANIFESTS = Path(__file__).resolve().parents[3] / "assets" / "manifests"


@pytest.mark.parametrize("name", SET_NAMES)
def test_shipped_manifest_is_current(name: str, stroke_memo: Path) -> None:
    shipped = json.loads((MANIFESTS / f"{name}.json").read_text())
    assert shipped == json.loads(json.dumps(manifest(name, 0, memo_dir=stroke_memo))), (
        f"assets/manifests/{name}.json is stale: regenerate with write_manifests(Path('assets/manifests'))"
    )
