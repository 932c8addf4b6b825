"""The cache: content-addressed, never serves a corrupt or half-written entry, builds once."""

from __future__ import annotations

import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest
import trimesh

from harness.assets.cache import AssetCache, cache_key
from harness.assets.config import ObjectOptions, PipelineConfig
from harness.assets.pipeline import FileSource, asset_key, build_asset

FAST = PipelineConfig(sdf_samples_longest_axis=16, surface_samples=64)


@pytest.fixture
def box_file(tmp_path: Path, box_mesh: trimesh.Trimesh) -> Path:
    path = tmp_path / "box.stl"
    box_mesh.export(path)
    return path


def test_key_depends_on_content_config_and_options(box_file: Path, tmp_path: Path) -> None:
    src = FileSource(box_file)
    base = asset_key(src, ObjectOptions(), FAST)
    assert base == asset_key(src, ObjectOptions(), FAST)
    assert base != asset_key(src, ObjectOptions(density_kg_m3=700.0), FAST)
    assert base != asset_key(
        src, ObjectOptions(), PipelineConfig(sdf_samples_longest_axis=17, surface_samples=64)
    )
    moved = tmp_path / "elsewhere.stl"
    moved.write_bytes(box_file.read_bytes())
    assert asset_key(FileSource(moved), ObjectOptions(), FAST) == base  # content, not path
    assert cache_key("a", {}) != cache_key("b", {})


def test_second_build_is_a_hit(box_file: Path, tmp_path: Path) -> None:
    cache = AssetCache(tmp_path / "cache")
    first, cached1 = build_asset(FileSource(box_file), "box", ObjectOptions(), FAST, cache)
    second, cached2 = build_asset(FileSource(box_file), "box2", ObjectOptions(), FAST, cache)
    assert (cached1, cached2) == (False, True)
    assert second.name == "box2" and second.key == first.key
    assert (second.vertices == first.vertices).all() and second.physics == first.physics


def test_corrupt_entry_is_rebuilt(box_file: Path, tmp_path: Path) -> None:
    cache = AssetCache(tmp_path / "cache")
    asset, _ = build_asset(FileSource(box_file), "box", ObjectOptions(), FAST, cache)
    data = cache.entry_dir(asset.key) / "data.npz"
    data.write_bytes(data.read_bytes()[:100])  # truncated by a crash or a full disk
    assert cache.load(asset.key) is None
    again, cached = build_asset(FileSource(box_file), "box", ObjectOptions(), FAST, cache)
    assert not cached and (again.vertices == asset.vertices).all()


def test_half_written_entry_is_invisible(box_file: Path, tmp_path: Path) -> None:
    cache = AssetCache(tmp_path / "cache")
    key = asset_key(FileSource(box_file), ObjectOptions(), FAST)
    # A writer killed mid-write leaves only its private temporary folder behind.
    tmp = cache.entry_dir(key).parent / f".tmp-{key[:12]}-dead"
    tmp.mkdir(parents=True)
    (tmp / "meta.json").write_text("{")
    assert cache.load(key) is None and not cache.contains(key)
    _, cached = build_asset(FileSource(box_file), "box", ObjectOptions(), FAST, cache)
    assert not cached


def _slow_build(args: tuple[str, str, str]) -> tuple[bool, float]:
    root, path, marker = args
    cache = AssetCache(Path(root))
    start = time.perf_counter()
    _, cached = build_asset(FileSource(Path(path)), "box", ObjectOptions(), FAST, cache)
    Path(marker).with_suffix(f".{multiprocessing.current_process().pid}").write_text(str(cached))
    return cached, time.perf_counter() - start


def test_concurrent_builders_build_once(box_file: Path, tmp_path: Path) -> None:
    root = tmp_path / "cache"
    args = (str(root), str(box_file), str(tmp_path / "m"))
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        results = list(pool.map(_slow_build, [args, args]))
    assert sorted(c for c, _ in results) == [False, True]
    assert len(list((root / "objects").rglob("meta.json"))) == 1


def test_builds_inside_a_daemonic_pool_worker(box_file: Path, tmp_path: Path) -> None:
    # multiprocessing.Pool workers may not start children; CoACD then runs in-process.
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        [(cached, _)] = pool.map(_slow_build, [(str(tmp_path / "cache"), str(box_file), str(tmp_path / "m"))])
    assert not cached
