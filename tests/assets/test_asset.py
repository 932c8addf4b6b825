"""ObjectAsset round-trips through its on-disk form exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from harness.assets.asset import read_asset, write_asset
from harness.assets.config import ObjectOptions, PipelineConfig
from harness.assets.pipeline import FileSource, process_mesh
from harness.errors import AssetError


def test_round_trip(tmp_path: Path, box_mesh: trimesh.Trimesh) -> None:
    path = tmp_path / "box.obj"
    box_mesh.export(path)
    asset = process_mesh(FileSource(path), "k", ObjectOptions(), PipelineConfig(sdf_samples_longest_axis=16))
    write_asset(asset, tmp_path)
    back = read_asset(tmp_path)
    assert back.physics == asset.physics and back.report == asset.report
    assert back.stable_poses == asset.stable_poses
    assert np.array_equal(back.sdf.values, asset.sdf.values)
    assert all(
        np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
        for a, b in zip(back.hulls, asset.hulls, strict=True)
    )
    assert back.summary() == asset.summary()


def test_missing_files_raise(tmp_path: Path) -> None:
    with pytest.raises(AssetError, match="unreadable"):
        read_asset(tmp_path)
