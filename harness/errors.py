"""The project's exceptions: every user-facing error names its input, the problem and the fix."""

from __future__ import annotations


class GraspbenchError(Exception):
    """Root of graspbench's errors. The CLI prints these as one line and exits with code 2."""


class AssetError(GraspbenchError):
    """A mesh or asset option cannot be turned into a simulation asset."""

    def __init__(self, source: str, problem: str, fix: str) -> None:
        self.source = source
        self.problem = problem
        self.fix = fix
        super().__init__(f"{source}: {problem}. Fix: {fix}")


class ConfigError(GraspbenchError):
    """A configuration value is invalid; the message lists the valid choices."""


class MenagerieError(GraspbenchError):
    """Robot models could not be found."""
