"""The outcome-deciding versions a run records are the installed ones."""

from __future__ import annotations

from importlib import metadata

from harness import __version__
from harness.versions import OUTCOME_PACKAGES, outcome_versions, version_differences


def test_records_the_installed_versions() -> None:
    versions = outcome_versions()
    assert versions["graspbench"] == __version__
    assert set(OUTCOME_PACKAGES) <= set(versions)
    for name in ("mujoco", "coacd", "trimesh", "manifold3d", "numpy", "scipy", "mink"):
        assert versions[name] == metadata.version(name)


def test_differences_name_package_and_both_versions() -> None:
    a = {"mujoco": "4.0.1", "numpy": "2.4.6"}
    b = {"mujoco": "4.1.0", "numpy": "2.4.6", "torch": "2.13.0"}
    assert version_differences(a, b) == ["mujoco 4.0.1 -> 4.1.0", "torch not installed -> 2.13.0"]
