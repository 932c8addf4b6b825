"""Object sets: imported-set manifests record what a rebuild needs to repeat the build exactly."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import trimesh

from harness.assets import library
from harness.assets.cache import AssetCache
from harness.assets.config import ObjectOptions, PipelineConfig
from harness.assets.library import SetEntry, build_entries, mesh_files, record_import, set_entries
from harness.assets.pipeline import FileSource, asset_key
from harness.errors import AssetError, ConfigError


def _l_shape(path: Path) -> Path:
    a = trimesh.creation.box((0.08, 0.02, 0.02))
    b = trimesh.creation.box((0.02, 0.06, 0.02))
    b.apply_translation((0.03, 0.04, 0.0))
    trimesh.boolean.union([a, b], engine="manifold").export(path)
    return path


def test_import_records_its_settings_and_replays_without_rebuild(tmp_path: Path) -> None:
    # A budget no run meets only flags the object: the build, the record and the key stay the same.
    cache = AssetCache(tmp_path / "cache")
    config = PipelineConfig(coacd_time_budget_s=0.001, sdf_samples_longest_axis=16, surface_samples=64)
    entry = SetEntry("ell", FileSource(_l_shape(tmp_path / "ell.stl")), ObjectOptions(coacd_threshold=0.08))
    [result] = build_entries([entry], config, cache)
    assert result.asset is not None and result.asset.report.coacd_threshold == pytest.approx(0.08)
    assert "coacd_over_budget" in result.asset.report.repairs
    manifest = record_import("mine", [(entry, result.asset)], cache, config)
    [stored] = json.loads(manifest.read_text())["objects"]
    assert stored["pipeline"]["coacd_thresholds"] == list(PipelineConfig().coacd_thresholds)
    assert stored["pipeline"]["max_inflation"] == 1.10 and "coacd_time_budget_s" not in stored["pipeline"]
    [replayed] = set_entries("mine", cache)
    assert replayed.options.coacd_threshold == pytest.approx(0.08)
    key = asset_key(replayed.source, replayed.options, config)
    assert key == asset_key(
        replayed.source, replayed.options, PipelineConfig(sdf_samples_longest_axis=16, surface_samples=64)
    )
    assert cache.contains(key)  # the time settings are not part of the key: no rebuild


def test_shipped_set_names_are_reserved(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="shipped procedural set"):
        record_import("train", [], AssetCache(tmp_path), PipelineConfig())
    with pytest.raises(ConfigError, match="not valid"):
        record_import("../evil", [], AssetCache(tmp_path), PipelineConfig())


def test_folder_expansion(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    trimesh.creation.box((0.05, 0.05, 0.05)).export(tmp_path / "sub" / "b.STL")
    (tmp_path / "notes.txt").write_text("x")
    assert [p.name for p in mesh_files([tmp_path])] == ["b.STL"]
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(AssetError, match="holds no mesh files"):
        mesh_files([empty])


def test_only_uncached_entries_build_in_parallel_and_results_keep_entry_order(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cache = AssetCache(tmp_path / "cache")
    config = PipelineConfig(sdf_samples_longest_axis=16, surface_samples=64)
    sizes = [(0.04, 0.05, 0.06), (0.05, 0.05, 0.08), (0.03, 0.06, 0.07)]
    entries = []
    for i, size in enumerate(sizes):
        trimesh.creation.box(size).export(tmp_path / f"box{i}.stl")
        entries.append(SetEntry(f"box{i}", FileSource(tmp_path / f"box{i}.stl"), ObjectOptions()))
    [first] = build_entries(entries[1:2], config, cache)  # one already in the cache
    assert first.asset is not None and not first.cached
    results = build_entries(entries, config, cache, workers=2)
    assert [r.entry.name for r in results] == ["box0", "box1", "box2"]
    assert [r.cached for r in results] == [False, True, False]
    assert all(r.asset is not None and r.asset.name == r.entry.name for r in results)

    def no_pool(*args: object, **kwargs: object) -> None:
        raise AssertionError("a warm cache must not start build processes")

    monkeypatch.setattr(library, "ProcessPoolExecutor", no_pool)
    assert all(r.cached for r in build_entries(entries, config, cache, workers=2))
