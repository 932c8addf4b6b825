"""The `graspbench` command: thin over the library; every config is a frozen dataclass."""

from harness.cli.main import main

__all__ = ["main"]
