"""Object labels in the content-addressed asset cache, beside the asset they were built from.

`<cache root>/labels/<asset key>/<labels key>.npz`: the asset key already covers the mesh, the
pipeline and the library versions, the labels key covers `LabelConfig`, the gripper and the label
code's version. Written to a temporary file and published with one atomic rename; a file that fails
to load is removed and rebuilt, never used.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from harness.assets.asset import ObjectAsset
from harness.assets.cache import AssetCache
from harness.labels.object_labels import LabelConfig, ObjectLabels, build_object_labels
from policies.gripper import ROBOTIQ_2F85, GripperSpec

# Bump when label code changes its output.
LABELS_VERSION = "3"
_ARRAYS = ("points_m", "mu", "width_m", "views", "angles_rad", "depths_m")


def labels_key(config: LabelConfig, spec: GripperSpec = ROBOTIQ_2F85) -> str:
    blob = json.dumps(
        {"config": config.key_json(), "gripper": dataclasses.asdict(spec), "version": LABELS_VERSION},
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def labels_path(cache: AssetCache, asset: ObjectAsset, config: LabelConfig) -> Path:
    return cache.root / "labels" / asset.key / f"{labels_key(config)}.npz"


def load_labels(path: Path) -> ObjectLabels | None:
    """The labels at `path`, or None if absent or unreadable (an unreadable file is removed)."""
    if not path.is_file():
        return None
    try:
        with np.load(path) as npz:
            return ObjectLabels(**{name: npz[name] for name in _ARRAYS})
    except (OSError, ValueError, KeyError, zipfile.BadZipFile):
        path.unlink(missing_ok=True)
        return None


def object_labels(
    asset: ObjectAsset, cache: AssetCache, config: LabelConfig | None = None
) -> tuple[ObjectLabels, bool]:
    """(labels, were_cached) of `asset`: loaded from the cache, else built and published."""
    cfg = config or LabelConfig()
    path = labels_path(cache, asset, cfg)
    cached = load_labels(path)
    if cached is not None:
        return cached, True
    labels = build_object_labels(asset.sdf, asset.surface_points, cfg)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".labels-", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez_compressed(fh, **{name: getattr(labels, name) for name in _ARRAYS})
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return labels, False
