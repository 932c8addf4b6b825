"""The `graspbench` command: thin over the library; every config is a frozen dataclass."""

from __future__ import annotations

from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    """Run `graspbench`: choose the GL backend before anything imports mujoco, then the command."""
    from harness.headless import configure_gl  # noqa: PLC0415  (nothing heavy before the choice)

    configure_gl()
    from harness.cli.commands import main as run_command  # noqa: PLC0415

    return run_command(argv)


__all__ = ["main"]
