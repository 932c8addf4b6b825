"""A content-addressed, crash-safe, multi-process-safe store of built assets.

Key: SHA-256 over the source bytes (or the procedural spec), the pipeline config, the object
options and the versions of everything that shapes the output. An entry is built in a private
temporary folder and published with one atomic rename, so a reader sees either nothing or a
complete entry; a per-key file lock makes concurrent builders wait for the first instead of
duplicating its work; a checksum failure on read removes the entry so it is rebuilt.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import replace
from importlib import metadata
from pathlib import Path
from typing import Any

from harness.assets.asset import ObjectAsset, read_asset, write_asset
from harness.errors import AssetError

CACHE_ENV = "GRASPBENCH_CACHE"
# Bump when pipeline code changes its output, so old entries are never reused.
PIPELINE_VERSION = "4"
_VERSIONED_PACKAGES = ("coacd", "trimesh", "mujoco", "manifold3d", "libigl", "numpy")


def default_cache_root() -> Path:
    """$GRASPBENCH_CACHE, else $XDG_CACHE_HOME/graspbench, else ~/.cache/graspbench."""
    if env := os.environ.get(CACHE_ENV):
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "graspbench"


def library_versions() -> dict[str, str]:
    versions = {"pipeline": PIPELINE_VERSION}
    for name in _VERSIONED_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "absent"
    return versions


def cache_key(source_digest: str, settings: dict[str, Any]) -> str:
    """Key of one asset: source content + every setting + versions."""
    blob = json.dumps(
        {"source": source_digest, "settings": settings, "versions": library_versions()}, sort_keys=True
    )
    return hashlib.sha256(blob.encode()).hexdigest()


class AssetCache:
    """Built assets under `root/objects/<key>`; see the module docstring for the guarantees."""

    def __init__(self, root: Path | None = None) -> None:
        self.root = (root or default_cache_root()).expanduser()

    def entry_dir(self, key: str) -> Path:
        return self.root / "objects" / key[:2] / key

    def contains(self, key: str) -> bool:
        return (self.entry_dir(key) / "meta.json").is_file()

    def load(self, key: str) -> ObjectAsset | None:
        """The asset under `key`, or None if absent; a corrupt entry is removed and reported absent."""
        folder = self.entry_dir(key)
        if not folder.is_dir():
            return None
        try:
            return read_asset(folder)
        except AssetError:
            self._discard(folder)
            return None

    def get_or_build(self, key: str, build: Callable[[], ObjectAsset]) -> tuple[ObjectAsset, bool]:
        """Return (asset, was_cached). Builds at most once across processes sharing the cache."""
        if (asset := self.load(key)) is not None:
            return asset, True
        with self._lock(key):
            if (asset := self.load(key)) is not None:
                return asset, True
            asset = build()
            self._publish(key, asset)
            return asset, False

    def store(self, key: str, asset: ObjectAsset) -> None:
        """Publish `asset` under `key` (atomically; replaces an existing entry)."""
        with self._lock(key):
            self._publish(key, replace(asset, key=key))

    def _publish(self, key: str, asset: ObjectAsset) -> None:
        final = self.entry_dir(key)
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{key[:12]}-", dir=final.parent))
        try:
            write_asset(asset, tmp)
            for f in tmp.iterdir():
                with f.open("rb") as fh:
                    os.fsync(fh.fileno())
            if final.exists():
                self._discard(final)
            os.rename(tmp, final)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    def _discard(self, folder: Path) -> None:
        """Move a bad entry aside atomically, then delete it (readers never see half of it)."""
        trash = folder.with_name(f".trash-{folder.name}-{os.getpid()}")
        with contextlib.suppress(OSError):
            os.rename(folder, trash)
            shutil.rmtree(trash, ignore_errors=True)

    @contextlib.contextmanager
    def _lock(self, key: str) -> Iterator[None]:
        locks = self.root / "locks"
        locks.mkdir(parents=True, exist_ok=True)
        with (locks / f"{key}.lock").open("a") as fh:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(fh.fileno(), fcntl.LOCK_UN)
