"""The whole pipeline on real meshes and on a millimetre-scale file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from harness.assets.cache import AssetCache
from harness.assets.config import ObjectOptions, PipelineConfig
from harness.assets.pipeline import FileSource, build_asset, process_mesh
from harness.errors import AssetError

# Two real meshes that exercise simplification (vase: 17k faces) and a thin multi-part shape.
REAL_MESHES = ("dexnet/vase.obj", "dexnet/bar_clamp.obj")


@pytest.mark.parametrize("relative", REAL_MESHES)
def test_real_mesh_import(shared_objects: Path, relative: str) -> None:
    path = shared_objects / relative
    asset, _ = build_asset(
        FileSource(path), path.stem, ObjectOptions(density_kg_m3=1200.0), PipelineConfig(), AssetCache()
    )
    source = trimesh.load(path, force="mesh")
    assert isinstance(source, trimesh.Trimesh)
    assert asset.report.faces <= max(PipelineConfig().max_faces * 2, 1) or not asset.report.repairs
    assert asset.mesh.is_volume
    assert abs(asset.mesh.volume / source.volume - 1.0) < 0.05
    assert asset.report.hull_count >= 2 and asset.report.hull_inflation >= 0.98
    assert asset.physics.mass_kg == pytest.approx(1200.0 * asset.mesh.volume, rel=1e-6)
    assert len(asset.stable_poses) >= 3
    assert max(asset.sdf.shape) in (128, 129)
    inside = asset.sdf.query(np.asarray(asset.physics.com_m)[None])
    assert asset.surface_points.shape == (PipelineConfig().surface_samples, 3)
    # Surface samples lie on the zero level set (within a grid step).
    assert np.abs(asset.sdf.query(asset.surface_points)).max() < asset.sdf.step_m
    assert inside.shape == (1,)


def test_millimetre_file_refused_then_autoscaled(tmp_path: Path) -> None:
    mesh = trimesh.creation.cylinder(radius=30.0, height=100.0, sections=48)  # a can, in mm
    path = tmp_path / "can_mm.stl"
    mesh.export(path)
    config = PipelineConfig(sdf_samples_longest_axis=16, surface_samples=64)
    with pytest.raises(AssetError, match=r"mm \(--scale 0.001\)"):
        process_mesh(FileSource(path), "k", ObjectOptions(), config)
    asset = process_mesh(FileSource(path), "k", ObjectOptions(scale="auto"), config)
    assert asset.report.scale == 0.001 and "rescaled" in asset.report.repairs
    assert np.allclose(sorted(asset.extents_m), [0.06, 0.06, 0.1], atol=1e-3)
