"""The installed versions that decide trial outcomes, recorded in every run's identity.

Two installs of the same commit with different MuJoCo, CoACD or trimesh releases build different
objects and simulate different contacts (measured: antipodal isolated 31/60 with mujoco 4.0.1,
manifold3d 3.5.5, trimesh 5.2.4; 34/60 with 4.1.0, 4.0.0, 5.2.5). constraints.txt pins them;
this module reads what is actually installed so that a run can say what made its numbers.
"""

from __future__ import annotations

from importlib import metadata

from harness import __version__

OUTCOME_PACKAGES = (
    "mujoco",
    "mujoco-menagerie",
    "coacd",
    "trimesh",
    "manifold3d",
    "libigl",
    "fast-simplification",
    "scikit-image",
    "numpy",
    "scipy",
    "mink",
    "daqp",
    "qpsolvers",
    "torch",
)
"""Distributions whose version can change a trial: physics, geometry, IK, numerics, learned models."""
NOT_INSTALLED = "not installed"


def outcome_versions() -> dict[str, str]:
    """package -> installed version for OUTCOME_PACKAGES, plus graspbench itself."""
    versions = {"graspbench": __version__}
    for name in OUTCOME_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = NOT_INSTALLED
    return versions


def version_differences(a: dict[str, str], b: dict[str, str]) -> list[str]:
    """ "name a -> b" for every package whose version differs between two version maps."""
    return [
        f"{name} {a.get(name, NOT_INSTALLED)} -> {b.get(name, NOT_INSTALLED)}"
        for name in sorted(set(a) | set(b))
        if a.get(name) != b.get(name)
    ]
